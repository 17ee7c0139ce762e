#pragma once
// What every connection needs, owned by the Server and outliving all sessions.

#include "server/config.h"
#include "server/http/idle_connections.h"
#include "server/http/router.h"
#include "server/jobs/job_service.h"
#include "server/jobs/metrics.h"

namespace countershade::server {

struct SessionContext {
  const ServerConfig& config;
  Router& router;
  JobService& service;
  Metrics& metrics;
  IdleConnections& idle;
};

}  // namespace countershade::server
