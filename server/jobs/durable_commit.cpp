#include "server/jobs/durable_commit.h"

#include <chrono>
#include <thread>

#include "engine/base/backoff.h"
#include "engine/base/sqlite_database.h"
#include "server/jobs/service_error.h"
#include "server/log.h"
#include "server/storage/pg_error.h"

namespace countershade::server {
namespace {

// The store's disk is full, whichever store: SQLite's SQLITE_FULL or PostgreSQL's 53100; the
// statement's transaction was undone either way.
bool is_store_disk_full(const std::exception& error) {
  if (const auto* sqlite_error = dynamic_cast<const sqlite::SqliteError*>(&error)) {
    return sqlite_error->is_disk_full();
  }
  if (const auto* pg_error = dynamic_cast<const pg::PgError*>(&error)) {
    return pg_error->is_disk_full();
  }
  return false;
}

}  // namespace

std::optional<api::JobEvent> commit_durably(
    const std::string& id, api::JobState to, const std::function<bool()>& stopping,
    const std::function<std::optional<api::JobEvent>()>& write) {
  // Short waits: the disk comes back when an operator frees space, and the row should move on
  // soon after; the worker has nothing else it could do meanwhile.
  const Backoff backoff{std::chrono::milliseconds(100), std::chrono::milliseconds(5'000), 2.0};
  for (int failed = 1;; ++failed) {
    try {
      return write();
    } catch (const Error& e) {
      if (!is_store_disk_full(e) || stopping()) throw;
      if (failed == 1 || failed % 20 == 0) {
        log_job_event("warning", id, "store_retry",
                      {{"to", std::string(api::to_string(to))},
                       {"attempt", std::to_string(failed)},
                       {"message", e.what()}});
      }
      // Slept in short steps, so that a server stop is not held up by a long wait.
      const auto until = std::chrono::steady_clock::now() + backoff_delay(backoff, failed);
      while (std::chrono::steady_clock::now() < until && !stopping()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
  }
}

api::JobEvent insert_or_refuse(const std::function<api::JobEvent()>& insert) {
  try {
    return insert();
  } catch (const Error& e) {
    if (!is_store_disk_full(e)) throw;
    throw ServiceError(ServiceErrorCode::insufficient_space,
                       "the job store has no disk space left; retry later");
  }
}

}  // namespace countershade::server
