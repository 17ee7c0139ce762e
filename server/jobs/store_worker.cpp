#include "server/jobs/store_worker.h"

#include <sys/resource.h>
#include <unistd.h>

#include "server/jobs/attempt_dirs.h"
#include "server/jobs/durable_commit.h"
#include "server/log.h"

namespace countershade::server {
namespace {

using api::JobState;
namespace fs = std::filesystem;

// Between tries of a commit whose connection was lost.
constexpr std::chrono::milliseconds kCommitRetry{200};

void set_thread_nice(int nice) {
  // Linux: the nice value is per thread; best effort, like the in-process queue's workers.
  if (nice != 0 && setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice) != 0) {
    log_line("warning", "store worker: cannot set nice value " + std::to_string(nice));
  }
}

}  // namespace

StoreWorker::StoreWorker(PgJobStore& store, StoreWorkerOptions options, StoreWorkerHooks hooks,
                         Metrics& metrics)
    : store_(store), options_(std::move(options)), hooks_(std::move(hooks)), metrics_(metrics) {}

StoreWorker::~StoreWorker() {
  stop();
}

fs::path StoreWorker::attempt_dir(const fs::path& jobs_dir, const std::string& id,
                                  std::int64_t attempt) {
  return server::attempt_dir(jobs_dir / id, attempt);
}

void StoreWorker::start() {
  listener_ = std::make_unique<pg::Listener>(store_.url(),
                                             std::vector<std::string>{std::string(kQueuedChannel)});
  listen_thread_ = std::jthread([this](const std::stop_token& stop) { listen_loop(stop); });
  heartbeat_thread_ = std::jthread([this](const std::stop_token& stop) { heartbeat_loop(stop); });
  for (int i = 0; i < options_.threads; ++i) runners_.emplace_back([this] { run_loop(); });
}

void StoreWorker::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && runners_.empty()) return;
    stopping_ = true;
    for (auto& [id, attempt] : running_) stop_attempt(*attempt, StopReason::shutdown);
  }
  wake_.notify_all();
  if (listener_) listener_->wake();
  for (auto& thread : runners_) thread.join();
  runners_.clear();
  // After the runners: their last commits come before the heartbeat stops renewing.
  for (auto* thread : {&listen_thread_, &heartbeat_thread_}) {
    if (thread->joinable()) {
      thread->request_stop();
      if (thread == &listen_thread_ && listener_) listener_->wake();
      thread->join();
    }
  }
}

bool StoreWorker::cancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  const auto it = running_.find(id);
  if (it == running_.end()) return false;
  stop_attempt(*it->second, StopReason::canceled);
  return true;
}

std::size_t StoreWorker::running() const {
  std::lock_guard lock(mutex_);
  return running_.size();
}

void StoreWorker::stop_attempt(Attempt& attempt, StopReason reason) {
  // The first reason wins: a job canceled and then shut down is canceled.
  if (attempt.reason == StopReason::none) attempt.reason = reason;
  attempt.stop.request_stop();
}

void StoreWorker::pause(std::chrono::milliseconds delay) {
  std::unique_lock lock(mutex_);
  wake_.wait_for(lock, delay, [this] { return stopping_; });
}

void StoreWorker::run_loop() {
  set_thread_nice(options_.nice);
  int failures = 0;
  for (;;) {
    std::uint64_t seen = 0;
    {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
      seen = wake_generation_;
    }
    try {
      if (const auto claim = store_.claim(options_.node, options_.lease)) {
        failures = 0;
        run_attempt(*claim);
        continue;  // there may be more
      }
      failures = 0;
    } catch (const std::exception& e) {
      // The store is down or refused: wait a poll interval and try again.
      if (failures++ % 30 == 0)
        log_line("warning", std::string("store worker: claim: ") + e.what());
      pause(options_.poll);
      continue;
    }
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, options_.poll, [&] { return stopping_ || wake_generation_ != seen; });
  }
}

void StoreWorker::listen_loop(const std::stop_token& stop) {
  int failures = 0;
  while (!stop.stop_requested()) {
    try {
      const auto received = listener_->wait(options_.poll);
      failures = 0;
      if (received.empty()) continue;
      {
        std::lock_guard lock(mutex_);
        ++wake_generation_;
      }
      wake_.notify_all();
    } catch (const std::exception& e) {
      if (failures++ % 30 == 0) {
        log_line("warning", std::string("store worker: listen: ") + e.what());
      }
      pause(options_.poll);
    }
  }
}

void StoreWorker::heartbeat_loop(const std::stop_token& stop) {
  std::mutex sleep_mutex;
  std::condition_variable_any sleep;
  std::unique_lock sleep_lock(sleep_mutex);
  for (;;) {
    sleep.wait_for(sleep_lock, stop, options_.heartbeat, [] { return false; });
    if (stop.stop_requested()) return;
    renew_all();
    try {
      const auto requeued = store_.requeue_expired(now_ms());
      metrics_.count_leases_expired(requeued.size());
      for (const auto& id : requeued) {
        log_job_event("warning", id, "requeued", {{"reason", "lease_expired"}});
      }
      heartbeat_failures_ = 0;
    } catch (const std::exception& e) {
      if (heartbeat_failures_++ % 30 == 0) {
        log_line("warning", std::string("store worker: sweep: ") + e.what());
      }
    }
  }
}

