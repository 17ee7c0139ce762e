// Auto-batching through the HTTP API against the real server and the real engine (issue 14):
// prints to a printer with auto_batch_minutes wait, and once the oldest has waited the window
// they are packed into one build and printed as one spool entry; with the option off a print is
// spooled at once; a restart while prints wait, a crash after the batch was planned and one
// after it was spooled (before it was marked), and a kill -9 of the server each print the batch
// exactly once.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <set>
#include <thread>

#include "api/job.h"
#include "engine/base/sqlite_database.h"
#include "printer/printer_config.h"
#include "server/jobs/job_store.h"
#include "server/jobs/open_build_store.h"
#include "server/storage/pg_connection.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kWindowMinutes = 0.03;  // 1.8 s

HttpResponse print_to(std::uint16_t port, const std::string& job, const std::string& printer) {
  return http_request(port, {"POST",
                             "/api/v1/jobs/" + job + "/print",
                             {{"Content-Type", "application/json"}},
                             json{{"printer", printer}}.dump()});
}

/// The job's document once its batch was spooled (auto_batch.spool_entry_id set), or the last
/// one seen after 120 s.
json wait_until_spooled(std::uint16_t port, const std::string& job) {
  json document;
  for (int i = 0; i < 1200; ++i) {
    document = http_get(port, "/api/v1/jobs/" + job).json();
    if (document.contains("auto_batch") && !document["auto_batch"]["spool_entry_id"].is_null()) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return document;
}

json spool_entries(std::uint16_t port) {
  return http_get(port, "/api/v1/spool?printer=z1").json()["entries"];
}

std::set<std::string> ticket_parts(const json& entry) {
  return {entry["ticket"]["parts"].begin(), entry["ticket"]["parts"].end()};
}

class AutoBatch : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("auto-batch"); }
  void TearDown() override {
    server_.reset();
    fs::remove_all(dir_);
  }
  server::ServerConfig config(double minutes) const {
    auto config = test_config(dir_ / "data");
    // Its folder is not mounted: a print stays pending (retried), so it can be looked at.
    config.printers = {
        printer::parse_printer_argument("z1=hotfolder:" + (dir_ / "not-mounted").string())};
    config.printers[0].auto_batch_minutes = minutes;
    return config;
  }
  void start(double minutes) {
    server_.reset();
    server_ = std::make_unique<TestServer>(config(minutes));
  }
  std::uint16_t port() const { return server_->port(); }
  /// The store's batch builds not settled, or all of them marked so: on whichever store the
  /// test's server has (SQLite's file, or its PostgreSQL schema).
  std::int64_t unsettled_batches() const {
    return store_count("SELECT COUNT(*) FROM batch_builds WHERE NOT settled");
  }
  void unsettle_batches() const { (void)store_count("UPDATE batch_builds SET settled = false"); }
  std::int64_t store_count(const std::string& sql) const {
    const auto store = config(0).store;
    if (store != "sqlite") {
      const auto rows = pg::Connection(store).exec(sql);
      return rows.rows() == 1 ? rows.int64(0, 0) : 0;
    }
    sqlite::Database db(dir_ / "data" / "countershade.db");
    auto query = db.prepare(sql);
    return query.step() ? query.column_int64(0) : 0;
  }

  /// Both jobs went into one build, spooled once as one entry listing both.
  void expect_one_build_and_entry(const std::vector<std::string>& jobs) {
    const auto a = wait_until_spooled(port(), jobs[0]);
    const auto b = wait_until_spooled(port(), jobs[1]);
    ASSERT_FALSE(a["auto_batch"]["spool_entry_id"].is_null()) << a.dump();
    ASSERT_FALSE(b["auto_batch"]["spool_entry_id"].is_null()) << b.dump();
    const auto build_id = a["auto_batch"]["build_id"].get<std::string>();
    EXPECT_EQ(b["auto_batch"]["build_id"], build_id);
    EXPECT_EQ(b["auto_batch"]["spool_entry_id"], a["auto_batch"]["spool_entry_id"]);
    const auto build = http_get(port(), "/api/v1/builds/" + build_id).json();
    EXPECT_EQ(build["state"], "succeeded");
    EXPECT_EQ(build["printer"], "z1");
    EXPECT_EQ(build["report"]["parts"].size(), 2u);
    const auto entries = spool_entries(port());
    ASSERT_EQ(entries.size(), 1u) << entries.dump();
    EXPECT_EQ(entries[0]["id"], a["auto_batch"]["spool_entry_id"]);
    EXPECT_EQ(entries[0]["job_id"], build_id);
    EXPECT_EQ(ticket_parts(entries[0]), std::set<std::string>(jobs.begin(), jobs.end()));
    // The jobs' own prints were not spooled.
    for (const auto& job : jobs) {
      EXPECT_TRUE(http_get(port(), "/api/v1/spool?job_id=" + job).json()["entries"].empty());
    }
  }

  fs::path dir_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(AutoBatch, TwoPrintsWithinTheWindowGoOutAsOneBuildAndOneSpoolEntry) {
  start(kWindowMinutes);
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 25)};
  std::int64_t first_wait_ms = 0;
  for (const auto& job : jobs) {
    const auto printed = print_to(port(), job, "z1");
    ASSERT_EQ(printed.status, 202u) << printed.body;
    const auto batch = printed.json()["auto_batch"];
    EXPECT_EQ(batch["printer"], "z1");
    EXPECT_TRUE(batch["build_id"].is_null());
    EXPECT_TRUE(batch["spool_entry_id"].is_null());
    const auto since = api::parse_timestamp(batch["waiting_since"].get<std::string>());
    if (first_wait_ms == 0) first_wait_ms = since;
    // Due when the printer's oldest waiting print has waited the window.
    EXPECT_EQ(api::parse_timestamp(batch["due_at"].get<std::string>()),
              first_wait_ms + static_cast<std::int64_t>(kWindowMinutes * 60'000));
  }
  // Waiting: nothing spooled, and the job's document says so.
  EXPECT_TRUE(spool_entries(port()).empty());
  const auto waiting = http_get(port(), "/api/v1/jobs/" + jobs[0]).json();
  EXPECT_EQ(waiting["auto_batch"]["printer"], "z1");
  EXPECT_TRUE(waiting["spool_entry"].is_null());

  expect_one_build_and_entry(jobs);
  // The build was planned no earlier than the window after the first print.
  const auto build_id =
      http_get(port(), "/api/v1/jobs/" + jobs[0]).json()["auto_batch"]["build_id"];
  const auto build = http_get(port(), "/api/v1/builds/" + build_id.get<std::string>()).json();
  EXPECT_GE(api::parse_timestamp(build["created_at"].get<std::string>()),
            first_wait_ms + static_cast<std::int64_t>(kWindowMinutes * 60'000));
  // Printed again by hand after its batch went out, a job waits for a new batch.
  const auto again = print_to(port(), jobs[0], "z1");
  ASSERT_EQ(again.status, 202u) << again.body;
  EXPECT_TRUE(again.json()["auto_batch"]["build_id"].is_null());
}

// Two 150 mm balls need a Z450 build each (builds_test.cpp): the batch becomes two builds,
// each spooled once, and every job names the build and entry it went to.
TEST_F(AutoBatch, JobsThatDoNotFitOneBuildGoOutInTheBatchsNextBuild) {
  start(kWindowMinutes);
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 150),
                                         succeeded_sphere_job(port(), 150)};
  for (const auto& job : jobs) ASSERT_EQ(print_to(port(), job, "z1").status, 202u);
  const auto a = wait_until_spooled(port(), jobs[0]);
  const auto b = wait_until_spooled(port(), jobs[1]);
  ASSERT_FALSE(a["auto_batch"]["spool_entry_id"].is_null()) << a.dump();
  ASSERT_FALSE(b["auto_batch"]["spool_entry_id"].is_null()) << b.dump();
  EXPECT_NE(a["auto_batch"]["build_id"], b["auto_batch"]["build_id"]);
  EXPECT_NE(a["auto_batch"]["spool_entry_id"], b["auto_batch"]["spool_entry_id"]);
  const auto entries = spool_entries(port());
  ASSERT_EQ(entries.size(), 2u) << entries.dump();
  std::set<std::string> printed;
  for (const auto& entry : entries) {
    const auto parts = ticket_parts(entry);
    ASSERT_EQ(parts.size(), 1u) << entry.dump();
    printed.insert(*parts.begin());
    const auto build = http_get(port(), "/api/v1/builds/" + entry["job_id"].get<std::string>());
    EXPECT_EQ(build.json()["report"]["parts"].size(), 1u);
  }
  EXPECT_EQ(printed, std::set<std::string>(jobs.begin(), jobs.end()));
}

// Until its batch is spooled a job is waiting to print: DELETE is 409; once the batch went out
// (the build holds its own print file) it may be removed.
TEST_F(AutoBatch, AJobIsWaitingToPrintUntilItsBatchIsSpooled) {
  start(kWindowMinutes);
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 25)};
  for (const auto& job : jobs) ASSERT_EQ(print_to(port(), job, "z1").status, 202u);
  const auto refused = http_request(port(), {"DELETE", "/api/v1/jobs/" + jobs[1], {}, ""});
  EXPECT_EQ(refused.status, 409u) << refused.body;
  expect_one_build_and_entry(jobs);
  const auto removed = http_request(port(), {"DELETE", "/api/v1/jobs/" + jobs[1], {}, ""});
  EXPECT_EQ(removed.status, 204u) << removed.body;
}

