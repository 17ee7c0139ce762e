// Running for years: retention by age and by disk budget over real job folders, never a job
// that is queued, running or waiting to print; DELETE of a finished job (files and row gone,
// 410 afterwards, also after a restart); the free-space reserve answering 507 from an upload's
// headers while the server keeps serving; the data and free-space gauges. The plan itself is
// also checked as a plain function.
#include <gtest/gtest.h>

#include <thread>

#include "printer/printer_config.h"
#include "server/jobs/disk_usage.h"
#include "server/jobs/job_service.h"
#include "server/jobs/job_store.h"
#include "server/jobs/retention.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using server::RemovalReason;

constexpr std::int64_t kDayMs = 24 * 3600 * 1000;

// ---- The plan --------------------------------------------------------------------------------

std::vector<std::string> planned_ids(const std::vector<server::PlannedRemoval>& plan) {
  std::vector<std::string> ids;
  for (const auto& removal : plan) ids.push_back(removal.id);
  return ids;
}

TEST(RetentionPlan, AgeRemovesEveryRemovableJobPastItAndNothingElse) {
  const std::int64_t now = 100 * kDayMs;
  const std::vector<server::StoredJob> jobs = {
      {"young", now - 1 * kDayMs, 10, true},
      {"old", now - 40 * kDayMs, 10, true},
      {"old_printing", now - 50 * kDayMs, 10, false},
      {"edge", now - 30 * kDayMs, 10, true},
      {"running", 0, 10, false},
  };
  const auto plan = server::plan_retention(jobs, {std::chrono::days(30), 0}, now);
  EXPECT_EQ(planned_ids(plan), (std::vector<std::string>{"old", "edge"}));  // oldest first
  for (const auto& removal : plan) EXPECT_EQ(removal.reason, RemovalReason::retention_age);
  EXPECT_TRUE(server::plan_retention(jobs, {}, now).empty()) << "no policy, no removal";
}

