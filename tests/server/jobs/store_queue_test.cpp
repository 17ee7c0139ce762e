// The job store's transactions, on both stores, and the bounded queue's contract, without HTTP.
#include <gtest/gtest.h>

#include <stdlib.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <thread>
#include <type_traits>

#include "engine/base/sqlite_database.h"
#include "server/jobs/job_queue.h"
#include "server/jobs/pg_job_store.h"
#include "server/jobs/sqlite_job_store.h"
#include "server/storage/pg_connection.h"
#include "support/pg_cluster.h"
#include "support/sample_job.h"

namespace countershade::server {
namespace {

using api::JobState;

std::filesystem::path fresh_dir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "cs-store-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

using testing::sample_job;

// The two stores behind one fixture: every test below runs on SQLite (a file in a fresh
// folder) and on PostgreSQL (a fresh schema of the test run's throwaway cluster).
struct SqliteStore {
  static std::optional<std::string> unavailable() { return std::nullopt; }
  static std::string place(const std::filesystem::path& dir) {
    return (dir / "db.sqlite").string();
  }
  static std::unique_ptr<JobStore> open(const std::string& place) {
    return std::make_unique<SqliteJobStore>(place);
  }
  /// SQL run on the store's file by a connection of its own (to set up an older data dir).
  static void execute(const std::string& place, const std::string& sql) {
    sqlite::Database(place).execute(sql);
  }
};

struct PostgresqlStore {
  static std::optional<std::string> unavailable() {
    if (testing::PgCluster::shared() == nullptr) return testing::PgCluster::missing_reason();
    return std::nullopt;
  }
  static std::string place(const std::filesystem::path&) {
    return testing::PgCluster::shared()->fresh_schema_url();
  }
  static std::unique_ptr<JobStore> open(const std::string& place) {
    return std::make_unique<PgJobStore>(place);
  }
  static void execute(const std::string& place, const std::string& sql) {
    pg::Connection(place).exec(sql);
  }
};

template <typename Kind>
class JobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const auto reason = Kind::unavailable()) GTEST_SKIP() << *reason;
    dir_ = fresh_dir();
    place_ = Kind::place(dir_);
    store_ = Kind::open(place_);
  }
  void TearDown() override {
    store_.reset();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  /// A second store on the same file or schema: another connection, as another node has.
  std::unique_ptr<JobStore> open_again() { return Kind::open(place_); }
  JobStore& store() { return *store_; }

  api::Job insert_job() {
    auto job = sample_job();
    store().insert(job, nlohmann::json::object());
    return job;
  }

  std::filesystem::path dir_;
  std::string place_;
  std::unique_ptr<JobStore> store_;
};

using StoreKinds = ::testing::Types<SqliteStore, PostgresqlStore>;
class StoreNames {
 public:
  template <typename T>
  static std::string GetName(int) {  // NOLINT(readability-identifier-naming): GoogleTest's name
    return std::is_same_v<T, SqliteStore> ? "sqlite" : "postgresql";
  }
};
TYPED_TEST_SUITE(JobStoreTest, StoreKinds, StoreNames);

TYPED_TEST(JobStoreTest, TransitionsAreGuardedAndLeaveEvents) {
  auto& store = this->store();
  const auto job = sample_job();
  EXPECT_EQ(store.insert(job, {{"rays", 32}}).id, 1u);
  EXPECT_EQ(store.request_params(job.id), nlohmann::json({{"rays", 32}}));
  EXPECT_FALSE(store.transition(job.id, {JobState::running}, {.to = JobState::succeeded}));
  const auto running = store.transition(job.id, {JobState::queued},
                                        {.to = JobState::running, .start_attempt = true});
  ASSERT_TRUE(running);
  EXPECT_EQ(running->id, 2u);
  store.transition(job.id, {JobState::running},
                   {.to = JobState::failed, .error = api::JobError{"x", "y"}, .finish = true});
  const auto found = store.find(job.id);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->state, JobState::failed);
  EXPECT_EQ(found->attempts, 1);
  EXPECT_TRUE(found->finished_at_ms);
  ASSERT_TRUE(found->error);
  EXPECT_EQ(found->error->message, "y");
  const auto events = store.events_after(job.id, 1);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].state, JobState::running);
  EXPECT_EQ(events[1].error->code, "x");
}

