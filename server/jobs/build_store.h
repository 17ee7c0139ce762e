#pragma once
// The durable build table, in the jobs' SQLite file (its own component in schema_versions,
// like the spooler's): the builds and their state events. As for jobs, every state change is
// one transaction that also appends the state event, so the ids a client resumes an event
// stream from survive restarts. Thread-safe: one writer and one reader connection, each behind
// its own mutex.

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "api/build.h"
#include "api/job_event.h"
#include "engine/base/sqlite_database.h"
#include "server/jobs/tombstones.h"

namespace countershade::server {

struct BuildTransition {
  api::JobState to;
  std::optional<api::JobError> error{};
  nlohmann::json report{};  // stored with left_over_jobs and builds_needed when not null
  std::vector<std::string> left_over_jobs{};
  int builds_needed = 0;
  bool start_attempt = false;  // attempts + 1, started_at = now
  bool finish = false;         // finished_at = now
};

/// A job's print waiting for its printer's batch (auto_batcher.h), or the batch build it went
/// to.
struct BatchWait {
  std::string job_id;
  std::string printer;
  std::int64_t waiting_since_ms = 0;
  std::optional<std::string> build_id;  // once its batch was planned
};

class BuildStore {
 public:
  explicit BuildStore(const std::filesystem::path& file);

  /// Stores a new queued build and its first event; the commit precedes the 201.
  api::JobEvent insert(const api::Build& build);
  /// Applies the change when the build is in one of `from`; nullopt when it is not or is unknown.
  std::optional<api::JobEvent> transition(const std::string& id,
                                          std::initializer_list<api::JobState> from,
                                          const BuildTransition& change);
  void set_cancel_requested(const std::string& id);

  // Auto-batching (auto_batcher.h).
  /// Records a job's print as waiting for its printer's batch, since now_ms. A print of the
  /// job already waiting, or in a batch not yet settled, is returned as it is; so is one in a
  /// settled batch unless `renew` (then it waits anew).
  BatchWait add_batch_wait(const std::string& job_id, const std::string& printer,
                           std::int64_t now_ms, bool renew);
  /// A waiting print whose job has nothing to print any more (removed, or run again).
  void drop_batch_wait(const std::string& job_id);
  std::optional<BatchWait> batch_wait(const std::string& job_id);
  /// The job's print waits for a batch, or is in a batch build not yet settled.
  bool batch_holds(const std::string& job_id);
  /// The prints waiting for no batch yet, oldest first.
  std::vector<BatchWait> waiting_prints();
  /// In one transaction: the queued build, its record as a batch of `printer`, and each of its
  /// jobs' waits pointing to it. A crash before the commit leaves them waiting; after, the
  /// build is planned and printed once.
  api::JobEvent insert_batch(const api::Build& build, const std::string& printer);
  /// Batch builds (id, printer) not yet spooled or given up, oldest first.
  std::vector<std::pair<std::string, std::string>> unsettled_batches();
  /// The jobs whose waits point to the batch build.
  std::vector<std::string> batch_members(const std::string& build_id);
  /// The batch build was spooled (or failed): nothing more is done for it.
  void settle_batch(const std::string& build_id);
  /// Records the spool entry the build's print became.
  void set_print_entry(const std::string& id, std::int64_t spool_entry_id);

  std::optional<api::Build> find(const std::string& id);
  /// Newest first.
  std::vector<api::Build> list(int limit);
  /// Oldest first (the order they run in).
  std::vector<std::string> ids_in_state(api::JobState state);
  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after);
  /// Deletes a finished build's row and events and leaves its tombstone, in one transaction;
  /// nullopt when it is unknown or not finished.
  std::optional<Tombstone> remove(const std::string& id, std::string_view reason);
  std::optional<Tombstone> tombstone(const std::string& id);

 private:
  /// A batch build spooled or given up (or unknown); the caller holds write_mutex_.
  bool batch_settled_locked(const std::string& build_id);

  std::mutex write_mutex_;
  sqlite::Database writer_;
  std::mutex read_mutex_;
  sqlite::Database reader_;
};

}  // namespace countershade::server
