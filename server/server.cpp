#include "server/server.h"

#include <chrono>
#include <thread>

#include "server/http/listener.h"
#include "server/log.h"

namespace countershade::server {

namespace net = boost::asio;

Server::Server(ServerConfig config, std::unique_ptr<JobEngine> engine)
    : config_(std::move(config)),
      engine_(std::move(engine)),
      service_(std::make_unique<JobService>(config_, *engine_, metrics_)),
      builds_(std::make_unique<BuildService>(config_, *engine_, *service_)),
      router_(std::make_unique<Router>(config_, *service_, *builds_, metrics_)),
      context_(std::make_unique<SessionContext>(
          SessionContext{config_, *router_, *service_, metrics_, idle_})),
      ioc_(config_.io_threads),
      work_(net::make_work_guard(ioc_)) {
  if (config_.role != ServerRole::worker) {
    batcher_ = std::make_unique<AutoBatcher>(*service_, *builds_);  // before the jobs start
  }
}

Server::~Server() {
  stop();
}

void Server::start() {
  service_->start();
  // Builds are the api nodes' work (on a shared store, any of them), not a worker node's.
  if (config_.role != ServerRole::worker) builds_->start();  // after the spooler has started
  if (batcher_) batcher_->start();                           // after the builds' recovery
  const net::ip::tcp::endpoint endpoint(
      net::ip::make_address(config_.listen_host == "localhost" ? "127.0.0.1" : config_.listen_host),
      config_.listen_port);
  listener_ = std::make_shared<Listener>(ioc_, endpoint, *context_);
  port_ = listener_->local_endpoint().port();
  listener_->run();
  for (int i = 0; i < config_.io_threads; ++i) threads_.emplace_back([this] { ioc_.run(); });
  log_line("info", "listening on " + url() + ", data dir " + config_.data_dir.string() + ", " +
                       std::to_string(config_.workers) + " worker(s), role " +
                       std::string(to_string(config_.role)) + ", auth " +
                       (config_.auth_required() ? "on" : "off"));
}

void Server::stop() {
  if (stopped_) return;
  stopped_ = true;
  if (listener_) listener_->stop();
  drain();
  // Running jobs and builds stop at their next checkpoint and go back to queued; builds first,
  // while the spooler they print through still runs.
  if (batcher_) batcher_->stop();
  builds_->stop();
  service_->stop();
  // Preview renders post their answers to the I/O threads: they end first.
  router_->stop();
  work_.reset();
  ioc_.stop();
  for (auto& thread : threads_) thread.join();
  threads_.clear();
  log_line("info", "stopped");
}

void Server::drain() {
  // What is under way finishes, for up to drain_timeout: responses being sent complete (a
  // download is not cut), event streams end with a last event, idle keep-alive connections
  // close now and busy ones after their answer. Jobs keep running meanwhile.
  idle_.drain();
  service_->events().stop();
  const auto deadline = std::chrono::steady_clock::now() + config_.drain_timeout;
  while (listener_ && listener_->open_connections() > 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (listener_ && listener_->open_connections() > 0) {
    log_line("info", std::to_string(listener_->open_connections()) +
                         " connection(s) still open after the drain time: closing them");
  }
}

std::size_t Server::open_connections() const {
  return listener_ ? listener_->open_connections() : 0;
}

std::size_t Server::idle_connections() const {
  return idle_.count(IdleConnections::Kind::between_requests);
}

std::string Server::url() const {
  const bool v6 = config_.listen_host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + config_.listen_host + "]" : config_.listen_host) + ":" +
         std::to_string(port_);
}

}  // namespace countershade::server
