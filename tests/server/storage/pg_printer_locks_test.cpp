// The per-printer advisory locks of nodes sharing one PostgreSQL store (issue 17): one
// session drives a printer at a time, and another takes it over when the holder's session ends.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "server/storage/pg_printer_locks.h"
#include "support/pg_cluster.h"

namespace countershade::testing {
namespace {

TEST(PrinterLockKey, IsFnv1aFoldedTo31Bits) {
  // FNV-1a 32: the offset basis for "", 0xe40c292c for "a"; the top bit cleared.
  EXPECT_EQ(pg::printer_lock_key(""), 18652613);
  EXPECT_EQ(pg::printer_lock_key("a"), 0x640c292c);
}

class PrinterLocksTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (PgCluster::shared() == nullptr) GTEST_SKIP() << PgCluster::missing_reason();
    url_ = PgCluster::shared()->fresh_schema_url();
  }
  std::string url_;
};

TEST_F(PrinterLocksTest, OneNodeHoldsAPrinterAndAnotherTakesOverWhenItsSessionEnds) {
  auto first = std::make_unique<pg::PrinterLocks>(url_);
  pg::PrinterLocks second(url_);
  EXPECT_TRUE(first->try_lock("locks-lab"));
  EXPECT_TRUE(first->try_lock("locks-lab"));  // held already: still one hold
  EXPECT_FALSE(second.try_lock("locks-lab"));
  EXPECT_TRUE(second.try_lock("locks-annex"));  // another printer is another lock
  EXPECT_FALSE(first->try_lock("locks-annex"));
  EXPECT_TRUE(first->holds("locks-lab"));
  EXPECT_FALSE(second.holds("locks-lab"));

  // One unlock lets it go, though it was asked for twice.
  first->unlock("locks-lab");
  EXPECT_FALSE(first->holds("locks-lab"));
  EXPECT_TRUE(second.try_lock("locks-lab"));
  second.unlock("locks-lab");
  EXPECT_TRUE(first->try_lock("locks-lab"));

  // The holder's session ends (as when its node dies): the printer is free once the server's
  // backend has seen the close, which is not the instant the client closed.
  first.reset();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!second.try_lock("locks-lab") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(second.holds("locks-lab"));
}

TEST_F(PrinterLocksTest, TwoNodesNeverDriveOnePrinterAtOnce) {
  std::atomic<int> driving = 0;
  std::atomic<int> overlaps = 0;
  std::atomic<int> turns = 0;
  std::vector<std::jthread> nodes;
  nodes.reserve(2);
  for (int node = 0; node < 2; ++node) {
    nodes.emplace_back([&] {
      pg::PrinterLocks locks(url_);
      for (int i = 0; i < 100; ++i) {
        if (!locks.try_lock("locks-shared")) continue;
        if (driving.fetch_add(1) != 0) ++overlaps;
        ++turns;
        std::this_thread::yield();
        driving.fetch_sub(1);
        locks.unlock("locks-shared");
      }
    });
  }
  nodes.clear();
  EXPECT_EQ(overlaps, 0);
  EXPECT_GT(turns, 0);
}

}  // namespace
}  // namespace countershade::testing
