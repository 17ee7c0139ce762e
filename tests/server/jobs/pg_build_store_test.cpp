// The build store on PostgreSQL (issue 17), as two api nodes use it: two stores on one schema.
// Two batch planners racing over the same waiting prints put each job into one batch build
// only; a build running on a live node is not "abandoned" to another, one whose node is gone
// is; a run whose lock a lost connection dropped takes it back, or is fenced out by the run
// another node started meanwhile; one node at a time leads the batch rounds; and a build's row
// reads back as written.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <thread>

#include "server/jobs/job_id.h"
#include "server/jobs/job_store.h"
#include "server/jobs/pg_build_store.h"
#include "server/storage/pg_connection.h"
#include "server/storage/pg_printer_locks.h"
#include "support/pg_cluster.h"

namespace countershade::testing {
namespace {

using api::JobState;

class PgBuildStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (PgCluster::shared() == nullptr) GTEST_SKIP() << PgCluster::missing_reason();
    url_ = PgCluster::shared()->fresh_schema_url();
  }
  std::unique_ptr<server::PgBuildStore> node() const {
    return std::make_unique<server::PgBuildStore>(url_);
  }
  static api::Build queued_build(std::vector<std::string> jobs) {
    api::Build build;
    build.id = server::new_job_id();
    build.request.jobs = std::move(jobs);
    build.request.printer = "z1";
    build.created_at_ms = server::now_ms();
    return build;
  }

  std::string url_;
};

