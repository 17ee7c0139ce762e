// A worker node that loses PostgreSQL while it runs a job (issue 17): the test stops the whole
// cluster for 10 s with pg_ctl, then starts it again on the same port, while an API node and a
// worker node (the real countershade-server, as processes) go on running. With a lease longer
// than the outage the worker rides it out: its renewals fail meanwhile, its commit is tried
// again until the store is back, and the job succeeds as its first attempt. With a shorter
// lease it gives the job up: the run stops once its lease is over, the job is requeued when the
// store is back and runs again as attempt 2. Either way the job ends succeeded exactly once,
// with whole results that are the committing attempt's, no attempt folder is left behind, and
// the worker process is still there and claims the next job.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "server/jobs/pg_job_store.h"
#include "server/storage/pg_connection.h"
#include "support/job_results.h"
#include "support/pg_cluster.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using enum api::JobState;

constexpr seconds kOutage{10};

class StoreOutageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (PgCluster::shared() == nullptr) GTEST_SKIP() << PgCluster::missing_reason();
    url_ = PgCluster::shared()->fresh_schema_url();
    dir_ = make_temp_dir("store-outage");
  }
  void TearDown() override {
    // A failed check must not leave the next test without its database.
    if (stopped_) PgCluster::shared()->start();
    std::filesystem::remove_all(dir_);
  }

  std::unique_ptr<ChildServer> node(const std::string& role) {
    return std::make_unique<ChildServer>(
        dir_, std::vector<std::string>{"--store", url_, "--role", role, "--config",
                                       (dir_ / "lease.json").string()});
  }

  void write_lease(int lease_seconds, int heartbeat_seconds) {
    std::filesystem::create_directories(dir_);
    std::ofstream(dir_ / "lease.json") << "{\"lease_seconds\": " << lease_seconds
                                       << ", \"heartbeat_seconds\": " << heartbeat_seconds << "}";
  }

  std::string upload(std::uint16_t port, int subdivisions) {
    const auto created = upload_raw(port, sphere_ply(subdivisions),
                                    "?filename=ball.ply&params=%7B%22rays%22%3A64%7D");
    EXPECT_EQ(created.status, 201u) << created.body;
    return created.json()["id"].get<std::string>();
  }

  /// Waits for the job's row to say running (a worker claimed it); false after 60 s.
  bool wait_running(const std::string& id) {
    pg::Connection store(url_);
    const auto deadline = std::chrono::steady_clock::now() + seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      if (store.exec("SELECT state FROM jobs WHERE id = $1", {id}).text(0, 0) == "running") {
        return true;
      }
      std::this_thread::sleep_for(milliseconds(5));
    }
    return false;
  }

  /// Stops the cluster, checks what the nodes say meanwhile, starts it again after kOutage.
  /// Returns the time it was stopped (ms since the epoch).
  std::int64_t outage(ChildServer& api, ChildServer& worker) {
    PgCluster::shared()->stop();
    stopped_ = true;
    const auto stopped_at_ms = server::now_ms();
    std::this_thread::sleep_for(milliseconds(500));
    // Both nodes notice: /healthz says the store cannot be reached.
    EXPECT_EQ(http_get(worker.port(), "/healthz").status, 503u);
    EXPECT_EQ(http_get(api.port(), "/healthz").status, 503u);
    std::this_thread::sleep_for(kOutage - milliseconds(500));
    EXPECT_TRUE(worker.alive()) << "the worker died while the store was down";
    EXPECT_TRUE(api.alive()) << "the API node died while the store was down";
    PgCluster::shared()->start();
    stopped_ = false;
    return stopped_at_ms;
  }

  struct Cut {
    std::unique_ptr<ChildServer> api;
    std::unique_ptr<ChildServer> worker;
    std::string job_id;
    std::int64_t stopped_at_ms = 0;
  };
  /// An API node and a worker node (leases of `lease_seconds`, a heartbeat every second); a
  /// job of 10242 vertices, and the outage while the worker runs it.
  Cut cut_while_running(int lease_seconds) {
    write_lease(lease_seconds, 1);
    Cut cut{node("api"), node("worker"), "", 0};
    cut.job_id = upload(cut.api->port(), 5);
    EXPECT_TRUE(wait_running(cut.job_id)) << "the worker did not claim the job";
    if (!::testing::Test::HasFailure()) cut.stopped_at_ms = outage(*cut.api, *cut.worker);
    return cut;
  }

  /// The job succeeded exactly once, as attempt `attempts`, with whole results that are the
  /// committing attempt's and no attempt folder left; returns its state events.
  std::vector<api::JobEvent> check_job(std::uint16_t api_port, const std::string& id,
                                       int attempts) {
    const auto done = wait_for_state(api_port, id, {"succeeded", "failed", "canceled"});
    EXPECT_EQ(done["state"], "succeeded") << done.dump();
    server::PgJobStore reader(url_);
    const auto job = reader.find(id);
    EXPECT_TRUE(job.has_value());
    if (!job) return {};
    EXPECT_EQ(job->attempts, attempts);
    EXPECT_EQ(result_problem(api_port, id, job->report, dir_.string()), "");
    for (const auto& entry : std::filesystem::directory_iterator(dir_ / "jobs" / id)) {
      EXPECT_FALSE(entry.path().filename().string().starts_with("attempt-")) << entry.path();
    }
    return reader.events_after(id, 0);
  }

  /// The worker is still the one it was, and claims a job queued after the outage.
  void check_worker_claims_again(ChildServer& api, ChildServer& worker, int claims_before) {
    EXPECT_EQ(http_get(worker.port(), "/healthz").status, 200u);
    EXPECT_EQ(http_get(api.port(), "/healthz").status, 200u);
    const auto next = upload(api.port(), 2);
    const auto done = wait_for_state(api.port(), next, {"succeeded", "failed", "canceled"});
    EXPECT_EQ(done["state"], "succeeded") << done.dump();
    EXPECT_TRUE(worker.alive());
    const auto text = http_get(worker.port(), "/metrics").body;
    const std::string sample = "\ncountershade_store_claims_total ";
    const auto at = text.find(sample);
    ASSERT_NE(at, std::string::npos) << text;
    EXPECT_EQ(std::stoi(text.substr(at + sample.size())), claims_before + 1);
  }

  std::string url_;
  std::filesystem::path dir_;
  bool stopped_ = false;
};