TYPED_TEST(JobStoreTest, ATransitionFromAWrongStateChangesNothing) {
  auto& store = this->store();
  const auto job = this->insert_job();
  // Queued: neither "succeeded from running" nor "running from canceled" applies.
  EXPECT_FALSE(store.transition(job.id, {JobState::running}, {.to = JobState::succeeded}));
  EXPECT_FALSE(store.transition(job.id, {JobState::canceled, JobState::failed},
                                {.to = JobState::running, .start_attempt = true}));
  EXPECT_FALSE(store.transition("no-such-job", {JobState::queued}, {.to = JobState::running}));
  const auto found = store.find(job.id);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->state, JobState::queued);
  EXPECT_EQ(found->attempts, 0);
  EXPECT_FALSE(found->started_at_ms);
  EXPECT_EQ(store.events_after(job.id, 0).size(), 1u);  // only "queued"
  // One of several allowed states is enough.
  EXPECT_TRUE(store.transition(job.id, {JobState::running, JobState::queued},
                               {.to = JobState::canceled, .finish = true}));
}

TYPED_TEST(JobStoreTest, EventIdsCountUpPerJob) {
  auto& store = this->store();
  const auto a = this->insert_job();
  const auto b = this->insert_job();
  // Interleaved changes of two jobs: each job's ids are its own 1, 2, 3.
  EXPECT_EQ(store.transition(a.id, {JobState::queued}, {.to = JobState::running})->id, 2u);
  EXPECT_EQ(store.transition(b.id, {JobState::queued}, {.to = JobState::running})->id, 2u);
  EXPECT_EQ(store.transition(a.id, {JobState::running}, {.to = JobState::queued})->id, 3u);
  EXPECT_EQ(store.transition(a.id, {JobState::queued}, {.to = JobState::running})->id, 4u);
  std::vector<std::uint64_t> ids;
  std::vector<JobState> states;
  for (const auto& event : store.events_after(a.id, 0)) {
    ids.push_back(event.id);
    states.push_back(event.state);
    EXPECT_EQ(event.job_id, a.id);
  }
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(states, (std::vector<JobState>{JobState::queued, JobState::running, JobState::queued,
                                           JobState::running}));
  ASSERT_EQ(store.events_after(a.id, 3).size(), 1u);
  EXPECT_EQ(store.events_after(a.id, 3)[0].id, 4u);
  EXPECT_TRUE(store.events_after(a.id, 4).empty());
  EXPECT_EQ(store.events_after(b.id, 0).size(), 2u);
}

TYPED_TEST(JobStoreTest, ListsNewestFirstWithACursor) {
  auto& store = this->store();
  std::vector<std::string> ids;
  ids.reserve(5);
  for (int i = 0; i < 5; ++i) ids.push_back(this->insert_job().id);
  const auto first = store.list(std::nullopt, std::nullopt, 3);
  ASSERT_EQ(first.jobs.size(), 3u);
  EXPECT_EQ(first.jobs[0].id, ids[4]);
  EXPECT_EQ(first.jobs[2].id, ids[2]);
  ASSERT_TRUE(first.next_cursor);
  const auto second = store.list(std::nullopt, first.next_cursor, 3);
  ASSERT_EQ(second.jobs.size(), 2u);
  EXPECT_EQ(second.jobs[0].id, ids[1]);
  EXPECT_EQ(second.jobs[1].id, ids[0]);
  EXPECT_FALSE(second.next_cursor);
  EXPECT_EQ(store.list(JobState::running, std::nullopt, 10).jobs.size(), 0u);
  // A page exactly full has no next page.
  EXPECT_FALSE(store.list(std::nullopt, std::nullopt, 5).next_cursor);
  store.transition(ids[1], {JobState::queued}, {.to = JobState::running});
  store.transition(ids[3], {JobState::queued}, {.to = JobState::running});
  const auto running = store.list(JobState::running, std::nullopt, 1);
  ASSERT_EQ(running.jobs.size(), 1u);
  EXPECT_EQ(running.jobs[0].id, ids[3]);
  const auto rest = store.list(JobState::running, running.next_cursor, 1);
  ASSERT_EQ(rest.jobs.size(), 1u);
  EXPECT_EQ(rest.jobs[0].id, ids[1]);
  EXPECT_THROW(store.list(std::nullopt, std::string("not-a-cursor"), 3), std::invalid_argument);
}

