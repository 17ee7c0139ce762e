#include "server/storage/pg_migrations.h"

#include <string>

#include "server/storage/pg_transaction.h"

namespace countershade::pg {
namespace {

// The advisory lock's key: any constant of ours, the same on every node ("cs" "mg" in ASCII).
constexpr std::int64_t kMigrationLock = 0x6373'6d67;

}  // namespace

int apply_migrations(Connection& connection, std::string_view component,
                     std::span<const std::string_view> steps) {
  const int target = static_cast<int>(steps.size());
  for (;;) {
    Transaction transaction(connection);
    connection.exec("SELECT pg_advisory_xact_lock($1)", {kMigrationLock});
    connection.execute(
        "CREATE TABLE IF NOT EXISTS schema_versions ("
        " component TEXT PRIMARY KEY,"
        " version INTEGER NOT NULL)");
    const auto current =
        connection.exec("SELECT version FROM schema_versions WHERE component = $1", {component});
    const int version = current.rows() == 1 ? static_cast<int>(current.int64(0, 0)) : 0;
    if (version > target) {
      throw PgError("55000",
                    "schema of '" + std::string(component) + "' is at version " +
                        std::to_string(version) + ", newer than this program's " +
                        std::to_string(target),
                    "SELECT version FROM schema_versions");
    }
    if (version == target) {
      transaction.commit();
      return version;
    }
    connection.execute(steps[static_cast<std::size_t>(version)]);
    connection.exec(
        "INSERT INTO schema_versions (component, version) VALUES ($1, $2)"
        " ON CONFLICT (component) DO UPDATE SET version = excluded.version",
        {component, version + 1});
    transaction.commit();
  }
}

}  // namespace countershade::pg
