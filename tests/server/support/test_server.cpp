#include "support/test_server.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>

#include <algorithm>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "engine/base/errors.h"
#include "engine/io/mesh_writer.h"
#include "server/jobs/engine_adapter.h"
#include "server/log.h"
#include "server/server.h"
#include "support/pg_cluster.h"
#include "support/test_meshes.h"

namespace countershade::testing {

std::filesystem::path make_temp_dir(const std::string& name) {
  std::random_device random;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("countershade-" + name + "-" + std::to_string(random()));
  std::filesystem::create_directories(dir);
  return dir;
}

namespace {

bool on_postgresql() {
  const char* store = std::getenv("COUNTERSHADE_TEST_STORE");
  return store != nullptr && std::string_view(store) == "postgresql";
}

// Run on PostgreSQL without its binaries: every test is skipped, with the reason, instead of
// failing on a store it cannot have.
class PostgresqlStoreEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    if (on_postgresql() && PgCluster::shared() == nullptr) {
      GTEST_SKIP() << PgCluster::missing_reason();
    }
  }
};
[[maybe_unused]] const auto* const kEnvironment =
    ::testing::AddGlobalTestEnvironment(new PostgresqlStoreEnvironment);

// The store of a test's server: SQLite in its data dir, or with COUNTERSHADE_TEST_STORE set to
// postgresql a schema of the process's throwaway cluster per data dir (the same dir, the same
// schema: a test that restarts a server on its dir finds its jobs again).
std::string test_store(const std::filesystem::path& data_dir) {
  if (!on_postgresql()) return "sqlite";
  static std::mutex mutex;
  static std::map<std::filesystem::path, std::string> urls;
  std::lock_guard lock(mutex);
  auto& url = urls[data_dir];
  if (url.empty()) url = PgCluster::shared()->fresh_schema_url();
  return url;
}

}  // namespace

server::ServerConfig test_config(const std::filesystem::path& data_dir) {
  server::ServerConfig config;
  config.store = test_store(data_dir);
  config.listen_host = "127.0.0.1";
  config.listen_port = 0;
  config.data_dir = data_dir;
  config.workers = 1;
  config.engine_threads = 2;
  config.io_threads = 2;
  config.queue_capacity = 8;
  config.header_timeout = std::chrono::seconds(10);
  config.idle_timeout = std::chrono::seconds(10);
  config.upload_stall_timeout = std::chrono::seconds(10);
  config.retry_after = std::chrono::seconds(7);
  config.sse_heartbeat = std::chrono::seconds(2);
  config.drain_timeout = std::chrono::seconds(1);  // a test's leftover connection holds no stop
  return config;
}

TestServer::TestServer(server::ServerConfig config, std::unique_ptr<server::JobEngine> engine)
    : config_(config) {
  server::set_log_enabled(std::getenv("COUNTERSHADE_TEST_LOG") != nullptr);
  if (!engine) engine = server::make_engine_adapter();
  server_ = std::make_unique<server::Server>(std::move(config), std::move(engine));
  server_->start();
}

TestServer::~TestServer() {
  server_->stop();
}

std::uint16_t TestServer::port() const {
  return server_->port();
}
void TestServer::stop() {
  server_->stop();
}
server::JobService& TestServer::service() {
  return server_->service();
}
std::size_t TestServer::open_connections() const {
  return server_->open_connections();
}
std::size_t TestServer::idle_connections() const {
  return server_->idle_connections();
}

HoldingEngine::HoldingEngine() : real_(server::make_engine_adapter()) {}
nlohmann::json HoldingEngine::apply_params(const nlohmann::json& request) {
  return real_->apply_params(request);
}
MeshFormat HoldingEngine::recognise(const std::filesystem::path& file,
                                    const std::string& filename) {
  return real_->recognise(file, filename);
}
MeshHeader HoldingEngine::probe(const std::filesystem::path& file) {
  return real_->probe(file);
}
namespace {

// Reports progress until the run is stopped; a run not stopped within 60 s fails.
[[noreturn]] void hold(const RunControl& control, Stage stage) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    control.checkpoint();
    if (control.on_progress) control.on_progress(stage, 0.5);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  throw SolverError("HoldingEngine: held for 60 s without a stop");
}

}  // namespace