std::vector<api::JobState> states_of(const std::vector<api::JobEvent>& events) {
  std::vector<api::JobState> states;
  states.reserve(events.size());
  for (const auto& event : events) states.push_back(event.state);
  return states;
}

TEST_F(StoreOutageTest, AWorkerRidesOutAStopShorterThanItsLease) {
  auto [api, worker, id, stopped_at_ms] = cut_while_running(30);
  if (HasFailure()) return;

  const auto events = check_job(api->port(), id, 1);
  EXPECT_EQ(states_of(events), (std::vector<api::JobState>{queued, running, succeeded}));
  // The commit came after the outage began: the run went on through it (or its commit waited
  // for the store), it was not over before.
  ASSERT_EQ(events.size(), 3u);
  EXPECT_GE(events.back().at_ms, stopped_at_ms);
  check_worker_claims_again(*api, *worker, 1);
}

TEST_F(StoreOutageTest, AWorkerWhoseLeaseRunsOutInTheStopGivesTheJobBack) {
  auto [api, worker, id, stopped_at_ms] = cut_while_running(3);
  if (HasFailure()) return;
  const auto restarted_at_ms = stopped_at_ms + std::chrono::milliseconds(kOutage).count();

  const auto events = check_job(api->port(), id, 2);
  EXPECT_EQ(states_of(events),
            (std::vector<api::JobState>{queued, running, queued, running, succeeded}));
  // Requeued once the store was back (the lease had run out in the outage), not before.
  ASSERT_EQ(events.size(), 5u);
  EXPECT_GE(events[2].at_ms, restarted_at_ms);
  check_worker_claims_again(*api, *worker, 2);
}

}  // namespace
}  // namespace countershade::testing