TEST(RetentionPlan, BudgetRemovesOldestFinishedUntilAllJobsFit) {
  const std::int64_t now = 100 * kDayMs;
  const std::vector<server::StoredJob> jobs = {
      {"c", now - 1 * kDayMs, 300, true},
      {"a", now - 3 * kDayMs, 300, true},
      {"queued", 0, 250, false},
      {"b", now - 2 * kDayMs, 300, true},
  };
  // 1150 bytes in all; the queued job's 250 count but cannot go.
  EXPECT_EQ(planned_ids(server::plan_retention(jobs, {{}, 1150}, now)), std::vector<std::string>{});
  EXPECT_EQ(planned_ids(server::plan_retention(jobs, {{}, 1149}, now)),
            std::vector<std::string>{"a"});
  EXPECT_EQ(planned_ids(server::plan_retention(jobs, {{}, 550}, now)),
            (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(planned_ids(server::plan_retention(jobs, {{}, 549}, now)),
            (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(planned_ids(server::plan_retention(jobs, {{}, 1}, now)),
            (std::vector<std::string>{"a", "b", "c"}))
      << "a budget the unremovable jobs alone exceed removes every finished job, and no more";
  // a and b are two days old or more; then 550 bytes are left, over the budget of 500.
  const auto both = server::plan_retention(jobs, {std::chrono::days(2), 500}, now);
  ASSERT_EQ(planned_ids(both), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(both[0].reason, RemovalReason::retention_age);
  EXPECT_EQ(both[1].reason, RemovalReason::retention_age);
  EXPECT_EQ(both[2].reason, RemovalReason::retention_budget);
  EXPECT_EQ(planned_ids(server::plan_retention(jobs, {std::chrono::days(2), 600}, now)),
            (std::vector<std::string>{"a", "b"}));
}

// ---- Real servers, real files ----------------------------------------------------------------

// 162 vertices at 16 rays: a job of a fraction of a second.
const json kParams = {{"rays", 16}, {"height_mm", 20}};

std::string upload_part(std::uint16_t port, const json& params = kParams, int subdivisions = 2) {
  const auto created = upload_raw(port, sphere_ply(subdivisions), "?filename=part.ply",
                                  {{"X-Countershade-Params", params.dump()}});
  EXPECT_EQ(created.status, 201u) << created.body;
  return created.status == 201u ? created.json()["id"].get<std::string>() : std::string();
}

std::string finished_part(std::uint16_t port, const json& params = kParams, int subdivisions = 2) {
  const auto id = upload_part(port, params, subdivisions);
  EXPECT_EQ(wait_for_state(port, id, {"succeeded", "failed"})["state"], "succeeded");
  return id;
}

class Retention : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("retention"); }
  void TearDown() override {
    server_.reset();
    fs::remove_all(dir_);
  }
  void start(server::ServerConfig config, std::unique_ptr<server::JobEngine> engine = nullptr) {
    server_.reset();
    server_ = std::make_unique<TestServer>(std::move(config), std::move(engine));
  }
  server::ServerConfig config() const {
    auto config = test_config(dir_);
    config.retention_interval = std::chrono::hours(1);  // the tests call apply_retention
    return config;
  }
  std::uint16_t port() const { return server_->port(); }
  fs::path job_dir(const std::string& id) const { return dir_ / "jobs" / id; }
  unsigned status_of(const std::string& id) const {
    return http_get(port(), "/api/v1/jobs/" + id).status;
  }
  /// Until the start's sweep (on its own thread) has removed `id`: its row first (GET is 410
  /// from then on), then its folder, so both are waited for.
  void wait_until_gone(const std::string& id) const {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while ((status_of(id) != 410u || fs::exists(job_dir(id))) &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  fs::path dir_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(Retention, ByAgeRemovesFilesAndRowOfJobsPastItOnly) {
  auto settings = config();
  settings.retention_age = std::chrono::days(30);
  start(settings);
  const auto a = finished_part(port());
  const auto b = finished_part(port());
  ASSERT_TRUE(fs::exists(job_dir(a) / "result.wrl"));
  ASSERT_GT(server::folder_bytes(job_dir(b)), 1000u);

  EXPECT_EQ(server_->service().apply_retention(server::now_ms() + 29 * kDayMs), 0u);
  EXPECT_EQ(status_of(a), 200u);
  EXPECT_EQ(server_->service().apply_retention(server::now_ms() + 31 * kDayMs), 2u);
  for (const auto& id : {a, b}) {
    EXPECT_FALSE(fs::exists(job_dir(id))) << id;
    const auto gone = http_get(port(), "/api/v1/jobs/" + id);
    EXPECT_EQ(gone.status, 410u) << gone.body;
    EXPECT_EQ(gone.json()["error"]["code"], "gone");
    EXPECT_NE(gone.json()["error"]["message"].get<std::string>().find("retention_age"),
              std::string::npos)
        << gone.body;
  }
  EXPECT_EQ(http_get(port(), "/api/v1/jobs?state=succeeded").json()["jobs"].size(), 0u);
  EXPECT_EQ(http_get(port(), "/healthz").status, 200u);
}

TEST_F(Retention, ByBudgetRemovesOldestFinishedFirstAtStart) {
  start(config());
  const auto oldest = finished_part(port());
  const auto middle = finished_part(port());
  const auto newest = finished_part(port());
  server_.reset();
  const auto kept_bytes =
      server::folder_bytes(job_dir(middle)) + server::folder_bytes(job_dir(newest));

  // Room for two of the three: the start's sweep removes the oldest.
  auto settings = config();
  settings.retention_budget_bytes = kept_bytes + 100;
  start(settings);
  wait_until_gone(oldest);
  EXPECT_EQ(status_of(oldest), 410u);
  EXPECT_FALSE(fs::exists(job_dir(oldest)));
  EXPECT_EQ(status_of(middle), 200u);
  EXPECT_EQ(status_of(newest), 200u);
  EXPECT_EQ(server_->service().apply_retention(server::now_ms()), 0u) << "already within budget";
}

TEST_F(Retention, NeverRemovesAQueuedRunningOrWaitingToPrintJob) {
  const auto hot_folder = dir_ / "hot";
  fs::create_directories(hot_folder);
  auto settings = config();
  // Nothing takes the file from the folder: the entry stays sending for the whole test.
  settings.printers = {printer::parse_printer_argument("slow=hotfolder:" + hot_folder.string() +
                                                       "?pickup_timeout_s=600")};
  start(settings);
  auto print_params = kParams;
  print_params["print"] = {{"printer", "slow"}};
  const auto printing = finished_part(port(), print_params);
  const auto plain = finished_part(port());
  server_.reset();

  settings.retention_age = std::chrono::days(1);
  settings.retention_budget_bytes = 1;  // every job's files are over it
  start(settings, std::make_unique<HoldingEngine>());
  const auto running = upload_part(port());
  wait_for_state(port(), running, {"running"});
  const auto queued = upload_part(port());
  wait_until_gone(plain);

  server_->service().apply_retention(server::now_ms() + 100 * kDayMs);
  EXPECT_EQ(status_of(plain), 410u);
  for (const auto& id : {printing, running, queued}) {
    EXPECT_EQ(status_of(id), 200u) << id;
    EXPECT_TRUE(fs::exists(job_dir(id))) << id;
  }
  const auto refused = http_request(port(), {"DELETE", "/api/v1/jobs/" + printing, {}, ""});
  EXPECT_EQ(refused.status, 409u) << refused.body;
  EXPECT_TRUE(fs::exists(job_dir(printing) / "result.wrl"));
}

TEST_F(Retention, DeleteOfAFinishedJobRemovesItAnd410Follows) {
  start(config());
  const auto id = finished_part(port());
  ASSERT_TRUE(fs::exists(job_dir(id) / "report.json"));
  const auto deleted = http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""});
  EXPECT_EQ(deleted.status, 204u) << deleted.body;
  EXPECT_TRUE(deleted.body.empty());
  EXPECT_FALSE(fs::exists(job_dir(id)));
  for (const auto& suffix : {"", "/events", "/result.wrl", "/report.json", "/preview.png"}) {
    const auto answer = http_get(port(), "/api/v1/jobs/" + id + suffix);
    EXPECT_EQ(answer.status, 410u) << suffix << ": " << answer.body;
    EXPECT_EQ(answer.json()["error"]["code"], "gone") << suffix;
  }
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""}).status, 410u);
  // A job that never was stays 404.
  EXPECT_EQ(status_of("0123456789abcdef0123456789abcdef"), 404u);

  // The tombstone is durable, and the state events went with the row.
  start(config());
  EXPECT_EQ(status_of(id), 410u);
  EXPECT_TRUE(server_->service().events_after(id, 0).empty());
}

TEST_F(Retention, ReserveRefusesAnUploadFromItsHeadersAndTheServerKeepsServing) {
  auto settings = config();
  // 200 MB above what is free now: an upload claiming 400 MB would cross the reserve, a small
  // one does not (unless something else writes 200 MB meanwhile).
  const std::uint64_t margin = 200'000'000;
  settings.free_space_reserve_bytes = server::free_bytes(dir_) - margin;
  settings.upload_limit_bytes = 1ull << 30;
  start(settings);
  const auto answer = raw_exchange(port(),
                                   "POST /api/v1/jobs?filename=big.ply HTTP/1.1\r\n"
                                   "Host: x\r\nContent-Type: application/octet-stream\r\n"
                                   "Content-Length: 400000000\r\n\r\n");
  ASSERT_TRUE(answer) << "closed without an answer";
  EXPECT_EQ(answer->status, 507u) << answer->body;
  EXPECT_EQ(answer->json()["error"]["code"], "insufficient_storage");
  EXPECT_EQ(answer->json()["error"]["field"], "Content-Length");
  EXPECT_EQ(files_under(dir_ / "uploads"), 0u) << "refused before any body byte was stored";

  EXPECT_EQ(http_get(port(), "/healthz").status, 200u);
  const auto id = finished_part(port());
  EXPECT_EQ(status_of(id), 200u);
  const auto metrics = http_get(port(), "/metrics").body;
  EXPECT_NE(metrics.find("countershade_data_reserve_bytes " +
                         std::to_string(settings.free_space_reserve_bytes)),
            std::string::npos)
      << metrics;
}

TEST_F(Retention, MetricsShowTheDataDirAndItsFreeSpace) {
  start(config());
  const auto gauge = [&](const std::string& name) {
    const auto text = http_get(port(), "/metrics").body;
    const auto at = text.find("\n" + name + " ");
    EXPECT_NE(at, std::string::npos) << name << " missing:\n" << text;
    return at == std::string::npos ? 0.0 : std::stod(text.substr(at + name.size() + 2));
  };
  const auto before = gauge("countershade_data_bytes");
  // 2562 vertices: results far larger than what the database's log grows by meanwhile.
  const auto id = finished_part(port(), kParams, 4);
  const auto job_bytes = static_cast<double>(server::folder_bytes(job_dir(id)));
  ASSERT_GT(job_bytes, 100'000.0);
  const auto with_job = gauge("countershade_data_bytes");
  EXPECT_GE(with_job, before + job_bytes);
  EXPECT_GT(gauge("countershade_data_free_bytes"), 0.0);
  ASSERT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""}).status, 204u);
  EXPECT_LT(gauge("countershade_data_bytes"), with_job - job_bytes / 2);
}

}  // namespace
}  // namespace countershade::testing