TYPED_TEST(JobStoreTest, RemovalLeavesATombstoneAndTakesTheEvents) {
  auto& store = this->store();
  const auto job = this->insert_job();
  const auto other = this->insert_job();
  store.transition(other.id, {JobState::queued}, {.to = JobState::canceled, .finish = true});
  EXPECT_FALSE(store.remove(job.id, "deleted"));  // queued: not removable
  EXPECT_FALSE(store.tombstone(job.id));
  store.transition(job.id, {JobState::queued}, {.to = JobState::running});
  store.transition(job.id, {JobState::running}, {.to = JobState::succeeded, .finish = true});
  const auto removed = store.remove(job.id, "retention_age");
  ASSERT_TRUE(removed);
  EXPECT_EQ(removed->state, JobState::succeeded);
  EXPECT_EQ(removed->reason, "retention_age");
  EXPECT_FALSE(store.find(job.id));
  const auto tombstone = store.tombstone(job.id);
  ASSERT_TRUE(tombstone);
  EXPECT_EQ(tombstone->state, JobState::succeeded);
  EXPECT_EQ(tombstone->reason, "retention_age");
  EXPECT_EQ(tombstone->removed_at_ms, removed->removed_at_ms);
  // Kept for years, a data dir grows by the tombstones, not by the removed jobs' histories.
  EXPECT_TRUE(store.events_after(job.id, 0).empty());
  EXPECT_EQ(store.events_after(other.id, 0).size(), 2u) << "another job's events stay";
  EXPECT_FALSE(store.remove(job.id, "deleted"));  // gone already
  EXPECT_FALSE(store.transition(job.id, {JobState::succeeded}, {.to = JobState::queued}));
  EXPECT_EQ(store.list(std::nullopt, std::nullopt, 10).jobs.size(), 1u);
}

// A data dir from before removals took the events (schema step 4) keeps the events of the
// jobs it removed; opened by this version, those go and every other job's stay.
TYPED_TEST(JobStoreTest, OpeningAnOlderStoreDropsTheEventsOfRemovedJobs) {
  const auto kept = this->insert_job();
  this->store_.reset();
  TypeParam::execute(this->place_,
                     "INSERT INTO job_events (job_id, seq, state, at_ms)"
                     " VALUES ('removed-before', 1, 'queued', 1), ('removed-before', 2,"
                     " 'canceled', 2)");
  TypeParam::execute(this->place_,
                     "UPDATE schema_versions SET version = 3 WHERE component = 'jobs'");
  this->store_ = TypeParam::open(this->place_);
  EXPECT_TRUE(this->store().events_after("removed-before", 0).empty());
  EXPECT_EQ(this->store().events_after(kept.id, 0).size(), 1u);
}