TEST_F(AutoBatch, OffAPrintIsSpooledAtOnce) {
  start(0);
  const auto job = succeeded_sphere_job(port(), 20);
  const auto printed = print_to(port(), job, "z1");
  ASSERT_EQ(printed.status, 201u) << printed.body;
  EXPECT_EQ(printed.json()["job_id"], job);
  const auto document = http_get(port(), "/api/v1/jobs/" + job).json();
  EXPECT_TRUE(document["auto_batch"].is_null()) << document.dump();
  EXPECT_EQ(document["spool_entry"]["id"], printed.json()["id"]);
  EXPECT_EQ(spool_entries(port()).size(), 1u);
  EXPECT_TRUE(http_get(port(), "/api/v1/builds").json()["builds"].empty());
}

TEST_F(AutoBatch, AJobsAutomaticPrintWaitsForTheBatchToo) {
  start(kWindowMinutes);
  std::vector<std::string> jobs;
  for (double height : {20.0, 25.0}) {
    const json params = {{"rays", 16}, {"height_mm", height}, {"print", {{"printer", "z1"}}}};
    const auto created = upload_raw(port(), sphere_ply(2), "?filename=ball.ply",
                                    {{"X-Countershade-Params", params.dump()}});
    ASSERT_EQ(created.status, 201u) << created.body;
    jobs.push_back(created.json()["id"].get<std::string>());
  }
  expect_one_build_and_entry(jobs);
}

