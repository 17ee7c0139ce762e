// Worker claims on the PostgreSQL store: FOR UPDATE SKIP LOCKED hands each queued job to one
// claimer, a lease that ran out puts the job back, and the fencing number (the attempt) keeps
// a late worker from committing over the newer attempt. Leases are expired by passing a later
// "now" to requeue_expired, never by waiting.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "server/jobs/pg_job_store.h"
#include "support/pg_cluster.h"
#include "support/sample_job.h"

namespace countershade::server {
namespace {

using api::JobState;
using std::chrono::milliseconds;

constexpr milliseconds kLease{60'000};

class PgClaimsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (testing::PgCluster::shared() == nullptr) {
      GTEST_SKIP() << testing::PgCluster::missing_reason();
    }
    url_ = testing::PgCluster::shared()->fresh_schema_url();
    store_ = std::make_unique<PgJobStore>(url_);
  }

  std::string insert_job() {
    const api::Job job = testing::sample_job();
    store_->insert(job, nlohmann::json::object(), std::nullopt);
    return job.id;
  }

  std::string url_;
  std::unique_ptr<PgJobStore> store_;
};

TEST_F(PgClaimsTest, ClaimsTakeTheOldestQueuedJobFirst) {
  const auto a = insert_job();
  const auto b = insert_job();
  const auto first = store_->claim("node-1", kLease);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->job_id, a);
  EXPECT_EQ(first->attempt, 1);
  EXPECT_EQ(first->event.id, 2u);
  EXPECT_EQ(store_->find(a)->state, JobState::running);
  EXPECT_EQ(store_->find(a)->attempts, 1);
  EXPECT_EQ(store_->claim("node-1", kLease)->job_id, b);
  EXPECT_FALSE(store_->claim("node-1", kLease));  // nothing queued
  const auto events = store_->events_after(a, 0);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1].state, JobState::running);
}

TEST_F(PgClaimsTest, ConcurrentClaimersNeverGetTheSameJob) {
  constexpr int kJobs = 40;
  for (int i = 0; i < kJobs; ++i) insert_job();
  // Four connections, as four worker nodes, claiming until the queue is empty.
  std::mutex mutex;
  std::map<std::string, int> claims;
  {
    std::vector<std::jthread> workers;
    workers.reserve(4);
    for (int w = 0; w < 4; ++w) {
      workers.emplace_back([&, w] {
        // An exception must not escape the thread (it would end the test binary).
        try {
          PgJobStore node(url_);
          while (const auto claimed = node.claim("node-" + std::to_string(w), kLease)) {
            EXPECT_EQ(claimed->attempt, 1);
            const std::lock_guard lock(mutex);
            ++claims[claimed->job_id];
          }
        } catch (const std::exception& e) {
          ADD_FAILURE() << "worker " << w << ": " << e.what();
        }
      });
    }
  }
  EXPECT_EQ(claims.size(), static_cast<std::size_t>(kJobs));
  for (const auto& [id, count] : claims) EXPECT_EQ(count, 1) << id;
  EXPECT_TRUE(store_->ids_in_state(JobState::queued).empty());
  EXPECT_EQ(store_->ids_in_state(JobState::running).size(), static_cast<std::size_t>(kJobs));
}

TEST_F(PgClaimsTest, AnExpiredLeaseRequeuesAndTheStaleAttemptCannotCommit) {
  const auto id = insert_job();
  const auto first = store_->claim("node-1", kLease);
  ASSERT_TRUE(first);
  // A live lease is not expired.
  EXPECT_TRUE(store_->requeue_expired(now_ms()).empty());
  EXPECT_TRUE(store_->renew(id, 1, kLease).held);
  // Past its end (node-1 died, or lost the network): back to queued, attempts kept.
  EXPECT_EQ(store_->requeue_expired(now_ms() + 2 * kLease.count()), std::vector<std::string>{id});
  EXPECT_EQ(store_->find(id)->state, JobState::queued);
  EXPECT_EQ(store_->find(id)->attempts, 1);
  const auto second = store_->claim("node-2", kLease);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->job_id, id);
  EXPECT_EQ(second->attempt, 2);
  // node-1 comes back: it can neither renew nor commit its result.
  EXPECT_FALSE(store_->renew(id, 1, kLease).held);
  EXPECT_FALSE(store_->transition_fenced(id, 1, {.to = JobState::succeeded, .finish = true}));
  EXPECT_EQ(store_->find(id)->state, JobState::running);
  const auto done = store_->transition_fenced(id, 2, {.to = JobState::succeeded, .finish = true});
  ASSERT_TRUE(done);
  EXPECT_EQ(store_->find(id)->state, JobState::succeeded);
  // A finished job's lease is gone: it is never requeued, and its attempt cannot renew.
  EXPECT_TRUE(store_->requeue_expired(now_ms() + 10 * kLease.count()).empty());
  EXPECT_FALSE(store_->renew(id, 2, kLease).held);
  std::vector<JobState> states;
  for (const auto& event : store_->events_after(id, 0)) states.push_back(event.state);
  EXPECT_EQ(states, (std::vector<JobState>{JobState::queued, JobState::running, JobState::queued,
                                           JobState::running, JobState::succeeded}));
}

}  // namespace
}  // namespace countershade::server
