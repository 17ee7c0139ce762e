#pragma once
// The durable job table: the jobs and their state events, behind one interface with two
// implementations, SQLite in the data dir (sqlite_job_store.h, the default) and PostgreSQL
// shared by several nodes (pg_job_store.h); open_job_store.h picks one from the `store`
// setting. Both keep the same contract:
// - every state change is one transaction that also appends the state event, so the event ids
//   clients resume from with Last-Event-ID survive restarts; a job's event ids are 1, 2, 3 ...
// - a transition applies only from the states it names (checked inside that transaction);
// - a removed job leaves a tombstone (its state when removed, why and when), and its row and
//   state events go with it in that transaction: kept for years, a data dir grows by one
//   tombstone per removed job, not by its history;
// - list() pages newest first with an opaque cursor.
// Thread-safe: any thread may call any member.

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job.h"
#include "api/job_event.h"
#include "api/job_list.h"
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
  virtual ~JobStore() = default;

  /// Stores a new queued job, the params as the client sent them (what a run uses), the
  /// printer to send it to once it succeeds, if any, and the first event; the commit precedes
  /// the 201.
  virtual api::JobEvent insert(const api::Job& job, const nlohmann::json& request_params,
                               const std::optional<std::string>& print_printer = std::nullopt) = 0;
  /// Applies the transition when the job is in one of `from`; nullopt when it is not (or is
  /// unknown). The event gets the next id of the job.
  virtual std::optional<api::JobEvent> transition(const std::string& id,
                                                  std::initializer_list<api::JobState> from,
                                                  const Transition& change) = 0;
  virtual void set_cancel_requested(const std::string& id) = 0;
  /// Records the spool entry a job's print request became.
  virtual void set_print_entry(const std::string& id, std::int64_t spool_entry_id) = 0;
  /// Succeeded jobs with a print request and no recorded spool entry, oldest first:
  /// (job id, printer).
  virtual std::vector<std::pair<std::string, std::string>> unspooled_prints() = 0;
  /// The job succeeded and its print request has no recorded spool entry yet: it is spooled
  /// now, or waits to be tried again.
  virtual bool print_unspooled(const std::string& id) = 0;

  virtual std::optional<api::Job> find(const std::string& id) = 0;
  /// Newest first, optionally of one state; `after` is a cursor from a previous page (throws
  /// std::invalid_argument("cursor") for one no page gave).
  virtual api::JobListPage list(std::optional<api::JobState> state,
                                std::optional<std::string> after, int limit) = 0;
  virtual nlohmann::json request_params(const std::string& id) = 0;
  /// Oldest first (the order they run in).
  virtual std::vector<std::string> ids_in_state(api::JobState state) = 0;
  /// State events with an id above `after`, oldest first.
  virtual std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) = 0;
  virtual std::vector<std::pair<api::JobState, std::int64_t>> count_by_state() = 0;

  /// Succeeded, failed and canceled jobs, oldest finished first.
  virtual std::vector<FinishedJob> finished_jobs() = 0;
  /// Deletes a finished job's row and leaves its tombstone, in one transaction; its state
  /// events stay. nullopt when the job is unknown or not finished.
  virtual std::optional<Tombstone> remove(const std::string& id, std::string_view reason) = 0;
  virtual std::optional<Tombstone> tombstone(const std::string& id) = 0;

  /// Why the store cannot be reached now (for /healthz), nullopt when it can. An embedded
  /// store always can.
  virtual std::optional<std::string> unreachable_reason() { return std::nullopt; }
};

std::int64_t now_ms();

}  // namespace countershade::server
