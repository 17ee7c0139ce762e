// One api node per data dir on a shared store (builds are still the data dir's SQLite file): a
// second node's lock waits, as a standby, until the first one's is gone.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "server/jobs/api_node_lock.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

TEST(ApiNodeLock, ASecondNodeWaitsUntilTheFirstIsGone) {
  const auto dir = make_temp_dir("api-node-lock") / "data";  // made by take()
  auto first = std::make_unique<server::ApiNodeLock>(dir);
  first->take();
  std::atomic<bool> taken = false;
  server::ApiNodeLock second(dir);
  std::jthread standby([&] {
    second.take();
    taken = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_FALSE(taken) << "two api nodes on one data dir";
  first.reset();  // the first node ends: its lock goes with its file
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!taken && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(taken);
  standby.join();
  std::filesystem::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace countershade::testing
