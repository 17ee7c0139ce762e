#pragma once
// Where the spooler keeps its entries: the statements of spooler.h's contract, one state change
// each (its own transaction), behind one interface so that one process's SQLite file
// (sqlite_spool_store.h, the default) and a PostgreSQL store shared by several nodes
// (server/jobs/pg_spool_store.h, issue 17) run the same spooler.
//
// A shared store adds the right to drive a printer: try_drive() takes it (PostgreSQL: an
// advisory lock per printer on the store's own session) and claim() succeeds only while it is
// held, checked in the claim's own statement, so two nodes never send to one printer even in
// the moment one of them loses its session. A local store is one process's (the spooler's
// file lock): it always drives every printer.
//
// Not thread-safe: the spooler calls it under its own mutex.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "printer/spool/spool_entry.h"

namespace countershade::printer {

/// An entry as stored, with what only the spooler reads: whether an attempt cut short had
/// already handed the print to the device (the backend's on_handover).
struct StoredEntry {
  SpoolEntry entry;
  bool delivered = false;
};

struct NewSpoolEntry {
  std::string job_id;
  std::string printer;
  std::filesystem::path print_file;  // absolute
  std::string ticket;                // JSON text
  std::int64_t now_ms = 0;
  /// The job's newest entry on the printer, in any state, is the one asked for (an automatic
  /// print, made once per job and printer); otherwise only a pending or sending one is.
  bool once = false;
};

/// An attempt's outcome as record() writes it.
struct SpoolOutcome {
  SpoolState state = SpoolState::pending;
  std::string message;
  std::int64_t now_ms = 0;
  std::optional<std::int64_t> next_attempt_ms;
};

struct SpoolQuery {
  std::optional<std::string> printer;
  std::optional<std::string> job_id;
  std::optional<SpoolState> state;
  std::size_t limit = 1000;
};

class SpoolStore {
 public:
  virtual ~SpoolStore() = default;

  /// Several processes share the entries (then printers are driven under try_drive()).
  virtual bool shared() const = 0;
  /// Takes, or confirms, this process's right to send to the printer; false while another
  /// process holds it. A local store answers true.
  virtual bool try_drive(const std::string& printer) = 0;
  /// Gives the right up (a spooler that stops), so a standby need not wait for the session to
  /// end. A local store has nothing to give up.
  virtual void let_go(const std::string& printer) = 0;

  virtual std::optional<StoredEntry> load(std::int64_t id) = 0;
  /// The printer's oldest pending entry.
  virtual std::optional<StoredEntry> pending_head(const std::string& printer) = 0;
  /// pending -> sending with one more attempt; false when it is no longer pending (or, on a
  /// shared store, this process does not hold the printer).
  virtual bool claim(const StoredEntry& head, std::int64_t now_ms) = 0;
  /// Ends this process's attempt; false when the entry is no longer this process's to end (a
  /// shared store's new holder took it back meanwhile).
  virtual bool record(std::int64_t id, const SpoolOutcome& outcome) = 0;
  virtual void mark_delivered(std::int64_t id, std::int64_t now_ms) = 0;
  /// An entry of this process's found sending after a database failure goes back to pending.
  virtual void put_back(std::int64_t id) = 0;
  /// Entries left sending by a process that is gone go back to pending: of one printer, or of
  /// all with std::nullopt (a local store at start). Returns how many.
  virtual int recover(const std::optional<std::string>& printer, std::int64_t now_ms) = 0;
  /// The active (pending or sending) entry of the same job on the same printer, or a new
  /// pending one; throws SpoolRefused when max_active entries are active already.
  virtual std::int64_t submit(const NewSpoolEntry& entry, std::size_t max_active) = 0;
  /// A pending entry ends canceled, a sending one is asked to stop; false when it was final.
  virtual bool cancel(std::int64_t id, std::int64_t now_ms) = 0;
  /// Newest first.
  virtual std::vector<SpoolEntry> list(const SpoolQuery& query) = 0;
  /// Pending and sending entries of a printer.
  virtual std::size_t active_count(const std::string& printer) = 0;
};

/// The spool's table in a SQLite file (created or migrated): the job store's database may hold
/// it beside its own tables.
std::unique_ptr<SpoolStore> open_sqlite_spool_store(const std::filesystem::path& database);

}  // namespace countershade::printer