EnhanceReport HoldingEngine::run(const std::filesystem::path&, const nlohmann::json&,
                                 const std::filesystem::path&, const RunControl& control) {
  hold(control, Stage::ambient_occlusion);
}
server::BuildPlan HoldingEngine::plan_build(const server::BuildPlanRequest&,
                                            const RunControl& control) {
  hold(control, Stage::packing);
}
void HoldingEngine::render_preview(const std::filesystem::path& job_dir,
                                   const server::PreviewRequest& request,
                                   const std::filesystem::path& png_path,
                                   const RunControl& control) {
  real_->render_preview(job_dir, request, png_path, control);
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string sphere_ply(int subdivisions) {
  const auto dir = make_temp_dir("mesh");
  const auto path = dir / "sphere.ply";
  write_ply(path, make_icosphere(10.0, subdivisions), {});
  auto bytes = read_file(path);
  std::filesystem::remove_all(dir);
  return bytes;
}

nlohmann::json wait_for_document(std::uint16_t port, const std::string& target,
                                 const std::set<std::string>& states, std::chrono::seconds timeout,
                                 const std::map<std::string, std::string>& headers) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  nlohmann::json document;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto response = http_get(port, target, headers);
    if (response.status != 200) {
      ADD_FAILURE() << "GET " << target << " answered " << response.status << ": " << response.body;
      return document;
    }
    document = response.json();
    if (states.contains(document.at("state").get<std::string>())) return document;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << target << " did not reach the state in time; last: " << document.dump();
  return document;
}

nlohmann::json wait_for_state(std::uint16_t port, const std::string& id,
                              const std::set<std::string>& states, std::chrono::seconds timeout,
                              const std::map<std::string, std::string>& headers) {
  return wait_for_document(port, "/api/v1/jobs/" + id, states, timeout, headers);
}

ChildServer::ChildServer(const std::filesystem::path& data_dir,
                         const std::vector<std::string>& extra_args,
                         const std::filesystem::path& log_file) {
  std::vector<std::string> args = {
      COUNTERSHADE_SERVER, "--listen", "127.0.0.1:0", "--data-dir", data_dir.string(),
      "--workers",         "1"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  // The suite's store, unless the test chose one (several nodes on one store).
  if (std::find(extra_args.begin(), extra_args.end(), "--store") == extra_args.end() &&
      on_postgresql()) {
    args.insert(args.end(), {"--store", test_store(data_dir)});
  }
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe");
  pid_ = fork();
  if (pid_ == 0) {
    dup2(fds[1], STDOUT_FILENO);
    if (!log_file.empty()) {
      const int log = open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
      if (log >= 0) dup2(log, STDERR_FILENO);
    }
    close(fds[0]);
    close(fds[1]);
    execv(COUNTERSHADE_SERVER, argv.data());
    _exit(127);
  }
  close(fds[1]);
  FILE* out = fdopen(fds[0], "r");
  char line[256] = {};
  if (std::fgets(line, sizeof line, out) == nullptr) throw std::runtime_error("no URL line");
  std::fclose(out);
  const std::string text = line;
  port_ = static_cast<std::uint16_t>(std::stoi(text.substr(text.rfind(':') + 1)));
}

std::size_t files_under(const std::filesystem::path& dir) {
  std::error_code error;
  std::size_t count = 0;
  for (std::filesystem::recursive_directory_iterator it(dir, error), end; !error && it != end;
       it.increment(error)) {
    count += it->is_regular_file() ? 1 : 0;
  }
  return count;
}

bool ChildServer::alive() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == 0) return true;
  pid_ = -1;
  return false;
}

void ChildServer::kill_now() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

int ChildServer::terminate() {
  ::kill(pid_, SIGTERM);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  return status;
}

HttpResponse upload_raw(std::uint16_t port, const std::string& bytes, const std::string& query,
                        const std::map<std::string, std::string>& headers) {
  HttpRequest request{"POST", "/api/v1/jobs" + query, headers, bytes};
  request.headers.emplace("Content-Type", "application/octet-stream");
  return http_request(port, request);
}

std::string succeeded_sphere_job(std::uint16_t port, double height_mm) {
  const nlohmann::json params = {{"rays", 16}, {"height_mm", height_mm}};
  const auto created = upload_raw(port, sphere_ply(2), "?filename=ball.ply",
                                  {{"X-Countershade-Params", params.dump()}});
  EXPECT_EQ(created.status, 201u) << created.body;
  auto id = created.json()["id"].get<std::string>();
  EXPECT_EQ(wait_for_state(port, id, {"succeeded", "failed", "canceled"})["state"], "succeeded");
  return id;
}

}  // namespace countershade::testing