void StoreWorker::renew_all() {
  std::vector<std::pair<std::string, std::shared_ptr<Attempt>>> attempts;
  {
    std::lock_guard lock(mutex_);
    attempts.assign(running_.begin(), running_.end());
  }
  for (const auto& [id, attempt] : attempts) {
    std::optional<StopReason> stop_for;
    try {
      const auto renewal = store_.renew(id, attempt->number, options_.lease);
      if (!renewal.held) {
        stop_for = StopReason::lease_lost;
      } else {
        metrics_.count_lease_renewal();
        std::lock_guard lock(mutex_);
        attempt->lease_expires_at_ms = now_ms() + options_.lease.count();
        if (renewal.cancel_requested) stop_for = StopReason::canceled;
      }
    } catch (const std::exception& e) {
      // Unreachable store: the run goes on while its lease lasts, since the store may come back
      // in time; past it another node may have the job, so this run is of no use any more.
      // One line per outage and job, then every 30th heartbeat: the store's own log says more.
      if (heartbeat_failures_++ % 30 == 0) {
        log_job_event("warning", id, "lease_renewal_failed", {{"error", e.what()}});
      }
      std::lock_guard lock(mutex_);
      if (now_ms() >= attempt->lease_expires_at_ms) stop_for = StopReason::lease_lost;
    }
    if (stop_for) {
      std::lock_guard lock(mutex_);
      stop_attempt(*attempt, *stop_for);
    }
  }
}

void StoreWorker::run_attempt(const Claim& claim) {
  metrics_.count_claim();
  if (hooks_.on_event) hooks_.on_event(claim.event);
  log_job_event("info", claim.job_id, "claimed",
                {{"attempt", std::to_string(claim.attempt)}, {"node", options_.node}});
  const auto dir = attempt_dir(options_.jobs_dir, claim.job_id, claim.attempt);
  auto attempt = std::make_shared<Attempt>();
  attempt->number = claim.attempt;
  attempt->lease_expires_at_ms = claim.lease_expires_at_ms;
  {
    std::lock_guard lock(mutex_);
    // A stop() between the claim and here must still reach the run.
    if (stopping_) stop_attempt(*attempt, StopReason::shutdown);
    running_[claim.job_id] = attempt;
  }
  AttemptResult result;
  try {
    remove_earlier_attempts(dir.parent_path(), dir);
    fs::create_directories(dir);
    result = hooks_.run(claim, dir, attempt->stop.get_token());
  } catch (...) {
    result.failure = job_failure_from(std::current_exception());
  }
  StopReason reason = StopReason::none;
  {
    std::lock_guard lock(mutex_);
    reason = attempt->reason;
  }
  if (const auto change = ending(result, reason)) {
    commit(claim, *change, dir, *attempt);
  } else {
    log_job_event("warning", claim.job_id, "lease_lost",
                  {{"attempt", std::to_string(claim.attempt)}, {"node", options_.node}});
  }
  std::error_code ignored;
  fs::remove_all(dir, ignored);  // gone already when promoted
  std::lock_guard lock(mutex_);
  running_.erase(claim.job_id);
}

std::optional<Transition> StoreWorker::ending(const AttemptResult& result,
                                              StopReason reason) const {
  if (!result.failure) {
    return Transition{.to = JobState::succeeded, .report = result.report, .finish = true};
  }
  if (result.failure->code != FailureCode::canceled) {
    return Transition{.to = JobState::failed, .error = to_api(*result.failure), .finish = true};
  }
  switch (reason) {
    case StopReason::canceled:
      return Transition{.to = JobState::canceled, .finish = true};
    case StopReason::lease_lost:
      return std::nullopt;
    case StopReason::none:
    case StopReason::shutdown:
      break;
  }
  return Transition{.to = JobState::queued};  // given back: another node may run it now
}

std::optional<api::JobEvent> StoreWorker::commit_once(const Claim& claim, const Transition& change,
                                                      const fs::path& dir) {
  const bool succeeded = change.to == JobState::succeeded;
  return commit_durably(
      claim.job_id, change.to,
      [this] {
        std::lock_guard lock(mutex_);
        return stopping_;
      },
      [&] {
        return store_.transition_fenced(claim.job_id, claim.attempt, change,
                                        succeeded
                                            ? std::function<void()>([&] { promote_attempt(dir); })
                                            : std::function<void()>());
      });
}

void StoreWorker::commit(const Claim& claim, const Transition& change, const fs::path& dir,
                         const Attempt& attempt) {
  std::optional<api::JobEvent> event;
  for (int failed = 1;; ++failed) {
    try {
      event = commit_once(claim, change, dir);
      break;
    } catch (const std::exception& e) {
      // A lost connection is tried again while the lease lasts: the store may be back in time,
      // and until the lease ends no other attempt can have the job. Past it, or on any other
      // error, the job is left running: its lease runs out and another attempt runs it.
      const auto* pg_error = dynamic_cast<const pg::PgError*>(&e);
      bool retry = pg_error != nullptr && pg_error->is_connection_error();
      {
        std::lock_guard lock(mutex_);
        retry = retry && !stopping_ && now_ms() < attempt.lease_expires_at_ms;
      }
      if (!retry) {
        log_job_event("error", claim.job_id, "commit_failed",
                      {{"attempt", std::to_string(claim.attempt)}, {"error", e.what()}});
        return;
      }
      if (failed == 1) {
        log_job_event("warning", claim.job_id, "commit_retry",
                      {{"attempt", std::to_string(claim.attempt)}, {"error", e.what()}});
      }
      pause(kCommitRetry);
    }
  }
  if (!event) {
    log_job_event(
        "warning", claim.job_id, "commit_refused",
        {{"attempt", std::to_string(claim.attempt)}, {"reason", "a newer attempt holds the job"}});
    return;
  }
  log_job_event("info", claim.job_id, std::string(api::to_string(change.to)),
                {{"attempt", std::to_string(claim.attempt)}, {"node", options_.node}});
  if (hooks_.on_event) hooks_.on_event(*event);
}

}  // namespace countershade::server
