#pragma once
// Auto-batching (issue 14): a printer configured with auto_batch_minutes > 0 does not spool a
// print of one job at once (POST /api/v1/jobs/{id}/print, or a job's automatic print). The
// print is recorded as waiting for the printer's batch; once the printer's oldest waiting print
// has waited auto_batch_minutes, every print waiting for it is planned as one build (the build
// service, its default gap and rotation), and the build is printed as one spool entry. Jobs that
// do not fit the build are planned as the next build of the same batch, until all are placed.
//
// Exactly once across a kill -9 at any moment, in the build store (build_store.h):
//   - a wait is committed before the print is answered; waits survive restarts;
//   - one transaction stores the build, its record as a batch build and its members' waits
//     pointing to it: before it, the prints still wait; after it, the build is planned (the
//     build service plans a queued or interrupted build again at its start);
//   - a planned batch build is spooled unless the spool holds an entry of that build already
//     (its id is the entry's job_id, and it is new for each batch), then marked settled; a
//     crash between the spool's commit and the mark finds the entry and does not spool again;
//   - the next build of a batch (the jobs left over) is stored before the first is spooled.
// One thread does all of it, so no two steps of one batch race; on a shared store one node's
// thread at a time (BuildStore::lead_batching), and insert_batch's row locks keep a job in one
// batch build even if two planned at once. Until its batch build is
// spooled (or has failed), a job counts as waiting to print: DELETE is 409, retention keeps it.

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "api/job.h"
#include "server/jobs/build_service.h"
#include "server/jobs/job_service.h"

namespace countershade::server {

class AutoBatcher {
 public:
  /// Hooks itself into the job service's prints (JobService::set_auto_batch), so construct it
  /// before the job service starts: the start hands over the automatic prints a crash left.
  AutoBatcher(JobService& jobs, BuildService& builds);
  ~AutoBatcher();
  AutoBatcher(const AutoBatcher&) = delete;
  AutoBatcher& operator=(const AutoBatcher&) = delete;

  /// After the build service's start: settles what a crash left and starts the thread.
  void start();
  /// Stops the thread; waits stay stored, and a batch in progress is taken up at the next start.
  void stop();

  /// The job's print to `printer`, waiting for its batch; nullopt when the printer does not
  /// batch (0 minutes or unknown). `renew`: a print asked for again after the job's earlier
  /// batch was spooled waits anew (a print by hand); otherwise the earlier is returned.
  std::optional<api::AutoBatch> enqueue(const std::string& job_id, const std::string& printer,
                                        bool renew);
  /// The job's newest batched print, if any.
  std::optional<api::AutoBatch> find(const std::string& job_id);

 private:
  /// The printer's window in milliseconds; nullopt for a printer not configured, 0 for one
  /// whose batching was turned off since (its waiting prints are planned at once).
  std::optional<std::int64_t> window_ms(const std::string& printer) const;
  /// Plans every printer's due batch; returns when the next one is due (nullopt: none waits).
  std::optional<std::int64_t> plan_due_batches(std::int64_t now);
  /// Spools planned batch builds and plans the next builds of batches; true while a batch
  /// build still waits for its planning (or for the spool to take it).
  bool settle_batches();
  void settle(const std::string& build_id, const std::string& printer, bool& unsettled);
  void run(const std::stop_token& stop);

  JobService& jobs_;
  BuildService& builds_;
  std::mutex mutex_;
  std::condition_variable_any wake_;
  std::uint64_t changes_ = 0;  // counts enqueue() calls: a new wait may be due sooner
  std::jthread thread_;        // last: it uses everything above
};

}  // namespace countershade::server