/// Polls `check` for up to 5 s: a session a test ends is gone from the server a moment later.
template <class Check>
bool soon(Check check) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  for (;;) {
    if (check()) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

TEST_F(PgBuildStoreTest, TwoPlannersAtOnceNeverPutAJobIntoTwoBuilds) {
  auto a = node();
  auto b = node();
  constexpr int kJobs = 60;
  std::vector<std::string> jobs;
  for (int i = 0; i < kJobs; ++i) {
    jobs.push_back(server::new_job_id());
    a->add_batch_wait(jobs.back(), "z1", 1000 + i, false);
  }
  // Each planner plans batches of overlapping slices of the waits, as two nodes that read
  // waiting_prints() at the same moment would, until nothing is left for it.
  std::map<std::string, std::vector<std::string>> planned;  // build id -> its jobs
  std::mutex planned_mutex;
  const auto planner = [&](server::PgBuildStore& store, int offset) {
    for (int round = 0; round < 20; ++round) {
      std::vector<std::string> slice;
      slice.reserve(30);
      for (int i = 0; i < 30; ++i) slice.push_back(jobs[(offset + round * 7 + i) % kJobs]);
      auto build = queued_build(slice);
      if (store.insert_batch(build, "z1", std::nullopt)) {
        std::lock_guard lock(planned_mutex);
        planned[build.id] = build.request.jobs;
      }
    }
  };
  std::thread first(planner, std::ref(*a), 0);
  std::thread second(planner, std::ref(*b), 3);
  first.join();
  second.join();

  std::map<std::string, int> builds_of_job;
  for (const auto& [build_id, members] : planned) {
    EXPECT_FALSE(members.empty());
    EXPECT_EQ(a->batch_members(build_id).size(), members.size()) << build_id;
    for (const auto& job : members) {
      ++builds_of_job[job];
      EXPECT_EQ(a->batch_wait(job)->build_id, build_id) << job;
    }
    // The stored build lists exactly its members.
    EXPECT_EQ(a->find(build_id)->request.jobs, members);
  }
  for (const auto& job : jobs) EXPECT_EQ(builds_of_job[job], 1) << job;
  EXPECT_TRUE(a->waiting_prints().empty());
  EXPECT_GE(planned.size(), 2u);
  // A batch's left-over jobs move on only from the build they point to.
  const auto& [from, members] = *planned.begin();
  auto next = queued_build(members);
  ASSERT_TRUE(b->insert_batch(next, "z1", from));
  auto again = queued_build(members);
  EXPECT_FALSE(a->insert_batch(again, "z1", from));
  EXPECT_FALSE(a->find(again.id));
}

TEST_F(PgBuildStoreTest, ABuildIsAbandonedOnlyOnceTheNodeRunningItIsGone) {
  auto a = node();
  auto b = node();
  const auto build = queued_build({server::new_job_id()});
  a->insert(build);
  ASSERT_TRUE(a->transition(build.id, {JobState::queued},
                            {.to = JobState::running, .start_attempt = true}));
  EXPECT_TRUE(b->abandoned_running().empty());
  a.reset();  // its sessions end, as at a kill -9 of its node
  std::vector<std::string> abandoned;
  EXPECT_TRUE(soon([&] { return !(abandoned = b->abandoned_running()).empty(); }));
  EXPECT_EQ(abandoned, std::vector<std::string>{build.id});
  ASSERT_TRUE(b->transition(build.id, {JobState::running}, {.to = JobState::queued}));
  // Started again on one node, the other cannot start it too, nor take it as abandoned.
  auto c = node();
  ASSERT_TRUE(c->transition(build.id, {JobState::queued},
                            {.to = JobState::running, .start_attempt = true}));
  EXPECT_FALSE(b->transition(build.id, {JobState::queued, JobState::running},
                             {.to = JobState::running, .start_attempt = true}));
  EXPECT_TRUE(b->abandoned_running().empty());
  EXPECT_EQ(b->find(build.id)->attempts, 2);
}

/// The backend holding the build's run lock, 0 for none.
int run_lock_holder(pg::Connection& admin, const std::string& id) {
  const auto rows = admin.exec(
      "SELECT pid FROM pg_locks WHERE locktype = 'advisory' AND granted"
      " AND classid = $1::int4::oid AND objid = $2::int4::oid AND objsubid = 2",
      {server::kBuildRunLockClass, pg::printer_lock_key(id)});
  return rows.rows() == 0 ? 0 : static_cast<int>(rows.int64(0, 0));
}

/// Ends the session holding the build's run lock, as a database restart or a cut network
/// would, and waits until the server has let the lock go.
void cut_run_lock(pg::Connection& admin, const std::string& id) {
  const int holder = run_lock_holder(admin, id);
  ASSERT_NE(holder, 0);
  admin.exec("SELECT pg_terminate_backend($1)", {holder});
  ASSERT_TRUE(soon([&] { return run_lock_holder(admin, id) == 0; }));
}

/// holds_run, past the error of the one statement that finds its connection gone.
bool holds_run(server::PgBuildStore& store, const std::string& id, std::int64_t attempt) {
  for (int tries = 0;; ++tries) {
    try {
      return store.holds_run(id, attempt);
    } catch (const pg::PgError& e) {
      if (!e.is_connection_error() || tries == 3) throw;
    }
  }
}

TEST_F(PgBuildStoreTest, ARunThatLostItsLockTakesItBackOrIsFencedOut) {
  pg::Connection admin(url_);
  auto a = node();
  auto b = node();
  const auto build = queued_build({server::new_job_id()});
  a->insert(build);
  const auto first = a->start(build.id);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->attempt, 1);
  EXPECT_EQ(first->event.state, JobState::running);
  EXPECT_FALSE(b->start(build.id));
  EXPECT_TRUE(holds_run(*a, build.id, 1));
  EXPECT_FALSE(holds_run(*a, build.id, 2)) << "not the row's attempt";

  // a's lock session ends and nobody takes the build meanwhile: a takes its lock back, and b
  // sees a live run.
  cut_run_lock(admin, build.id);
  EXPECT_TRUE(holds_run(*a, build.id, 1));
  EXPECT_NE(run_lock_holder(admin, build.id), 0);
  EXPECT_TRUE(b->abandoned_running().empty());

  // Again, and this time b's sweep is first: requeued and started as attempt 2.
  cut_run_lock(admin, build.id);
  std::vector<std::string> abandoned;
  ASSERT_TRUE(soon([&] { return !(abandoned = b->abandoned_running()).empty(); }));
  ASSERT_TRUE(b->transition(build.id, {JobState::running}, {.to = JobState::queued}));
  const auto second = b->start(build.id);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->attempt, 2);
  EXPECT_FALSE(holds_run(*a, build.id, 1)) << "b holds the lock";

  // a's late commit is refused before its files could be promoted; b's is taken.
  bool a_promoted = false;
  EXPECT_FALSE(a->end_attempt(build.id, 1, {.to = JobState::succeeded, .finish = true},
                              [&] { a_promoted = true; }));
  EXPECT_FALSE(a_promoted);
  EXPECT_EQ(b->find(build.id)->state, JobState::running);
  bool b_promoted = false;
  EXPECT_TRUE(b->end_attempt(build.id, 2, {.to = JobState::succeeded, .finish = true},
                             [&] { b_promoted = true; }));
  EXPECT_TRUE(b_promoted);
  const auto done = b->find(build.id);
  EXPECT_EQ(done->state, JobState::succeeded);
  EXPECT_EQ(done->attempts, 2);
  EXPECT_TRUE(soon([&] { return run_lock_holder(admin, build.id) == 0; }))
      << "the end of the run lets its lock go";
}

