#include "server/jobs/open_build_store.h"

#include "server/jobs/pg_build_store.h"
#include "server/jobs/sqlite_build_store.h"

namespace countershade::server {

std::unique_ptr<BuildStore> open_build_store(const std::string& store,
                                             const std::filesystem::path& data_dir) {
  if (store == "sqlite") {
    std::filesystem::create_directories(data_dir);
    return std::make_unique<SqliteBuildStore>(data_dir / "countershade.db");
  }
  return std::make_unique<PgBuildStore>(store);
}

}  // namespace countershade::server
