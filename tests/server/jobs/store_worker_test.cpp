// The worker loop on a shared PostgreSQL store, with a stand-in run in place of the engine
// (each run writes result.txt naming its worker and attempt): several workers share the jobs
// without running one twice, a worker whose lease ran out cannot commit or move its result
// over the newer attempt's, a NOTIFY starts a queued job long before the poll would, and a
// cancel asked on another node stops a run at a heartbeat. Waits have deadlines; no figure
// here is a timing measurement.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <future>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "server/jobs/store_worker.h"
#include "support/pg_cluster.h"
#include "support/sample_job.h"
#include "support/test_dirs.h"

namespace countershade::server {
namespace {

using api::JobState;
using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

/// Polls `done` every 10 ms for up to `limit`; true when it held.
template <typename Done>
bool wait_until(Done done, milliseconds limit = milliseconds(20'000)) {
  const auto deadline = Clock::now() + limit;
  while (!done()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(milliseconds(10));
  }
  return true;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

AttemptResult write_result(const std::string& worker, const Claim& claim,
                           const std::filesystem::path& out_dir) {
  std::ofstream(out_dir / "result.txt") << worker << " attempt " << claim.attempt;
  return {{{"worker", worker}}, std::nullopt};
}

/// A run that says it started, then works until its token asks it to stop, like the engine
/// checking at its checkpoints (a failure other than canceled if nothing stops it in time).
StoreWorkerHooks runs_until_stopped(std::promise<void>& running) {
  StoreWorkerHooks hooks;
  hooks.run = [&running](const Claim&, const std::filesystem::path&, std::stop_token stop) {
    running.set_value();
    const bool stopped = wait_until([&] { return stop.stop_requested(); });
    return AttemptResult{
        {}, JobFailure{stopped ? FailureCode::canceled : FailureCode::internal, "stopped"}};
  };
  return hooks;
}

class StoreWorkerTest : public testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    if (testing::PgCluster::shared() == nullptr) {
      GTEST_SKIP() << testing::PgCluster::missing_reason();
    }
    url_ = testing::PgCluster::shared()->fresh_schema_url();
    api_ = std::make_unique<PgJobStore>(url_);  // the node that takes uploads
  }

  std::string insert_job() {
    const api::Job job = testing::sample_job();
    api_->insert(job, nlohmann::json::object(), std::nullopt);
    return job.id;
  }

  StoreWorkerOptions options(const std::string& node) const {
    StoreWorkerOptions options;
    options.node = node;
    options.jobs_dir = dir_ / "jobs";
    options.lease = milliseconds(5'000);
    options.heartbeat = milliseconds(50);
    options.poll = milliseconds(2'000);
    return options;
  }

  std::vector<JobState> states(const std::string& id) {
    std::vector<JobState> states;
    for (const auto& event : api_->events_after(id, 0)) states.push_back(event.state);
    return states;
  }

  /// One job, running on worker "a" (on connections of its own) in a run that works until
  /// it is stopped.
  struct RunningJob {
    std::string id;
    std::promise<void> running;
    std::unique_ptr<PgJobStore> store;
    std::unique_ptr<StoreWorker> worker;
  };
  std::unique_ptr<RunningJob> start_running_job() {
    auto job = std::make_unique<RunningJob>();
    job->id = insert_job();
    job->store = std::make_unique<PgJobStore>(url_);
    job->worker = std::make_unique<StoreWorker>(*job->store, options("a"),
                                                runs_until_stopped(job->running), metrics_);
    job->worker->start();
    job->running.get_future().wait();
    return job;
  }

  std::string url_;
  std::unique_ptr<PgJobStore> api_;
  Metrics metrics_;
};

TEST_F(StoreWorkerTest, TwoWorkersRunEachOfTenJobsExactlyOnce) {
  std::mutex mutex;
  std::map<std::string, int> runs;
  const auto hooks = [&](const std::string& worker) {
    StoreWorkerHooks hooks;
    hooks.run = [&, worker](const Claim& claim, const std::filesystem::path& out_dir,
                            const std::stop_token&) {
      {
        const std::lock_guard lock(mutex);
        ++runs[claim.job_id];
      }
      return write_result(worker, claim, out_dir);
    };
    return hooks;
  };
  // Each worker on its own connections, as on two machines.
  PgJobStore store_a(url_);
  PgJobStore store_b(url_);
  StoreWorker a(store_a, options("a"), hooks("a"), metrics_);
  StoreWorker b(store_b, options("b"), hooks("b"), metrics_);
  a.start();
  b.start();
  std::vector<std::string> ids;
  ids.reserve(10);
  for (int i = 0; i < 10; ++i) ids.push_back(insert_job());
  ASSERT_TRUE(wait_until([&] { return api_->ids_in_state(JobState::succeeded).size() == 10; }));
  a.stop();
  b.stop();
  EXPECT_EQ(runs.size(), 10u);
  for (const auto& id : ids) {
    EXPECT_EQ(runs[id], 1) << id;
    const auto job = api_->find(id);
    EXPECT_EQ(job->attempts, 1) << id;
    EXPECT_EQ(states(id),
              (std::vector<JobState>{JobState::queued, JobState::running, JobState::succeeded}));
    // Moved into place, and the attempt's folder is gone.
    EXPECT_TRUE(read_text(dir_ / "jobs" / id / "result.txt").ends_with(" attempt 1")) << id;
    EXPECT_FALSE(std::filesystem::exists(StoreWorker::attempt_dir(dir_ / "jobs", id, 1)));
  }
}

TEST_F(StoreWorkerTest, AStalledWorkerLosesItsJobAndCannotCommitOverTheNewerAttempt) {
  const auto id = insert_job();
  // Worker a stalls inside its run and never renews (its heartbeat would come in an hour); its
  // lease is short, so worker b's sweep requeues the job and b runs it as attempt 2.
  std::promise<void> a_started;
  std::promise<void> release_a;
  auto released = release_a.get_future().share();
  StoreWorkerHooks stalled;
  stalled.run = [&](const Claim& claim, const std::filesystem::path& out_dir,
                    const std::stop_token&) {
    a_started.set_value();
    released.wait();
    return write_result("a", claim, out_dir);
  };
  auto a_options = options("a");
  a_options.lease = milliseconds(200);
  a_options.heartbeat = milliseconds(3'600'000);
  PgJobStore store_a(url_);
  StoreWorker a(store_a, a_options, stalled, metrics_);
  a.start();
  a_started.get_future().wait();

  Metrics b_metrics;
  StoreWorkerHooks healthy;
  healthy.run = [](const Claim& claim, const std::filesystem::path& out_dir,
                   const std::stop_token&) { return write_result("b", claim, out_dir); };
  PgJobStore store_b(url_);
  StoreWorker b(store_b, options("b"), healthy, b_metrics);
  b.start();
  ASSERT_TRUE(wait_until([&] { return api_->find(id)->state == JobState::succeeded; }));
  EXPECT_EQ(api_->find(id)->attempts, 2);
  EXPECT_EQ(read_text(dir_ / "jobs" / id / "result.txt"), "b attempt 2");

  // a wakes up and "succeeds": the commit is refused, its file stays out of the job's folder.
  release_a.set_value();
  ASSERT_TRUE(wait_until([&] { return a.running() == 0; }));
  a.stop();
  b.stop();
  EXPECT_EQ(api_->find(id)->state, JobState::succeeded);
  EXPECT_EQ(api_->find(id)->attempts, 2);
  EXPECT_EQ(read_text(dir_ / "jobs" / id / "result.txt"), "b attempt 2");
  EXPECT_FALSE(std::filesystem::exists(StoreWorker::attempt_dir(dir_ / "jobs", id, 1)));
  EXPECT_EQ(states(id),
            (std::vector<JobState>{JobState::queued, JobState::running, JobState::queued,
                                   JobState::running, JobState::succeeded}));
  const auto b_counts = b_metrics.render({});
  EXPECT_NE(b_counts.find("countershade_store_lease_expiries_total 1\n"), std::string::npos);
  EXPECT_NE(b_counts.find("countershade_store_claims_total 1\n"), std::string::npos);
}

TEST_F(StoreWorkerTest, ANotifyStartsAQueuedJobLongBeforeThePollWould) {
  std::promise<Clock::time_point> started;
  StoreWorkerHooks hooks;
  hooks.run = [&](const Claim& claim, const std::filesystem::path& out_dir,
                  const std::stop_token&) {
    started.set_value(Clock::now());
    return write_result("a", claim, out_dir);
  };
  auto slow_poll = options("a");
  slow_poll.poll = milliseconds(60'000);
  PgJobStore store_a(url_);
  StoreWorker a(store_a, slow_poll, hooks, metrics_);
  a.start();
  // Lets the worker's first claim find nothing and settle into its wait: if it has not yet,
  // it takes the job without a notification and this test proves less, never fails wrongly.
  std::this_thread::sleep_for(milliseconds(300));
  const auto queued_at = Clock::now();
  insert_job();
  auto future = started.get_future();
  // A tenth of the poll interval, a generous margin for a loaded machine: NOTIFY or nothing.
  ASSERT_EQ(future.wait_for(slow_poll.poll / 10), std::future_status::ready)
      << "no start within " << (slow_poll.poll / 10).count() << " ms: no NOTIFY arrived";
  EXPECT_LT(future.get() - queued_at, slow_poll.poll / 10);
  a.stop();
}

TEST_F(StoreWorkerTest, ACancelAskedOnAnotherNodeStopsTheRunAtAHeartbeat) {
  const auto a = start_running_job();
  const auto& id = a->id;
  api_->set_cancel_requested(id);  // the API node's DELETE
  ASSERT_TRUE(wait_until([&] { return api_->find(id)->state == JobState::canceled; }));
  a->worker->stop();
  EXPECT_EQ(states(id),
            (std::vector<JobState>{JobState::queued, JobState::running, JobState::canceled}));
}

TEST_F(StoreWorkerTest, StopGivesTheRunningJobBack) {
  const auto a = start_running_job();
  a->worker->stop();
  EXPECT_EQ(api_->find(a->id)->state, JobState::queued);
  EXPECT_EQ(api_->find(a->id)->attempts, 1);
}

// The store goes away under a running job (the cluster stopped, as a network cut would): a
// short outage only delays the commit, a longer one than the lease gives the job back, and it
// runs again once the store is back. Either way it ends succeeded once, its results from the
// attempt that committed. Checks read through a store opened after the outage.
TEST_F(StoreWorkerTest, AStoreOutageShorterThanTheLeaseOnlyDelaysTheCommit) {
  const auto id = insert_job();
  std::promise<void> running;
  std::promise<void> release;
  auto released = release.get_future().share();
  StoreWorkerHooks hooks;
  hooks.run = [&](const Claim& claim, const std::filesystem::path& out_dir,
                  const std::stop_token&) {
    running.set_value();
    released.wait();
    return write_result("a", claim, out_dir);
  };
  auto long_lease = options("a");
  long_lease.lease = milliseconds(30'000);
  long_lease.poll = milliseconds(200);
  PgJobStore store_a(url_);
  StoreWorker a(store_a, long_lease, hooks, metrics_);
  a.start();
  running.get_future().wait();
  testing::PgCluster::shared()->stop();
  release.set_value();  // finishes while the store is down: its commit fails, and is tried again
  std::this_thread::sleep_for(milliseconds(1'000));
  testing::PgCluster::shared()->start();
  PgJobStore after(url_);
  ASSERT_TRUE(wait_until([&] { return after.find(id)->state == JobState::succeeded; }));
  a.stop();
  EXPECT_EQ(after.find(id)->attempts, 1);
  EXPECT_EQ(read_text(dir_ / "jobs" / id / "result.txt"), "a attempt 1");
}

TEST_F(StoreWorkerTest, AStoreOutageLongerThanTheLeaseGivesTheJobBackToRunAgain) {
  const auto id = insert_job();
  std::promise<void> running;
  std::promise<void> stopped;
  StoreWorkerHooks hooks;
  hooks.run = [&](const Claim& claim, const std::filesystem::path& out_dir,
                  const std::stop_token& stop) {
    if (claim.attempt > 1) return write_result("a", claim, out_dir);
    running.set_value();
    // Stopped by the worker itself once its lease has run out with the store unreachable.
    const bool stopped_in_time = wait_until([&] { return stop.stop_requested(); });
    stopped.set_value();
    return AttemptResult{
        {}, JobFailure{stopped_in_time ? FailureCode::canceled : FailureCode::internal, "stopped"}};
  };
  auto short_lease = options("a");
  short_lease.lease = milliseconds(1'000);
  short_lease.heartbeat = milliseconds(200);
  short_lease.poll = milliseconds(200);
  PgJobStore store_a(url_);
  StoreWorker a(store_a, short_lease, hooks, metrics_);
  a.start();
  running.get_future().wait();
  testing::PgCluster::shared()->stop();
  ASSERT_EQ(stopped.get_future().wait_for(std::chrono::seconds(20)), std::future_status::ready);
  testing::PgCluster::shared()->start();
  PgJobStore after(url_);
  ASSERT_TRUE(wait_until([&] { return after.find(id)->state == JobState::succeeded; }));
  a.stop();
  EXPECT_EQ(after.find(id)->attempts, 2);
  EXPECT_EQ(read_text(dir_ / "jobs" / id / "result.txt"), "a attempt 2");
  std::vector<JobState> states;
  for (const auto& event : after.events_after(id, 0)) states.push_back(event.state);
  EXPECT_EQ(states, (std::vector<JobState>{JobState::queued, JobState::running, JobState::queued,
                                           JobState::running, JobState::succeeded}));
}

}  // namespace
}  // namespace countershade::server
