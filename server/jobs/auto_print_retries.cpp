#include "server/jobs/auto_print_retries.h"

#include <algorithm>

namespace countershade::server {

AutoPrintRetries::AutoPrintRetries(Backoff backoff, Attempt attempt, OnChange on_change,
                                   Clock clock)
    : backoff_(backoff),
      attempt_(std::move(attempt)),
      on_change_(std::move(on_change)),
      clock_(std::move(clock)) {}

AutoPrintRetries::~AutoPrintRetries() {
  stop();
}

void AutoPrintRetries::start() {
  if (thread_.joinable()) return;
  thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

void AutoPrintRetries::stop() {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  thread_.join();
}

api::AutoPrintRetry AutoPrintRetries::record_failure(const std::string& job_id,
                                                     const std::string& printer,
                                                     const std::string& error) {
  auto& retry = waiting_[job_id];
  retry.printer = printer;
  ++retry.attempts;
  retry.last_error = error;
  retry.next_attempt_ms = clock_() + backoff_delay(backoff_, retry.attempts).count();
  ++changes_;
  wake_.notify_all();
  return retry;
}

void AutoPrintRetries::failed(const std::string& job_id, const std::string& printer,
                              const std::string& error) {
  api::AutoPrintRetry retry;
  {
    std::lock_guard lock(mutex_);
    retry = record_failure(job_id, printer, error);
  }
  on_change_(job_id, retry);
}

std::optional<api::AutoPrintRetry> AutoPrintRetries::find(const std::string& job_id) const {
  std::lock_guard lock(mutex_);
  if (const auto it = waiting_.find(job_id); it != waiting_.end()) return it->second;
  return std::nullopt;
}

void AutoPrintRetries::run(const std::stop_token& stop) {
  std::unique_lock lock(mutex_);
  while (!stop.stop_requested()) {
    const auto due = std::min_element(waiting_.begin(), waiting_.end(), [](auto& a, auto& b) {
      return a.second.next_attempt_ms < b.second.next_attempt_ms;
    });
    if (due == waiting_.end()) {
      // Nothing waits: sleep until failed() adds a wait (it notifies) or the stop.
      wake_.wait(lock, stop, [this] { return !waiting_.empty(); });
      continue;
    }
    const auto wait_ms = due->second.next_attempt_ms - clock_();
    if (wait_ms > 0) {
      // Woken early by a new wait (it may be due sooner) or the stop; then look again.
      const auto seen = changes_;
      wake_.wait_for(lock, stop, std::chrono::milliseconds(wait_ms),
                     [this, seen] { return changes_ != seen; });
      continue;
    }
    const std::string job_id = due->first;
    const std::string printer = due->second.printer;
    lock.unlock();
    std::optional<std::string> error;
    try {
      error = attempt_(job_id, printer);
    } catch (const std::exception& e) {
      error = e.what();  // the attempt maps its own errors; this is the last line of defence
    } catch (...) {
      error = "unknown error";
    }
    lock.lock();
    std::optional<api::AutoPrintRetry> now_waiting;
    if (error) {
      now_waiting = record_failure(job_id, printer, *error);
    } else {
      waiting_.erase(job_id);
    }
    lock.unlock();
    on_change_(job_id, now_waiting);
    lock.lock();
  }
}

}  // namespace countershade::server
