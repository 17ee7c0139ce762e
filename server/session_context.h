#pragma once
// What every connection needs, owned by the Server and outliving all sessions.

#include "server/config.h"
#include "server/job_service.h"
#include "server/metrics.h"
#include "server/router.h"

namespace countershade::server {

struct SessionContext {
  const ServerConfig& config;
  Router& router;
  JobService& service;
  Metrics& metrics;
};

}  // namespace countershade::server
