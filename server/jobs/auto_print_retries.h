#pragma once
// Auto-prints waiting to be tried again. A job whose params ask for a print is spooled as soon
// as it succeeds (JobService::auto_print); when the spool cannot take it then (full, the printer
// no longer configured, the spooler refusing), the print waits here and is tried again on this
// class's thread, after an exponential backoff (engine/base/backoff.h), until it is spooled.
// While it waits the job is "waiting to print": its document and event stream show the wait,
// and retention keeps the job.
//
// The waits are kept in memory only: a start tries every print request that has no spool entry
// again anyway (JobStore::unspooled_prints), and a failure there starts a new wait here.
//
// Thread-safe. The callbacks run on the retry thread (or on the thread calling failed()),
// without the lock held, so they may call find().

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>

#include "api/job.h"
#include "engine/base/backoff.h"

namespace countershade::server {

class AutoPrintRetries {
 public:
  /// Spools the job's print. Returns the reason of a failed attempt (for clients: no server
  /// paths), or nullopt when nothing is left to retry (spooled, or the job is gone).
  using Attempt = std::function<std::optional<std::string>(const std::string& job_id,
                                                           const std::string& printer)>;
  /// After every change of a job's wait: the wait as it is now, nullopt once it is over.
  using OnChange =
      std::function<void(const std::string& job_id, const std::optional<api::AutoPrintRetry>&)>;
  /// Milliseconds since the Unix epoch; tests may pass their own clock.
  using Clock = std::function<std::int64_t()>;

  AutoPrintRetries(Backoff backoff, Attempt attempt, OnChange on_change, Clock clock);
  ~AutoPrintRetries();
  AutoPrintRetries(const AutoPrintRetries&) = delete;
  AutoPrintRetries& operator=(const AutoPrintRetries&) = delete;

  /// Starts the retry thread.
  void start();
  /// Waits for an attempt in progress and stops the thread; the waits stay (in memory) and
  /// failed() still records, so a job that ends during a stop is retried after the next start.
  void stop();

  /// The job's print failed (its first attempt, made by the caller): it waits for the next,
  /// backoff_delay(attempts) from now.
  void failed(const std::string& job_id, const std::string& printer, const std::string& error);
  /// The job's wait, if its print is waiting to be retried.
  std::optional<api::AutoPrintRetry> find(const std::string& job_id) const;

 private:
  /// Counts a failed attempt and schedules the next; the caller holds mutex_. Returns the wait.
  api::AutoPrintRetry record_failure(const std::string& job_id, const std::string& printer,
                                     const std::string& error);
  void run(const std::stop_token& stop);

  const Backoff backoff_;
  const Attempt attempt_;
  const OnChange on_change_;
  const Clock clock_;
  mutable std::mutex mutex_;
  std::condition_variable_any wake_;
  std::map<std::string, api::AutoPrintRetry> waiting_;
  std::uint64_t changes_ = 0;  // counts record_failure() calls: a new wait may be due sooner
  std::jthread thread_;        // last: it uses everything above
};

}  // namespace countershade::server
