#include "server/jobs/open_job_store.h"

#include "server/config.h"
#include "server/jobs/pg_job_store.h"
#include "server/jobs/sqlite_job_store.h"
#include "server/storage/pg_url.h"

namespace countershade::server {

std::unique_ptr<JobStore> open_job_store(const std::string& store,
                                         const std::filesystem::path& data_dir) {
  // The data dir holds uploads, results and the spool whatever the store.
  std::filesystem::create_directories(data_dir);
  if (store == "sqlite") {
    return std::make_unique<SqliteJobStore>(data_dir / "countershade.db");
  }
  check_store(store);
  try {
    return std::make_unique<PgJobStore>(store);
  } catch (const pg::PgError& e) {
    // Only a failure to connect is the setting's fault; anything else (a migration refused)
    // is the database's and keeps its own error.
    if (!e.is_connection_error()) throw;
    throw ConfigError("store: cannot connect to " + pg::redact_url(store) + ": " + e.message());
  }
}

}  // namespace countershade::server