TEST_F(AutoBatch, PrintsWaitingAtARestartAreBatchedOnce) {
  start(kWindowMinutes);
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 25)};
  for (const auto& job : jobs) ASSERT_EQ(print_to(port(), job, "z1").status, 202u);
  server_.reset();  // within the window: both wait
  start(kWindowMinutes);
  expect_one_build_and_entry(jobs);
}

TEST_F(AutoBatch, ABatchPlannedButNotSpooledAtACrashIsSpooledOnce) {
  start(kWindowMinutes * 100);  // long enough that the server plans nothing itself
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 25)};
  for (const auto& job : jobs) ASSERT_EQ(print_to(port(), job, "z1").status, 202u);
  server_.reset();
  // As a crash right after the batch's transaction leaves it: the build queued, not spooled.
  const std::string build_id = std::string(31, 'e') + "0";
  {
    const auto store = server::open_build_store(config(0).store, dir_ / "data");
    api::Build build;
    build.id = build_id;
    build.request.jobs = jobs;
    build.request.printer = "z1";
    build.created_at_ms = server::now_ms();
    ASSERT_TRUE(store->insert_batch(build, "z1", std::nullopt));
    EXPECT_TRUE(store->waiting_prints().empty());
  }
  start(kWindowMinutes * 100);
  expect_one_build_and_entry(jobs);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + jobs[0]).json()["auto_batch"]["build_id"], build_id);
}

TEST_F(AutoBatch, ABatchSpooledButNotMarkedAtACrashIsNotSpooledAgain) {
  start(kWindowMinutes);
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 25)};
  for (const auto& job : jobs) ASSERT_EQ(print_to(port(), job, "z1").status, 202u);
  expect_one_build_and_entry(jobs);
  server_.reset();
  // As a crash between the spool's commit and the batch's mark leaves it.
  unsettle_batches();
  start(kWindowMinutes);
  // The batcher settles it again (finding the entry) without a second one.
  bool settled = false;
  for (int i = 0; i < 300 && !settled; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    settled = unsettled_batches() == 0;
  }
  EXPECT_TRUE(settled);
  expect_one_build_and_entry(jobs);
}

TEST_F(AutoBatch, AKillMinusNineWhilePrintsWaitLosesNoneAndPrintsOnce) {
  const auto data = dir_ / "child";
  const auto config_file = dir_ / "config.json";
  std::ofstream(config_file) << json{{"printers",
                                      {{{"name", "z1"},
                                        {"uri", "hotfolder:" + (dir_ / "not-mounted").string()},
                                        {"auto_batch_minutes", kWindowMinutes}}}}}
                                    .dump();
  std::vector<std::string> jobs;
  {
    ChildServer child(data, {"--config", config_file.string()});
    jobs = {succeeded_sphere_job(child.port(), 20), succeeded_sphere_job(child.port(), 25)};
    for (const auto& job : jobs) ASSERT_EQ(print_to(child.port(), job, "z1").status, 202u);
    child.kill_now();
  }
  ChildServer child(data, {"--config", config_file.string()});
  const auto a = wait_until_spooled(child.port(), jobs[0]);
  const auto b = wait_until_spooled(child.port(), jobs[1]);
  ASSERT_FALSE(a["auto_batch"]["spool_entry_id"].is_null()) << a.dump();
  EXPECT_EQ(b["auto_batch"]["spool_entry_id"], a["auto_batch"]["spool_entry_id"]);
  const auto entries = http_get(child.port(), "/api/v1/spool?printer=z1").json()["entries"];
  ASSERT_EQ(entries.size(), 1u) << entries.dump();
  EXPECT_EQ(ticket_parts(entries[0]), std::set<std::string>(jobs.begin(), jobs.end()));
}

}  // namespace
}  // namespace countershade::testing
