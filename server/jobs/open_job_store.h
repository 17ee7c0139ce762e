#pragma once
// The job store the `store` setting names (server/config.h): "sqlite", the default, is the
// data dir's countershade.db; a postgresql:// URL is a PostgreSQL database shared by nodes.

#include <filesystem>
#include <memory>
#include <string>

#include "server/jobs/job_store.h"

namespace countershade::server {

/// Opens and migrates it, creating the data dir first (uploads, results and the spool are
/// there whatever the store). Throws ConfigError naming `store` (and the URL without its
/// password) when the URL is not one or its server cannot be reached or refuses.
std::unique_ptr<JobStore> open_job_store(const std::string& store,
                                         const std::filesystem::path& data_dir);

}  // namespace countershade::server