TEST_F(PgBuildStoreTest, AFailingPromotionRollsTheEndOfTheRunBack) {
  auto a = node();
  const auto build = queued_build({server::new_job_id()});
  a->insert(build);
  ASSERT_TRUE(a->start(build.id));
  EXPECT_THROW(a->end_attempt(build.id, 1, {.to = JobState::succeeded, .finish = true},
                              [] { throw std::runtime_error("disk gone"); }),
               std::runtime_error);
  EXPECT_EQ(a->find(build.id)->state, JobState::running);
  EXPECT_TRUE(a->end_attempt(build.id, 1, {.to = JobState::failed, .finish = true}, {}));
}

TEST_F(PgBuildStoreTest, OneNodeAtATimeLeadsTheBatchRounds) {
  auto a = node();
  auto b = node();
  EXPECT_TRUE(a->lead_batching());
  EXPECT_TRUE(a->lead_batching());  // held, not taken twice
  EXPECT_FALSE(b->lead_batching());
  a.reset();
  EXPECT_TRUE(soon([&] { return b->lead_batching(); }));
}

TEST_F(PgBuildStoreTest, ABuildReadsBackAsWrittenWithItsEventsAndTombstone) {
  auto a = node();
  auto build = queued_build({"j1", "j2", "j3"});
  build.request.gap_mm = 2.7;
  build.request.rotate = api::BuildRotation::free;
  a->insert(build);
  a->transition(build.id, {JobState::queued}, {.to = JobState::running, .start_attempt = true});
  const nlohmann::json report = {{"parts", {{{"job_id", "j1"}}}}};
  const auto done = a->transition(build.id, {JobState::running},
                                  {.to = JobState::succeeded,
                                   .report = report,
                                   .left_over_jobs = {"j2", "j3"},
                                   .builds_needed = 2,
                                   .finish = true});
  ASSERT_TRUE(done);
  EXPECT_EQ(done->id, 3u);
  const auto read = node()->find(build.id);
  ASSERT_TRUE(read);
  EXPECT_EQ(read->state, JobState::succeeded);
  EXPECT_EQ(read->request.jobs, build.request.jobs);
  EXPECT_EQ(read->request.printer, "z1");
  EXPECT_DOUBLE_EQ(read->request.gap_mm, 2.7);
  EXPECT_EQ(read->request.rotate, api::BuildRotation::free);
  EXPECT_EQ(read->report, report);
  EXPECT_EQ(read->left_over_jobs, (std::vector<std::string>{"j2", "j3"}));
  EXPECT_EQ(read->builds_needed, 2);
  EXPECT_EQ(read->attempts, 1);
  EXPECT_TRUE(read->finished_at_ms);
  const auto events = a->events_after(build.id, 1);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].state, JobState::running);
  EXPECT_EQ(events[1].state, JobState::succeeded);
  EXPECT_FALSE(a->remove(server::new_job_id(), "deleted"));
  ASSERT_TRUE(a->remove(build.id, "deleted"));
  EXPECT_FALSE(a->find(build.id));
  EXPECT_TRUE(a->events_after(build.id, 0).empty());
  EXPECT_EQ(a->tombstone(build.id)->state, JobState::succeeded);
}

}  // namespace
}  // namespace countershade::testing
