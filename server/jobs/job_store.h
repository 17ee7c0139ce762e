#pragma once
// The durable job table in SQLite (WAL, synchronous=FULL through engine/base/sqlite_database.h):
// the jobs and their state events. Every state change is one transaction that also appends
// the state event, so the event ids clients resume from with Last-Event-ID survive restarts.
// Thread-safe: one writer connection and one reader connection, each behind its own mutex;
// WAL lets status reads run while a transition commits.

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "api/job.h"
#include "api/job_event.h"
#include "api/job_list.h"
#include "engine/base/sqlite_database.h"
#include "server/jobs/tombstones.h"

namespace countershade::server {

struct Transition {
  api::JobState to;
  std::optional<api::JobError> error{};
  nlohmann::json report{};     // stored when not null
  bool start_attempt = false;  // attempts + 1, started_at = now
  bool finish = false;         // finished_at = now
};

/// A finished job as retention sees it.
struct FinishedJob {
  std::string id;
  std::int64_t finished_at_ms = 0;
  bool print_unspooled = false;  // succeeded, and its print request has no recorded entry yet
};

class JobStore {
 public:
  explicit JobStore(const std::filesystem::path& file);

  /// Stores a new queued job, the params as the client sent them (what a run uses), the
  /// printer to send it to once it succeeds, if any, and the first event; the commit precedes
  /// the 201.
  api::JobEvent insert(const api::Job& job, const nlohmann::json& request_params,
                       const std::optional<std::string>& print_printer = std::nullopt);
  /// Applies the transition when the job is in one of `from`; nullopt when it is not (or is
  /// unknown). The event gets the next id of the job.
  std::optional<api::JobEvent> transition(const std::string& id,
                                          std::initializer_list<api::JobState> from,
                                          const Transition& change);
  void set_cancel_requested(const std::string& id);
  /// Records the spool entry a job's print request became.
  void set_print_entry(const std::string& id, std::int64_t spool_entry_id);
  /// Succeeded jobs with a print request and no recorded spool entry, oldest first:
  /// (job id, printer).
  std::vector<std::pair<std::string, std::string>> unspooled_prints();
  /// The job succeeded and its print request has no recorded spool entry yet: it is spooled
  /// now, or waits to be tried again.
  bool print_unspooled(const std::string& id);

  std::optional<api::Job> find(const std::string& id);
  /// Newest first, optionally of one state; `after` is a cursor from a previous page.
  api::JobListPage list(std::optional<api::JobState> state, std::optional<std::string> after,
                        int limit);
  nlohmann::json request_params(const std::string& id);
  /// Oldest first (the order they run in).
  std::vector<std::string> ids_in_state(api::JobState state);
  /// State events with an id above `after`, oldest first.
  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after);
  std::vector<std::pair<api::JobState, std::int64_t>> count_by_state();

  /// Succeeded, failed and canceled jobs, oldest finished first.
  std::vector<FinishedJob> finished_jobs();
  /// Deletes a finished job's row and leaves its tombstone, in one transaction; its state
  /// events stay. nullopt when the job is unknown or not finished.
  std::optional<Tombstone> remove(const std::string& id, std::string_view reason);
  std::optional<Tombstone> tombstone(const std::string& id);

 private:
  std::mutex write_mutex_;
  sqlite::Database writer_;
  std::mutex read_mutex_;
  sqlite::Database reader_;
  sqlite::Statement find_;
};

std::int64_t now_ms();

}  // namespace countershade::server
