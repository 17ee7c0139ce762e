// The previews' thread pool (server/jobs/task_pool.h): join() runs what was posted, a task's
// exception ends only that task, a task posted after join() is dropped.

#include "server/jobs/task_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

namespace countershade::testing {
namespace {

TEST(TaskPool, JoinRunsEveryPostedTaskEvenAfterOneThrew) {
  std::atomic<int> ran = 0;
  server::TaskPool pool(2);
  pool.post([] { throw std::runtime_error("one task fails"); });
  for (int i = 0; i < 100; ++i) pool.post([&ran] { ++ran; });
  pool.join();
  EXPECT_EQ(ran, 100);
  pool.post([&ran] { ++ran; });
  pool.join();  // idempotent
  EXPECT_EQ(ran, 100);
}

}  // namespace
}  // namespace countershade::testing