TYPED_TEST(JobStoreTest, PrintRequestsFinishedJobsAndCounts) {
  auto& store = this->store();
  auto printed = sample_job();
  store.insert(printed, nlohmann::json::object(), std::string("lab"));
  const auto plain = this->insert_job();
  const auto queued = this->insert_job();
  for (const auto& id : {printed.id, plain.id}) {
    store.transition(id, {JobState::queued}, {.to = JobState::running, .start_attempt = true});
    store.transition(id, {JobState::running},
                     {.to = JobState::succeeded, .report = {{"faces", 12}}, .finish = true});
  }
  EXPECT_EQ(store.find(printed.id)->report, nlohmann::json({{"faces", 12}}));
  EXPECT_TRUE(store.print_unspooled(printed.id));
  EXPECT_FALSE(store.print_unspooled(plain.id));
  EXPECT_EQ(store.unspooled_prints(),
            (std::vector<std::pair<std::string, std::string>>{{printed.id, "lab"}}));
  const auto finished = store.finished_jobs();
  ASSERT_EQ(finished.size(), 2u);
  EXPECT_TRUE(finished[0].print_unspooled || finished[1].print_unspooled);
  store.set_print_entry(printed.id, 7);
  EXPECT_FALSE(store.print_unspooled(printed.id));
  EXPECT_TRUE(store.unspooled_prints().empty());
  store.set_cancel_requested(queued.id);
  EXPECT_TRUE(store.find(queued.id)->cancel_requested);
  EXPECT_EQ(store.ids_in_state(JobState::queued), std::vector<std::string>{queued.id});
  auto counts = store.count_by_state();
  std::sort(counts.begin(), counts.end());
  EXPECT_EQ(counts, (std::vector<std::pair<JobState, std::int64_t>>{{JobState::queued, 1},
                                                                    {JobState::succeeded, 2}}));
}

TYPED_TEST(JobStoreTest, ASecondConnectionSeesCommitsAndReopensTheSchema) {
  const auto job = this->insert_job();
  this->store().transition(job.id, {JobState::queued}, {.to = JobState::running});
  // Opening again migrates nothing (the schema is at its version) and sees the rows.
  const auto other = this->open_again();
  ASSERT_TRUE(other->find(job.id));
  EXPECT_EQ(other->find(job.id)->state, JobState::running);
  EXPECT_EQ(other->transition(job.id, {JobState::running}, {.to = JobState::queued})->id, 3u);
  EXPECT_EQ(this->store().find(job.id)->state, JobState::queued);
}

TYPED_TEST(JobStoreTest, RacingTransitionsFromOneStateLetExactlyOneWin) {
  const auto job = this->insert_job();
  // Four connections (as four nodes would have) all try queued -> running at once.
  std::vector<std::unique_ptr<JobStore>> stores;
  stores.reserve(4);
  for (int i = 0; i < 4; ++i) stores.push_back(this->open_again());
  std::atomic<int> won{0};
  {
    std::vector<std::jthread> racers;
    racers.reserve(stores.size());
    for (auto& store : stores) {
      racers.emplace_back([&] {
        if (store->transition(job.id, {JobState::queued},
                              {.to = JobState::running, .start_attempt = true})) {
          ++won;
        }
      });
    }
  }
  EXPECT_EQ(won, 1);
  EXPECT_EQ(this->store().find(job.id)->attempts, 1);
  EXPECT_EQ(this->store().events_after(job.id, 0).size(), 2u);
}

TEST(JobQueue, BoundedReservationsAndStopWaits) {
  std::atomic<int> started{0};
  JobQueue queue(2, 1, [&](const std::string&, const std::stop_token& stop) {
    ++started;
    while (!stop.stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  auto a = queue.try_reserve();
  auto b = queue.try_reserve();
  ASSERT_TRUE(a && b);
  EXPECT_FALSE(queue.try_reserve());  // full: 2 reservations
  queue.submit(std::move(*a), "a");
  a.reset();
  b.reset();  // released without submitting
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (started == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(started, 1);
  auto c = queue.try_reserve();
  ASSERT_TRUE(c);
  queue.submit(std::move(*c), "c");
  EXPECT_EQ(queue.position("c").value_or(9), 0u);
  EXPECT_TRUE(queue.remove_queued("c"));
  EXPECT_FALSE(queue.remove_queued("a"));  // running, not queued
  queue.stop();                            // stops "a" through its token and joins
  EXPECT_EQ(queue.running(), 0u);
  EXPECT_FALSE(queue.try_reserve());
}

TEST(JobQueue, AThrowingJobDoesNotKillTheWorker) {
  std::atomic<int> runs{0};
  JobQueue queue(4, 1, [&](const std::string& id, const std::stop_token&) {
    ++runs;
    if (id == "bad") throw std::runtime_error("boom");
  });
  queue.submit_recovered("bad");
  queue.submit_recovered("good");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (runs < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(runs, 2);
}

}  // namespace
}  // namespace countershade::server
