#pragma once
// The build store the `store` setting names (server/config.h), as open_job_store.h for jobs:
// "sqlite", the default, is the data dir's countershade.db; a postgresql:// URL the shared
// database (pg_build_store.h).

#include <filesystem>
#include <memory>
#include <string>

#include "server/jobs/build_store.h"

namespace countershade::server {

/// Opens and migrates it. The job store opened first has checked the setting; a PostgreSQL
/// store that cannot be reached now throws pg::PgError.
std::unique_ptr<BuildStore> open_build_store(const std::string& store,
                                             const std::filesystem::path& data_dir);

}  // namespace countershade::server
