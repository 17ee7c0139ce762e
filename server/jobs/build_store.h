#pragma once
// The durable build table: the builds, their state events and tombstones, and the
// auto-batching tables beside them, behind one interface with two implementations, as the job
// store has: SQLite in the data dir (sqlite_build_store.h, the default) and PostgreSQL shared
// by several api nodes (pg_build_store.h); open_build_store.h picks one from the `store`
// setting. Both keep the same contract:
// - every state change is one transaction that also appends the state event, so the ids a
//   client resumes an event stream from survive restarts;
// - a transition applies only from the states it names (checked inside that transaction);
// - insert_batch() puts a job's waiting print into one batch build only, whatever number of
//   nodes plan batches at once.
// Thread-safe: any thread may call any member.

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/build.h"
#include "api/job_event.h"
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

/// A build's run, begun: its "running" event, and its attempt number (1 for the first run, 2
/// for the next ...), the fencing number that lets only this run end it (end_attempt).
struct BuildStart {
  api::JobEvent event;
  std::int64_t attempt = 0;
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
  virtual ~BuildStore() = default;

  /// Shared by several api nodes (PostgreSQL): others may add rows this node hears nothing of.
  virtual bool shared() const = 0;

  /// Stores a new queued build and its first event; the commit precedes the 201.
  virtual api::JobEvent insert(const api::Build& build) = 0;
  /// Applies the change when the build is in one of `from`; nullopt when it is not or is unknown.
  virtual std::optional<api::JobEvent> transition(const std::string& id,
                                                  std::initializer_list<api::JobState> from,
                                                  const BuildTransition& change) = 0;
  /// queued -> running, attempts + 1; nullopt when it is not queued (canceled meanwhile, or
  /// started by another node first).
  virtual std::optional<BuildStart> start(const std::string& id) = 0;
  /// Out of "running", only while the build is in the run of `attempt`: a run that lost the
  /// build to another node cannot end it (nullopt). `while_locked` runs inside the transaction,
  /// after that check and before the change (the run's files are promoted there, so that no
  /// other attempt can fall between); what it throws rolls the change back.
  virtual std::optional<api::JobEvent> end_attempt(
      const std::string& id, std::int64_t attempt, const BuildTransition& change,
      const std::function<void()>& while_locked = {}) = 0;
  /// Whether the run of `attempt` is still this node's: the build is running in that attempt,
  /// and on a shared store this session holds its run lock (taken back when a lost connection
  /// dropped it, unless another node took it first).
  virtual bool holds_run(const std::string& id, std::int64_t attempt) = 0;
  virtual void set_cancel_requested(const std::string& id) = 0;
  /// Tells the other nodes of a progress event of a build planned here (a shared store; one
  /// node has nobody to tell). Throws the store's error: the caller may drop it.
  virtual void notify_progress(const api::JobEvent& event) = 0;
  /// Running builds that no live node runs: at a start, those a crash (of this node, or on a
  /// shared store of any node) left running. On a shared store a build a live node plans is
  /// not one of them (pg_build_store.h says how that is known).
  virtual std::vector<std::string> abandoned_running() = 0;
  /// Whether this node runs the batch rounds now (auto_batcher.h): always on SQLite; on a
  /// shared store one node at a time, another taking over when its session ends.
  virtual bool lead_batching() = 0;

  // Auto-batching (auto_batcher.h).
  /// Records a job's print as waiting for its printer's batch, since now_ms. A print of the
  /// job already waiting, or in a batch not yet settled, is returned as it is; so is one in a
  /// settled batch unless `renew` (then it waits anew).
  virtual BatchWait add_batch_wait(const std::string& job_id, const std::string& printer,
                                   std::int64_t now_ms, bool renew) = 0;
  /// A waiting print whose job has nothing to print any more (removed, or run again).
  virtual void drop_batch_wait(const std::string& job_id) = 0;
  virtual std::optional<BatchWait> batch_wait(const std::string& job_id) = 0;
  /// The job's print waits for a batch, or is in a batch build not yet settled.
  virtual bool batch_holds(const std::string& job_id) = 0;
  /// The prints waiting for no batch yet, oldest first.
  virtual std::vector<BatchWait> waiting_prints() = 0;
  /// In one transaction: the queued build, its record as a batch of `printer`, and each of its
  /// jobs' waits pointing to it. Only the jobs whose wait still points to `from_build` (nullopt:
  /// still waiting for a batch) join; the build's jobs are narrowed to them, in their order,
  /// and nothing is stored when none is left (nullopt): another planner took them first. A
  /// crash before the commit leaves them waiting; after, the build is planned and printed once.
  virtual std::optional<api::JobEvent> insert_batch(
      api::Build& build, const std::string& printer,
      const std::optional<std::string>& from_build) = 0;
  /// Batch builds (id, printer) not yet spooled or given up, oldest first.
  virtual std::vector<std::pair<std::string, std::string>> unsettled_batches() = 0;
  /// The jobs whose waits point to the batch build.
  virtual std::vector<std::string> batch_members(const std::string& build_id) = 0;
  /// The batch build was spooled (or failed): nothing more is done for it.
  virtual void settle_batch(const std::string& build_id) = 0;
  /// Records the spool entry the build's print became.
  virtual void set_print_entry(const std::string& id, std::int64_t spool_entry_id) = 0;

  virtual std::optional<api::Build> find(const std::string& id) = 0;
  /// Newest first.
  virtual std::vector<api::Build> list(int limit) = 0;
  /// Oldest first (the order they run in).
  virtual std::vector<std::string> ids_in_state(api::JobState state) = 0;
  virtual std::vector<api::JobEvent> events_after(const std::string& id, std::uint64_t after) = 0;
  /// Deletes a finished build's row and events and leaves its tombstone, in one transaction;
  /// nullopt when it is unknown or not finished.
  virtual std::optional<Tombstone> remove(const std::string& id, std::string_view reason) = 0;
  virtual std::optional<Tombstone> tombstone(const std::string& id) = 0;
};

}  // namespace countershade::server
