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
// Limit: the advisory locks live as long as their session; after a lost connection (which
// pg::Connection replaces by itself) a build being planned is no longer marked as live, and a
// node starting meanwhile would plan it again (the later commit wins; the files are the same
// jobs packed the same way).
//
// Events: a trigger NOTIFYs kBuildEventsChannel with the build's id at each state event.

#include <mutex>
#include <set>
#include <string>
#include <string_view>

#include "server/jobs/build_store.h"
#include "server/storage/pg_connection.h"

namespace countershade::server {

inline constexpr std::string_view kBuildEventsChannel = "countershade_build_events";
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
  void set_cancel_requested(const std::string& id) override;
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
  /// The statement of a transition on the writer; the caller holds write_mutex_.
  std::optional<api::JobEvent> apply_transition(const std::string& id,
                                                std::initializer_list<api::JobState> from,
                                                const BuildTransition& change);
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
