// Several countershade-server processes sharing one PostgreSQL store and one data dir, as
// nodes on several machines would (issue 17): an API node takes the uploads and serves
// everything, three worker nodes run the jobs with the real engine. One worker is killed
// (SIGKILL) while it runs a job: that job's lease runs out, another worker runs it again as
// attempt 2, and every job ends succeeded exactly once; an event stream opened at the API node
// follows a job that a worker runs. Leases are short (2 s, heartbeat 1 s) to keep it quick.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <memory>
#include <thread>

#include "server/jobs/pg_job_store.h"
#include "server/storage/pg_connection.h"
#include "support/pg_cluster.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

using std::chrono::milliseconds;

class StoreNodesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (PgCluster::shared() == nullptr) GTEST_SKIP() << PgCluster::missing_reason();
    url_ = PgCluster::shared()->fresh_schema_url();
    dir_ = make_temp_dir("store-nodes");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<ChildServer> node(const std::string& role,
                                    const std::vector<std::string>& extra_args = {}) {
    std::vector<std::string> args{"--store", url_,       "--role",
                                  role,      "--config", (dir_ / "lease.json").string()};
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    return std::make_unique<ChildServer>(dir_, args);
  }

  std::string url_;
  std::filesystem::path dir_;
};

std::string upload(std::uint16_t port, const std::string& mesh) {
  const auto created = upload_raw(port, mesh, "?filename=ball.ply&params=%7B%22rays%22%3A32%7D");
  EXPECT_EQ(created.status, 201u) << created.body;
  return created.json()["id"].get<std::string>();
}

