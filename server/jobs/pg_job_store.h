#pragma once
// The job table in PostgreSQL, shared by every node of one service (`store` set to a
// postgresql:// URL). Same tables and contract as the SQLite store (job_store.h); each state
// change is a single statement (an UPDATE guarded by the states it may come from, whose
// RETURNING feeds the INSERT of the event), so it is atomic without a client-side transaction
// and a change racing another on the same row waits for it and re-checks the state.
// One writer connection and one reader connection, each behind its own mutex (a libpq
// connection serves one thread at a time).

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>

#include "server/jobs/job_store.h"
#include "server/storage/pg_connection.h"

namespace countershade::server {

/// NOTIFY channels, sent by the store's triggers in the transaction that makes the change (so a
/// listener never hears of a row it cannot read yet). Payload: the job's id.
/// - a job became queued (new, or its lease expired): a worker may claim it;
/// - a job's state event was appended: API nodes feed it to their event streams.
inline constexpr std::string_view kQueuedChannel = "countershade_queued";
inline constexpr std::string_view kEventsChannel = "countershade_job_events";
/// Progress events, which are live only (never rows): the worker running the job sends each
/// one, as its JSON, so that other nodes' streams and documents show it too.
inline constexpr std::string_view kProgressChannel = "countershade_job_progress";

/// What a heartbeat learns: whether the attempt still holds its job, and whether a cancel was
/// asked for it since (on any node).
struct LeaseRenewal {
  bool held = false;
  bool cancel_requested = false;
};

/// A job a worker claimed: it runs under a lease until lease_expires_at_ms, and only commits
/// made with its attempt (the fencing number: 1 for the first run, 2 for the next ...) apply.
struct Claim {
  std::string job_id;
  std::int64_t attempt = 0;
  std::int64_t lease_expires_at_ms = 0;
  api::JobEvent event;  // its "running" event
};

class PgJobStore final : public JobStore {
 public:
  /// Connects twice and migrates the schema; throws pg::PgError.
  explicit PgJobStore(const std::string& url);

  api::JobEvent insert(const api::Job& job, const nlohmann::json& request_params,
                       const std::optional<std::string>& print_printer) override;
  std::optional<api::JobEvent> transition(const std::string& id,
                                          std::initializer_list<api::JobState> from,
                                          const Transition& change) override;
  void set_cancel_requested(const std::string& id) override;
  void set_print_entry(const std::string& id, std::int64_t spool_entry_id) override;
  std::vector<std::pair<std::string, std::string>> unspooled_prints() override;
  bool print_unspooled(const std::string& id) override;
  std::optional<api::Job> find(const std::string& id) override;
  api::JobListPage list(std::optional<api::JobState> state, std::optional<std::string> after,
                        int limit) override;
  nlohmann::json request_params(const std::string& id) override;
  std::vector<std::string> ids_in_state(api::JobState state) override;
  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) override;
  std::vector<std::pair<api::JobState, std::int64_t>> count_by_state() override;
  std::vector<FinishedJob> finished_jobs() override;
  std::optional<Tombstone> remove(const std::string& id, std::string_view reason) override;
  std::optional<Tombstone> tombstone(const std::string& id) override;

  // Worker nodes (issue 17): claims under a lease, with a fencing number per attempt. Not yet
  // used by JobService, which still runs its own queue on one node.

  /// The oldest queued job, now running for `worker` until now + lease, attempts + 1; nullopt
  /// when none is queued. Concurrent claims (any connection, any node) never get the same job.
  std::optional<Claim> claim(const std::string& worker, std::chrono::milliseconds lease);
  /// Extends the attempt's lease to now + lease; held is false when the attempt no longer
  /// holds the job (its lease expired and the job was queued or claimed again).
  LeaseRenewal renew(const std::string& id, std::int64_t attempt, std::chrono::milliseconds lease);
  /// The transition of a running job, applied only while `attempt` is its current attempt:
  /// a worker that comes back after its lease expired cannot commit over a newer attempt.
  /// `while_locked`, when given, runs after the check with the job's row locked (FOR UPDATE)
  /// and before the change commits, in the same transaction: no other attempt can be
  /// claimed or commit meanwhile, which is where a worker renames its results into place.
  /// An exception from it rolls back and passes through.
  std::optional<api::JobEvent> transition_fenced(const std::string& id, std::int64_t attempt,
                                                 const Transition& change,
                                                 const std::function<void()>& while_locked = {});
  /// Running jobs whose lease ended before `at_ms` go back to queued (an event each), keeping
  /// their attempt count; returns their ids.
  std::vector<std::string> requeue_expired(std::int64_t at_ms);

  /// How many queued jobs will be claimed before this one (0: the next); nullopt unless it is
  /// queued.
  std::optional<std::int64_t> queue_position(const std::string& id);

  /// Sends a progress event on kProgressChannel; throws pg::PgError.
  void notify_progress(const api::JobEvent& event);

  /// A reader's `SELECT 1`: the message of the error when it fails.
  std::optional<std::string> unreachable_reason() override;
  /// The URL it was opened with, for the connections a node adds (listeners).
  const std::string& url() const { return url_; }

 private:
  /// The change as one statement on the writer; the caller holds write_mutex_.
  std::optional<api::JobEvent> apply_transition(const std::string& id,
                                                std::initializer_list<api::JobState> from,
                                                const Transition& change,
                                                std::optional<std::int64_t> attempt);

  const std::string url_;
  std::mutex write_mutex_;
  pg::Connection writer_;
  std::mutex read_mutex_;
  pg::Connection reader_;
};

}  // namespace countershade::server
