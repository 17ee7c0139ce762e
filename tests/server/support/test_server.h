#pragma once
// An in-process countershade server on an ephemeral loopback port with its own data dir,
// plus helpers the server tests share: meshes as bytes, waiting for a job's state.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/config.h"
#include "server/jobs/job_engine.h"
#include "support/http_client.h"

namespace countershade::server {
class Server;
class JobService;
}  // namespace countershade::server

// The server (and with it Asio and Beast) stays out of this header: about twenty test files
// include it, and each compiled several seconds more with them.
namespace countershade::testing {

/// A fresh directory under the system's temp dir.
std::filesystem::path make_temp_dir(const std::string& name);

/// Loopback, port 0, 2 I/O threads, 1 worker, short timeouts, the data dir given.
server::ServerConfig test_config(const std::filesystem::path& data_dir);

class TestServer {
 public:
  /// engine: nullptr for the real engine.
  explicit TestServer(server::ServerConfig config,
                      std::unique_ptr<server::JobEngine> engine = nullptr);
  ~TestServer();
  std::uint16_t port() const;
  void stop();
  const server::ServerConfig& config() const { return config_; }
  /// The job service behind the HTTP API, for what a test cannot wait for (retention's clock).
  server::JobService& service();
  /// Connections the server counts as open, and those listed idle between requests (see
  /// server/server.h), for a test that must know the server's view before a new client.
  std::size_t open_connections() const;
  std::size_t idle_connections() const;

 private:
  server::ServerConfig config_;
  std::unique_ptr<server::Server> server_;
};

/// A real engine whose run() and plan_build() wait (checking the stop token) until stopped, for
/// deterministic queue-full, cancel and restart tests. Everything else is the real engine.
class HoldingEngine : public server::JobEngine {
 public:
  HoldingEngine();
  nlohmann::json apply_params(const nlohmann::json& request) override;
  MeshFormat recognise(const std::filesystem::path& file, const std::string& filename) override;
  MeshHeader probe(const std::filesystem::path& file) override;
  EnhanceReport run(const std::filesystem::path& input, const nlohmann::json& params,
                    const std::filesystem::path& out_dir, const RunControl& control) override;
  void render_preview(const std::filesystem::path& job_dir, const server::PreviewRequest& request,
                      const std::filesystem::path& png_path, const RunControl& control) override;
  server::BuildPlan plan_build(const server::BuildPlanRequest& request,
                               const RunControl& control) override;

 private:
  std::unique_ptr<server::JobEngine> real_;
};

/// A binary PLY of an icosphere (radius 10 mm), as bytes.
std::string sphere_ply(int subdivisions);
std::string read_file(const std::filesystem::path& path);
/// Regular files under `dir`, at any depth (0 when it does not exist). Uploads go to uploads/
/// on the SQLite store and to uploads/<host>/ on a shared one: the folders are no upload.
std::size_t files_under(const std::filesystem::path& dir);

/// Polls GET target (a job's or a build's document) until its state is one of `states`; fails
/// the test on timeout.
nlohmann::json wait_for_document(std::uint16_t port, const std::string& target,
                                 const std::set<std::string>& states,
                                 std::chrono::seconds timeout = std::chrono::seconds(120),
                                 const std::map<std::string, std::string>& headers = {});

/// Polls GET /api/v1/jobs/{id} until the state is one of `states`; fails the test on timeout.
nlohmann::json wait_for_state(std::uint16_t port, const std::string& id,
                              const std::set<std::string>& states,
                              std::chrono::seconds timeout = std::chrono::seconds(120),
                              const std::map<std::string, std::string>& headers = {});

/// countershade-server as a child process on 127.0.0.1:0 with one worker and its own data dir,
/// plus extra flags; the port is read from its first stdout line. Killed (SIGKILL) if still
/// running when destroyed. Its log (stderr) is the test's, or appended to `log_file`.
class ChildServer {
 public:
  explicit ChildServer(const std::filesystem::path& data_dir,
                       const std::vector<std::string>& extra_args = {},
                       const std::filesystem::path& log_file = {});
  ~ChildServer() { kill_now(); }
  ChildServer(const ChildServer&) = delete;
  ChildServer& operator=(const ChildServer&) = delete;
  std::uint16_t port() const { return port_; }
  int pid() const { return pid_; }
  /// Still running (false once it exited, and it is then reaped).
  bool alive();
  void kill_now();
  /// SIGTERM, then waits; returns the wait status.
  int terminate();

 private:
  int pid_ = -1;
  std::uint16_t port_ = 0;
};

/// POST /api/v1/jobs with a raw body.
HttpResponse upload_raw(std::uint16_t port, const std::string& bytes, const std::string& query,
                        const std::map<std::string, std::string>& headers = {});

/// A finished job: an icosphere (162 vertices) printed `height_mm` high, with few rays; fails
/// the test when it does not succeed.
std::string succeeded_sphere_job(std::uint16_t port, double height_mm);

}  // namespace countershade::testing
