// commit_durably: a state change retried while the store's disk is full, and only then.

#include "server/jobs/durable_commit.h"

#include <gtest/gtest.h>

#include <sqlite3.h>

#include <atomic>
#include <stdexcept>

#include "engine/base/sqlite_database.h"

namespace countershade::server {
namespace {

sqlite::SqliteError disk_full() {
  return {SQLITE_FULL, "database or disk is full", "UPDATE jobs SET state = 'succeeded'"};
}

api::JobEvent event_for(const std::string& id) {
  api::JobEvent event;
  event.job_id = id;
  event.state = api::JobState::succeeded;
  return event;
}

TEST(DurableCommitTest, RetriesWhileTheDiskIsFullThenReturnsTheCommittedEvent) {
  int calls = 0;
  const auto event = commit_durably(
      "job-1", api::JobState::succeeded, [] { return false; },
      [&]() -> std::optional<api::JobEvent> {
        if (++calls < 3) throw disk_full();
        return event_for("job-1");
      });
  EXPECT_EQ(calls, 3);  // two disk-full failures, then the commit
  ASSERT_TRUE(event.has_value());
  EXPECT_EQ(event->job_id, "job-1");
}

TEST(DurableCommitTest, PassesOnARefusedTransitionWithoutRetrying) {
  int calls = 0;
  const auto event = commit_durably(
      "job-2", api::JobState::running, [] { return false; },
      [&]() -> std::optional<api::JobEvent> {
        ++calls;
        return std::nullopt;  // the row was not in a `from` state: not an error
      });
  EXPECT_EQ(calls, 1);
  EXPECT_FALSE(event.has_value());
}

TEST(DurableCommitTest, RethrowsOtherStoreErrorsAtOnce) {
  int calls = 0;
  EXPECT_THROW(commit_durably(
                   "job-3", api::JobState::failed, [] { return false; },
                   [&]() -> std::optional<api::JobEvent> {
                     ++calls;
                     throw sqlite::SqliteError(SQLITE_CORRUPT, "database disk image is malformed",
                                               "UPDATE jobs");
                   }),
               sqlite::SqliteError);
  EXPECT_EQ(calls, 1);
}

TEST(DurableCommitTest, GivesUpOnAFullDiskOnceTheServerStops) {
  std::atomic<int> calls = 0;
  try {
    commit_durably(
        "job-4", api::JobState::queued, [&] { return calls.load() >= 2; },
        [&]() -> std::optional<api::JobEvent> {
          ++calls;
          throw disk_full();
        });
    FAIL() << "expected the disk-full error once stopping";
  } catch (const sqlite::SqliteError& e) {
    EXPECT_TRUE(e.is_disk_full());
  }
  EXPECT_EQ(calls.load(), 2);  // the first failure waited; the second found the server stopping
}

}  // namespace
}  // namespace countershade::server
