#pragma once
// The build store in PostgreSQL (`store` set to a postgresql:// URL, issue 17): the builds,
// their events and tombstones and the auto-batching tables as rows shared by every api node, so
// that a build made on one node is seen, followed and printed from any other. Migrations:
// component "builds" in schema_versions, beside "jobs" and "spool".
//
// Which node plans a build: each node queues the builds it knows in its own build queue, and
// the queued -> running change, guarded by the state, lets exactly one of them run it. The
// running node holds a session-level advisory lock for the build (class kBuildRunLockClass, a
// hash of the id) on a connection of its own from before the change until the build leaves
// "running"; PostgreSQL drops it when that session ends, so a node that starts finds the
// builds a dead node left running (abandoned_running) by the locks it can take, and leaves a
// live node's alone.
//
// Batches: insert_batch locks its members' wait rows (SELECT ... FOR UPDATE, in job id order so
// that two planners cannot deadlock) and keeps only those that still point where the planner
// read them. A planner that waited for another's commit sees the rows as that commit left them
// (READ COMMITTED re-reads a row it waited for), so a job's print joins one batch build only.
// lead_batching() additionally lets one node at a time run the batch rounds.
//
// A lost connection: the advisory locks live as long as their session, so after one (which
// pg::Connection replaces by itself) a build being planned is no longer marked as live, and
// another node's sweep may requeue it and plan it again. Each run is therefore an attempt with
// a fencing number (the row's attempt count): its files go to an attempt folder of their own
// (attempt_dirs.h) and only the run whose number the row still has ends it (end_attempt), with
// the row locked while its files are promoted. The planning node checks its run every 500 ms
// (holds_run), taking the lock back if nobody took it, and stops a run it lost.
//
// Events: a trigger NOTIFYs kBuildEventsChannel with the build's id at each state event; the
// planning node NOTIFYs its progress events on kBuildProgressChannel (not stored: a stream
// that missed one sees the next).

#include <mutex>
#include <set>
#include <string>
#include <string_view>

#include "server/jobs/build_store.h"
#include "server/storage/pg_connection.h"

namespace countershade::server {

inline constexpr std::string_view kBuildEventsChannel = "countershade_build_events";
/// The progress of a build being planned, as a JSON progress event, for the other nodes' streams.
inline constexpr std::string_view kBuildProgressChannel = "countershade_build_progress";
/// The first key of the build run locks (the printers' class is 1729, the batching lock's 1731).
inline constexpr std::int32_t kBuildRunLockClass = 1730;

class PgBuildStore final : public BuildStore {
 public:
  /// Connects three times and migrates; throws pg::PgError.
  explicit PgBuildStore(const std::string& url);

  bool shared() const override { return true; }
  api::JobEvent insert(const api::Build& build) override;
  /// To "running": only with the build's run lock taken (nullopt when another session has
  /// it); out of "running": the lock is let go.
  std::optional<api::JobEvent> transition(const std::string& id,
                                          std::initializer_list<api::JobState> from,
                                          const BuildTransition& change) override;
  /// Only with the build's run lock taken (nullopt when another session has it).
  std::optional<BuildStart> start(const std::string& id) override;
  /// Lets the run lock go, whether the change applied or not: the run is over here.
  std::optional<api::JobEvent> end_attempt(const std::string& id, std::int64_t attempt,
                                           const BuildTransition& change,
                                           const std::function<void()>& while_locked) override;
  bool holds_run(const std::string& id, std::int64_t attempt) override;
  void set_cancel_requested(const std::string& id) override;
  /// NOTIFY on kBuildProgressChannel with the event as JSON.
  void notify_progress(const api::JobEvent& event) override;
  /// The running builds whose run lock nobody holds; this session holds each one's lock on
  /// return, until the caller's transition out of "running".
  std::vector<std::string> abandoned_running() override;
  bool lead_batching() override;

  BatchWait add_batch_wait(const std::string& job_id, const std::string& printer,
                           std::int64_t now_ms, bool renew) override;
  void drop_batch_wait(const std::string& job_id) override;
  std::optional<BatchWait> batch_wait(const std::string& job_id) override;
  bool batch_holds(const std::string& job_id) override;
  std::vector<BatchWait> waiting_prints() override;
  std::optional<api::JobEvent> insert_batch(api::Build& build, const std::string& printer,
                                            const std::optional<std::string>& from_build) override;
  std::vector<std::pair<std::string, std::string>> unsettled_batches() override;
  std::vector<std::string> batch_members(const std::string& build_id) override;
  void settle_batch(const std::string& build_id) override;
  void set_print_entry(const std::string& id, std::int64_t spool_entry_id) override;

  std::optional<api::Build> find(const std::string& id) override;
  std::vector<api::Build> list(int limit) override;
  std::vector<std::string> ids_in_state(api::JobState state) override;
  std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) override;
  std::optional<Tombstone> remove(const std::string& id, std::string_view reason) override;
  std::optional<Tombstone> tombstone(const std::string& id) override;

 private:
  /// The statement of a transition on the writer, applied only while the row's attempt count
  /// is `fence` when one is given; the caller holds write_mutex_. Returns the event and the
  /// attempt count after the change.
  std::optional<BuildStart> apply_transition(const std::string& id,
                                             std::initializer_list<api::JobState> from,
                                             const BuildTransition& change,
                                             std::optional<std::int64_t> fence = std::nullopt);
  /// A change into "running" (from `from`), with the build's run lock taken for it: nullopt,
  /// the lock let go, when another session has the lock or the change does not apply.
  std::optional<BuildStart> into_running(const std::string& id,
                                         std::initializer_list<api::JobState> from,
                                         const BuildTransition& change);
  /// Whether this session holds the advisory lock (lock_class, key); the caller holds
  /// locks_mutex_. Session locks are counted: a second take would need a second unlock.
  bool session_holds(std::int32_t lock_class, std::int32_t key);
  /// The build's run lock on locks_; the caller holds locks_mutex_.
  bool try_run_lock(const std::string& id);
  void run_unlock(const std::string& id);

  std::mutex write_mutex_;
  pg::Connection writer_;
  std::mutex read_mutex_;
  pg::Connection reader_;
  std::mutex locks_mutex_;
  pg::Connection locks_;
  std::set<std::string> running_here_;  // the builds whose run lock locks_ holds
};

}  // namespace countershade::server