TEST_F(StoreNodesTest, ThreeWorkersAndAnApiNodeWithAWorkerKilledMidJob) {
  std::filesystem::create_directories(dir_);
  std::ofstream(dir_ / "lease.json") << R"({"lease_seconds": 2, "heartbeat_seconds": 1})";
  const auto api = node("api");
  std::vector<std::unique_ptr<ChildServer>> workers;
  workers.reserve(3);
  for (int i = 0; i < 3; ++i) workers.push_back(node("worker"));

  // A worker node runs jobs only; it is monitored all the same.
  EXPECT_EQ(http_get(workers[0]->port(), "/api/v1/jobs").status, 404u);
  EXPECT_EQ(http_get(workers[0]->port(), "/healthz").status, 200u);
  EXPECT_EQ(http_get(api->port(), "/healthz").status, 200u);

  const auto mesh = sphere_ply(4);  // 2562 vertices: long enough to be killed while running
  std::vector<std::string> ids;
  ids.reserve(10);
  for (int i = 0; i < 9; ++i) ids.push_back(upload(api->port(), mesh));
  // Followed at the API node from before it runs; the stream ends at its final state.
  const auto followed = upload(api->port(), mesh);
  ids.push_back(followed);
  auto stream = std::async(std::launch::async, [&] {
    return read_events(api->port(), "/api/v1/jobs/" + followed + "/events", {},
                       std::chrono::seconds(120));
  });

  // Kill the worker whose pid holds the first running lease ("host:pid").
  pg::Connection store(url_);
  std::string killed_job;
  std::int64_t killed_at_ms = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (killed_job.empty() && std::chrono::steady_clock::now() < deadline) {
    const auto rows = store.exec(
        "SELECT id, lease_owner FROM jobs WHERE state = 'running' AND lease_owner IS NOT NULL"
        " LIMIT 1");
    if (rows.rows() == 1) {
      const auto owner = rows.text(0, 1);
      const int pid = std::stoi(owner.substr(owner.rfind(':') + 1));
      for (auto& worker : workers) {
        if (worker->pid() == pid) {
          worker->kill_now();
          killed_job = rows.text(0, 0);
          killed_at_ms = server::now_ms();
        }
      }
    }
    std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_FALSE(killed_job.empty()) << "no job was seen running";

  for (const auto& id : ids) {
    const auto done = wait_for_state(api->port(), id, {"succeeded", "failed", "canceled"});
    EXPECT_EQ(done["state"], "succeeded") << id << ": " << done.dump();
  }
  // Each job succeeded exactly once: one "succeeded" event, its last.
  server::PgJobStore reader(url_);
  for (const auto& id : ids) {
    const auto events = reader.events_after(id, 0);
    int successes = 0;
    for (const auto& event : events) successes += event.state == api::JobState::succeeded;
    EXPECT_EQ(successes, 1) << id;
    EXPECT_EQ(events.back().state, api::JobState::succeeded) << id;
  }
  // The killed worker's job went back to queued when its lease ran out, and ran again.
  std::vector<api::JobState> states;
  for (const auto& event : reader.events_after(killed_job, 0)) states.push_back(event.state);
  using enum api::JobState;
  EXPECT_EQ(states, (std::vector<api::JobState>{queued, running, queued, running, succeeded}));
  // Information, not a check (a loaded machine may take longer): the takeover time, which
  // should be within the lease plus one heartbeat of the kill.
  const auto events = reader.events_after(killed_job, 0);
  std::printf(
      "lease takeover: requeued %lld ms after the kill (lease 2000 ms, heartbeat 1000 ms)\n",
      static_cast<long long>(events[2].at_ms - killed_at_ms));
  EXPECT_EQ(reader.find(killed_job)->attempts, 2);
  EXPECT_EQ(http_get(api->port(), "/api/v1/jobs/" + killed_job + "/result.wrl").status, 200u);

  // The stream at the API node saw the worker's events, in order, to the end.
  std::vector<std::string> streamed;
  int progress_events = 0;
  for (const auto& event : stream.get()) {
    if (event.event == "state") streamed.push_back(event.data["state"]);
    progress_events += event.event == "progress" ? 1 : 0;
  }
  EXPECT_GT(progress_events, 0) << "the worker's progress did not reach the API node";
  ASSERT_FALSE(streamed.empty());
  EXPECT_EQ(streamed.front(), "queued");
  EXPECT_EQ(streamed.back(), "succeeded");

  const auto metrics = http_get(api->port(), "/metrics").body;
  EXPECT_NE(metrics.find("countershade_queue_depth 0\n"), std::string::npos) << metrics;
  int claims = 0;
  for (auto& worker : workers) {
    if (worker->pid() <= 0) continue;
    const auto text = http_get(worker->port(), "/metrics").body;
    const std::string sample = "\ncountershade_store_claims_total ";
    const auto at = text.find(sample);
    ASSERT_NE(at, std::string::npos) << text;
    claims += std::stoi(text.substr(at + sample.size()));
  }
  // The two survivors claimed at least the jobs the killed one did not finish, and its rerun.
  EXPECT_GE(claims, 2);
}

// A job with a print request that a worker-only node runs: the API node, which runs the
// spooler, spools it as soon as its relay hears of the success (it hears of the job's every
// event), not at its next start; exactly one entry, and a restart of the API node adds none.
TEST_F(StoreNodesTest, TheApiNodeSpoolsOnceAJobAWorkerNodeRan) {
  std::filesystem::create_directories(dir_ / "hot");
  std::ofstream(dir_ / "lease.json") << "{}";
  const std::vector<std::string> printer{"--printer", "lab=hotfolder:" + (dir_ / "hot").string()};
  auto api = node("api", printer);
  const auto worker = node("worker");

  // params {"rays": 32, "print": {"printer": "lab"}}
  const auto created =
      upload_raw(api->port(), sphere_ply(2),
                 "?filename=ball.ply&params=%7B%22rays%22%3A32%2C%22print%22%3A%7B%22printer%22"
                 "%3A%22lab%22%7D%7D");
  ASSERT_EQ(created.status, 201u) << created.body;
  const std::string id = created.json()["id"];
  const auto done = wait_for_state(api->port(), id, {"succeeded", "failed", "canceled"});
  ASSERT_EQ(done["state"], "succeeded") << done.dump();

  const auto entries = [&] {
    return http_get(api->port(), "/api/v1/spool?job_id=" + id).json()["entries"];
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline &&
         (entries().empty() || entries()[0]["state"] != "completed")) {
    std::this_thread::sleep_for(milliseconds(20));
  }
  ASSERT_EQ(entries().size(), 1u) << "the API node did not spool the worker's job";
  const auto entry_id = entries()[0]["id"].get<std::int64_t>();
  EXPECT_EQ(entries()[0]["state"], "completed");
  EXPECT_EQ(http_get(api->port(), "/api/v1/jobs/" + id).json()["spool_entry"]["id"], entry_id);
  EXPECT_TRUE(
      std::filesystem::exists(dir_ / "hot" / (id + "." + std::to_string(entry_id) + ".wrl")));

  // The start's unspooled prints find the request done.
  api.reset();
  api = node("api", printer);
  std::this_thread::sleep_for(milliseconds(300));
  ASSERT_EQ(entries().size(), 1u);
  EXPECT_EQ(entries()[0]["id"], entry_id);
}

}  // namespace
}  // namespace countershade::testing
