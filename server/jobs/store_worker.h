#pragma once
// The worker loop of a node sharing a PostgreSQL store (role worker or all; issue 17). Jobs
// are not handed to it: it claims the oldest queued one (PgJobStore::claim, FOR UPDATE SKIP
// LOCKED, so two nodes never get the same job), runs it under a lease, and commits with the
// attempt as fencing number, so that a worker that comes back after its lease ran out cannot
// commit over the newer attempt.
//
// - Wake-up: a LISTEN on kQueuedChannel starts a claim as soon as a job is queued on any node;
//   without a notification (lost while the connection was down), claims are tried every
//   `poll` anyway.
// - Heartbeat: every `heartbeat` each running attempt renews its lease. A renewal that finds
//   the job gone to another attempt, or a lease that ran out while the store could not be
//   reached, stops the run: the job is someone else's now. A cancel asked on any node is seen
//   there too, so a run stops within one heartbeat of it (at once when asked on this node).
// - Sweep: the same thread puts jobs whose lease ran out back to queued (requeue_expired).
// - Results: a run writes into jobs/<id>/attempt-<n>/; they are renamed into jobs/<id>/ inside
//   the fenced commit's transaction, with the job's row locked, so only the attempt that still
//   holds the job moves files into place, and two attempts never interleave their renames.
// - Store outage: a run goes on while its lease lasts (renewals fail meanwhile), and its commit
//   is tried again until the store is back; once the lease has run out the run stops and leaves
//   the job to the sweep, which requeues it when the store is back. A commit whose answer was
//   lost but which did commit is then logged as refused: its state and files are right.
// - stop(): running attempts stop and give their jobs back (queued) at once, not at the end of
//   their lease.
// Every thread catches everything: no exception escapes a thread.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/jobs/job_failure.h"
#include "server/jobs/metrics.h"
#include "server/jobs/pg_job_store.h"
#include "server/storage/pg_listener.h"

namespace countershade::server {

struct StoreWorkerOptions {
  std::string node = "worker";  // the lease owner's name in the row and the log (host:pid)
  int threads = 1;              // jobs run at once on this node
  std::chrono::milliseconds lease{30'000};
  std::chrono::milliseconds heartbeat{5'000};  // well below the lease: a few renewals may fail
  std::chrono::milliseconds poll{2'000};       // claims without a notification
  std::filesystem::path jobs_dir;              // <data dir>/jobs, shared by every node
  int nice = 0;                                // of the run threads (job_queue.h)
};

/// How an attempt's run ended: a report (the results are in its folder), or why not.
struct AttemptResult {
  nlohmann::json report;
  std::optional<JobFailure> failure;
};

struct StoreWorkerHooks {
  /// Runs the claimed job, writing its results into `out_dir`; stops (failure canceled) when
  /// the token says. Exceptions are taken as failures.
  std::function<AttemptResult(const Claim& claim, const std::filesystem::path& out_dir,
                              std::stop_token stop)>
      run;
  /// Every state event this worker committed (its claims' "running" too); optional.
  std::function<void(const api::JobEvent& event)> on_event;
};

class StoreWorker {
 public:
  /// Nothing runs before start().
  StoreWorker(PgJobStore& store, StoreWorkerOptions options, StoreWorkerHooks hooks,
              Metrics& metrics);
  ~StoreWorker();
  StoreWorker(const StoreWorker&) = delete;
  StoreWorker& operator=(const StoreWorker&) = delete;

  /// Connects its listener (throws pg::PgError when the store cannot be reached) and starts
  /// the threads.
  void start();
  /// Stops claiming, stops the running attempts (their jobs go back to queued), joins.
  /// Idempotent.
  void stop();
  /// Stops this node's run of the job as canceled; false when it does not run here.
  bool cancel(const std::string& id);
  std::size_t running() const;

  /// Where attempt `attempt` of a job writes its results.
  static std::filesystem::path attempt_dir(const std::filesystem::path& jobs_dir,
                                           const std::string& id, std::int64_t attempt);

 private:
  enum class StopReason { none, canceled, lease_lost, shutdown };
  struct Attempt {
    std::int64_t number = 0;
    std::int64_t lease_expires_at_ms = 0;
    std::stop_source stop;
    StopReason reason = StopReason::none;  // under mutex_
  };

  void run_loop();
  void listen_loop(const std::stop_token& stop);
  void heartbeat_loop(const std::stop_token& stop);
  void run_attempt(const Claim& claim);
  /// The transition that ends the attempt, nullopt when the job is no longer its to end.
  std::optional<Transition> ending(const AttemptResult& result, StopReason reason) const;
  /// Commits the ending, fenced; a lost connection is tried again while the lease lasts.
  void commit(const Claim& claim, const Transition& change, const std::filesystem::path& dir,
              const Attempt& attempt);
  std::optional<api::JobEvent> commit_once(const Claim& claim, const Transition& change,
                                           const std::filesystem::path& dir);
  void renew_all();
  void stop_attempt(Attempt& attempt, StopReason reason);
  /// Sleeps until `delay` passed or stop() was called.
  void pause(std::chrono::milliseconds delay);

  PgJobStore& store_;
  const StoreWorkerOptions options_;
  const StoreWorkerHooks hooks_;
  Metrics& metrics_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::uint64_t wake_generation_ = 0;  // +1 per notification: a claim is worth trying
  bool stopping_ = false;
  std::map<std::string, std::shared_ptr<Attempt>> running_;
  int heartbeat_failures_ = 0;  // the heartbeat thread's store errors in a row, for the log
  std::unique_ptr<pg::Listener> listener_;
  std::vector<std::thread> runners_;
  std::jthread listen_thread_;
  std::jthread heartbeat_thread_;
};

}  // namespace countershade::server
