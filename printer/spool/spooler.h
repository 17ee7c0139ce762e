#pragma once
// The print spooler: a durable queue of spool entries (in SQLite, or in a store several processes
// share: spool_store.h), one worker thread per printer.
//
// Contract
// - submit() persists the entry (a committed transaction, synchronous=FULL) before it returns:
//   an entry that was returned is never lost. It refuses (SpoolRefused) when the spooler is
//   stopping or max_active entries are already pending or sending, and throws ParamError("printer")
//   for an unknown printer. Submitting a job to a printer that already has an active entry for it
//   returns that entry instead of queueing a second print.
// - Per printer, entries are sent one at a time in submission order. A backend's retry outcome
//   (offline, busy, unplugged) keeps the entry at the head of its printer's queue and tries again
//   after an exponential backoff, up to max_attempts; failed ends it at once.
// - States are IPP's: pending -> sending -> completed | failed | canceled. cancel() ends a pending
//   entry at once; for a sending entry it asks the backend to stop at a safe point and the entry
//   ends canceled, unless the print had already reached the device (then completed).
// - start() recovers: entries found sending (the process died mid-send) go back to pending and
//   are sent again, with handover_started telling the backend how far the earlier attempt got; the
//   hot folder's names make that resend replace rather than double. start() takes an exclusive
//   lock beside the database, so two processes never run workers on the same spool.
// - On a shared store (spool_store.h) several processes run spoolers on the same entries, and
//   each printer is driven by the one that holds its right (SpoolStore::try_drive): start()
//   takes no file lock and recovers nothing; a watcher thread takes and confirms the printers'
//   rights, and recovers a printer's entries left sending takeover_grace after taking it (at
//   once when none is left sending).
// - stop() refuses new submissions, lets each running send finish (backends bound their own time)
//   or, with StopMode::abort, stops them at a safe point and keeps their entries pending, and
//   joins the workers. The destructor stops. No exception escapes a worker: whatever a backend
//   throws becomes a failed attempt with its message.
// - Queue time (created -> first send) and run time (first send -> finished) are kept apart.
//
// Thread-safe: every public member may be called from any thread.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "printer/backends/backend.h"
#include "printer/printer_config.h"
#include "printer/spool/job_ticket.h"
#include "printer/spool/spool_entry.h"
#include "printer/spool/spool_store.h"

namespace countershade::printer {

enum class PrinterState { idle, busy, offline };
std::string_view state_name(PrinterState state);

struct PrinterStatus {
  std::string name;
  std::string uri;
  PrinterProfile model;  // the printer's profile (printer_config.h)
  PrinterState state = PrinterState::idle;
  std::string last_error;
  std::size_t queue_length = 0;  // pending + sending
};

/// No such entry (404), or it is already final and cannot be canceled (409).
class SpoolNotFound : public Error {
 public:
  using Error::Error;
};
class SpoolConflict : public Error {
 public:
  using Error::Error;
};

struct SpoolerOptions {
  /// SQLite file; may be the server's job store (the spooler keeps to its own table). Unused
  /// when `store` is given.
  std::filesystem::path database;
  /// Another store of the entries (a shared one: spool_store.h); default the SQLite file above.
  std::shared_ptr<SpoolStore> store;
  /// On a shared store: how often the spooler confirms (or tries to take) each printer's right
  /// to drive it. A printer whose right is lost is handed no entry, and its send under way is
  /// told to stop at a safe point, until the right is taken again. Each check also reads the
  /// entry being sent: a cancel asked at another node stops the send within one interval.
  std::chrono::milliseconds drive_check_interval{500};
  /// On a shared store: how long a printer is held before the entries another process left
  /// sending on it are sent again, so that a process that just lost the printer has noticed
  /// (within drive_check_interval) and stopped its send, or recorded its outcome.
  std::chrono::milliseconds takeover_grace{2'000};
  int max_attempts = 20;
  std::chrono::milliseconds initial_backoff{2'000};
  std::chrono::milliseconds max_backoff{300'000};
  double backoff_factor = 2.0;
  std::size_t max_active = 1000;  // pending + sending entries over all printers
  /// How often an idle worker looks for entries that another process's submit() added; its own
  /// process's submits wake it at once.
  std::chrono::milliseconds idle_poll_interval{2'000};
  /// How long a worker pauses after the database failed (disk full, I/O error) before it tries
  /// again, rather than spin.
  std::chrono::milliseconds database_retry_interval{1'000};
  /// How often wait() reads the entry again, for workers of another process on the database.
  std::chrono::milliseconds wait_poll_interval{250};
  /// Which backend sends to a printer; default make_backend(). Tests inject their own.
  std::function<std::unique_ptr<Backend>(const PrinterConfig&)> backend_factory;
  /// Called after every state change of an entry, from the thread that made it; keep it short
  /// and do not call back into the spooler from it.
  std::function<void(const SpoolEntry&)> on_change;
};

class Spooler {
 public:
  Spooler(std::vector<PrinterConfig> printers, SpoolerOptions options);
  ~Spooler();
  Spooler(const Spooler&) = delete;
  Spooler& operator=(const Spooler&) = delete;

  /// Recovers interrupted entries and starts the workers. Throws SpoolRefused if another process
  /// runs a spooler on the same database.
  void start();
  enum class StopMode {
    wait,   // running sends finish (their backends bound the time they take)
    abort,  // running sends are told to stop at their next safe point; their entries go back
            // to pending and are sent again after the next start()
  };
  /// Stops accepting, ends or waits for running sends, joins the workers. Idempotent.
  void stop(StopMode mode = StopMode::wait);

  /// What a submit gives when the printer has entries of the job already.
  enum class Resubmit {
    merge_active,  // its pending or sending entry, else a new one (a print asked again)
    once,          // its newest entry in any state: an automatic print, once per job and
                   // printer, even when two api nodes submit it (checked in one transaction)
  };
  /// The ticket is the job ticket the backend delivers (hot folder: "<job>.<entry>.json"); see
  /// make_ticket(). The print file must stay in place until the entry is final.
  SpoolEntry submit(const std::string& job_id, const std::string& printer,
                    const std::filesystem::path& print_file, nlohmann::json ticket = {},
                    Resubmit resubmit = Resubmit::merge_active);
  SpoolEntry cancel(std::int64_t id);
  std::optional<SpoolEntry> get(std::int64_t id) const;
  /// Newest first; optionally of one printer / one job / in one state.
  std::vector<SpoolEntry> list(const std::optional<std::string>& printer = std::nullopt,
                               const std::optional<std::string>& job_id = std::nullopt,
                               std::size_t limit = 1000,
                               std::optional<SpoolState> state = std::nullopt) const;
  /// Waits until the entry is final or the deadline passes; returns its latest state.
  std::optional<SpoolEntry> wait(std::int64_t id,
                                 std::chrono::steady_clock::time_point deadline) const;

  std::vector<PrinterStatus> printers() const;
  bool has_printer(const std::string& name) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace countershade::printer
