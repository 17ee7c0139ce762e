#pragma once
// The whole service in one object, for the executable and for in-process tests: the job
// service (store, queue, workers), the router, and the listener on an I/O thread pool.
// stop() stops accepting, drains the open connections for up to drain_timeout (downloads
// finish, event streams end with a last event, idle keep-alive connections close), stops
// running jobs (they are queued again for the next start) and joins every thread.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>

#include "server/config.h"
#include "server/http/router.h"
#include "server/http/session_context.h"
#include "server/jobs/auto_batcher.h"
#include "server/jobs/build_service.h"
#include "server/jobs/job_engine.h"
#include "server/jobs/job_service.h"
#include "server/jobs/metrics.h"

namespace countershade::server {

class Listener;

class Server {
 public:
  Server(ServerConfig config, std::unique_ptr<JobEngine> engine);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Recovers the store, binds, starts the workers and the I/O threads.
  void start();
  void stop();

  std::uint16_t port() const { return port_; }
  /// "http://127.0.0.1:8080"
  std::string url() const;
  JobService& service() { return *service_; }
  BuildService& builds() { return *builds_; }
  /// Connections holding one of max_connections' slots: open, or closed and not yet let go by
  /// their session (a client's close is noticed when its read completes).
  std::size_t open_connections() const;
  /// Keep-alive connections listed as idle between requests (server/http/idle_connections.h).
  std::size_t idle_connections() const;

 private:
  void drain();

  ServerConfig config_;
  std::unique_ptr<JobEngine> engine_;
  Metrics metrics_;
  IdleConnections idle_;
  std::unique_ptr<JobService> service_;
  std::unique_ptr<BuildService> builds_;
  std::unique_ptr<AutoBatcher> batcher_;  // none on a worker node, which runs no builds
  std::unique_ptr<Router> router_;
  std::unique_ptr<SessionContext> context_;
  boost::asio::io_context ioc_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_;
  std::shared_ptr<Listener> listener_;
  std::vector<std::thread> threads_;
  std::uint16_t port_ = 0;
  bool stopped_ = false;
};

}  // namespace countershade::server
