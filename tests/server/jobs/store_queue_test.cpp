// The job store's transactions and the bounded queue's contract, without HTTP.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "server/jobs/job_id.h"
#include "server/jobs/job_queue.h"
#include "server/jobs/job_store.h"
#include "support/test_server.h"

namespace countershade::server {
namespace {

using api::JobState;

api::Job sample_job() {
  api::Job job;
  job.id = new_job_id();
  job.filename = "a.ply";
  job.format = "ply";
  job.size_bytes = 10;
  job.sha256 = std::string(64, '0');
  job.created_at_ms = now_ms();
  return job;
}

TEST(JobStore, TransitionsAreGuardedAndLeaveEvents) {
  const auto dir = testing::make_temp_dir("store");
  {
    JobStore store(dir / "db.sqlite");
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
    const auto events = store.events_after(job.id, 1);
    ASSERT_EQ(events.size(), 2u);
    EXPECT_EQ(events[0].state, JobState::running);
    EXPECT_EQ(events[1].error->code, "x");
  }
  std::filesystem::remove_all(dir);
}

TEST(JobStore, ListsNewestFirstWithACursor) {
  const auto dir = testing::make_temp_dir("store");
  {
    JobStore store(dir / "db.sqlite");
    std::vector<std::string> ids;
    for (int i = 0; i < 5; ++i) {
      ids.push_back(sample_job().id);
      auto job = sample_job();
      job.id = ids.back();
      store.insert(job, nlohmann::json::object());
    }
    const auto first = store.list(std::nullopt, std::nullopt, 3);
    ASSERT_EQ(first.jobs.size(), 3u);
    EXPECT_EQ(first.jobs[0].id, ids[4]);
    ASSERT_TRUE(first.next_cursor);
    const auto second = store.list(std::nullopt, first.next_cursor, 3);
    ASSERT_EQ(second.jobs.size(), 2u);
    EXPECT_EQ(second.jobs[1].id, ids[0]);
    EXPECT_FALSE(second.next_cursor);
    EXPECT_EQ(store.list(JobState::running, std::nullopt, 10).jobs.size(), 0u);
  }
  std::filesystem::remove_all(dir);
}

TEST(JobQueue, BoundedReservationsAndStopWaits) {
  std::atomic<int> started{0};
  JobQueue queue(2, 1, [&](const std::string&, std::stop_token stop) {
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
  JobQueue queue(4, 1, [&](const std::string& id, std::stop_token) {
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
