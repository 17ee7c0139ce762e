#include "server/jobs/pg_spool_store.h"

#include <unistd.h>

#include <array>
#include <random>

#include "printer/spool/spool_columns.h"
#include "server/storage/pg_connection.h"
#include "server/storage/pg_migrations.h"
#include "server/storage/pg_printer_locks.h"
#include "server/storage/pg_transaction.h"

namespace countershade::server {
namespace {

using printer::SpoolEntry;
using printer::SpoolState;
using printer::StoredEntry;

// The spool's table in PostgreSQL: SQLite's (printer/spool/sqlite_spool_store.cpp) with the
// node that claimed an entry (`sender`) for fencing.
constexpr std::array<std::string_view, 1> kMigrations = {
    "CREATE TABLE spool_entries ("
    " id BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,"
    " job_id TEXT NOT NULL,"
    " printer TEXT NOT NULL,"
    " print_file TEXT NOT NULL,"
    " ticket TEXT NOT NULL,"
    " state TEXT NOT NULL"
    "  CHECK (state IN ('pending','sending','completed','failed','canceled')),"
    " attempts INTEGER NOT NULL DEFAULT 0,"
    " last_error TEXT NOT NULL DEFAULT '',"
    " created_ms BIGINT NOT NULL,"
    " updated_ms BIGINT NOT NULL,"
    " started_ms BIGINT,"
    " finished_ms BIGINT,"
    " next_attempt_ms BIGINT,"
    " delivered_ms BIGINT,"
    " cancel_requested BOOLEAN NOT NULL DEFAULT false,"
    " sender TEXT);"
    "CREATE INDEX spool_entries_queue ON spool_entries (printer, state, id);"
    "CREATE INDEX spool_entries_job ON spool_entries (job_id);"};

// Serialises submits across nodes, so that one job's print on one printer is one entry ("cs"
// "sp" in ASCII; the migrations' lock is another key).
constexpr std::int64_t kSubmitLock = 0x6373'7370;

// The claiming session holds the printer's lock: the condition of claims and recoveries.
constexpr const char* kHoldsPrinter =
    " AND EXISTS (SELECT 1 FROM pg_locks WHERE locktype = 'advisory' AND granted"
    " AND pid = pg_backend_pid() AND classid = $3::int4::oid AND objid = $4::int4::oid"
    " AND objsubid = 2)";

StoredEntry read_row(const pg::Result& rows, int r) {
  return printer::spool_entry_from_columns(pg::ResultRow{rows, r});
}

std::string select_entries() {
  return "SELECT " + std::string(printer::kSpoolColumns);
}

std::optional<StoredEntry> first_row(const pg::Result& rows) {
  if (rows.rows() == 0) return std::nullopt;
  return read_row(rows, 0);
}

// This node's name on the entries it claims: host, process and a random part, so that a
// restarted process (a new spooler) never passes for the one that claimed before it.
std::string sender_name() {
  std::array<char, 256> host{};
  ::gethostname(host.data(), host.size() - 1);
  std::random_device random;
  return std::string(host.data()) + ":" + std::to_string(::getpid()) + ":" +
         std::to_string(random());
}

class PgSpoolStore final : public printer::SpoolStore {
 public:
  explicit PgSpoolStore(const std::string& url)
      : connection_(url), locks_(connection_), sender_(sender_name()) {
    pg::apply_migrations(connection_, "spool", kMigrations);
  }

  bool shared() const override { return true; }
  bool try_drive(const std::string& printer) override { return locks_.try_lock(printer); }
  void let_go(const std::string& printer) override { locks_.unlock(printer); }

  std::optional<StoredEntry> load(std::int64_t id) override {
    return first_row(
        connection_.exec(select_entries() + " FROM spool_entries WHERE id = $1", {id}));
  }

  std::optional<StoredEntry> pending_head(const std::string& printer) override {
    return first_row(connection_.exec(select_entries() +
                                          " FROM spool_entries WHERE printer = $1"
                                          " AND state = 'pending' ORDER BY id LIMIT 1",
                                      {printer}));
  }

  bool claim(const StoredEntry& head, std::int64_t now_ms) override {
    return connection_
               .exec(std::string("UPDATE spool_entries SET state = 'sending',"
                                 " attempts = attempts + 1, started_ms = COALESCE(started_ms, $2),"
                                 " updated_ms = $2, next_attempt_ms = NULL, sender = $5"
                                 " WHERE id = $1 AND state = 'pending'") +
                         kHoldsPrinter,
                     {head.entry.id, now_ms, pg::kPrinterLockClass,
                      pg::printer_lock_key(head.entry.printer), sender_})
               .affected_rows() == 1;
  }

  bool record(std::int64_t id, const printer::SpoolOutcome& outcome) override {
    const bool final = printer::is_final(outcome.state);
    return connection_
               .exec(
                   "UPDATE spool_entries SET state = $2, last_error = $3, updated_ms = $4,"
                   " finished_ms = $5, next_attempt_ms = $6, delivered_ms = NULL,"
                   " sender = NULL WHERE id = $1 AND state = 'sending' AND sender = $7",
                   {id, printer::state_name(outcome.state), outcome.message, outcome.now_ms,
                    final ? std::optional<std::int64_t>(outcome.now_ms) : std::nullopt,
                    outcome.next_attempt_ms, sender_})
               .affected_rows() == 1;
  }

  void mark_delivered(std::int64_t id, std::int64_t now_ms) override {
    connection_.exec("UPDATE spool_entries SET delivered_ms = $2 WHERE id = $1 AND sender = $3",
                     {id, now_ms, sender_});
  }

  void put_back(std::int64_t id) override {
    connection_.exec(
        "UPDATE spool_entries SET state = 'pending', sender = NULL"
        " WHERE id = $1 AND state = 'sending' AND sender = $2",
        {id, sender_});
  }

  int recover(const std::optional<std::string>& printer, std::int64_t now_ms) override {
    // Only a printer's holder recovers its entries; all printers at once is a local store's.
    if (!printer) return 0;
    return connection_
        .exec(std::string("UPDATE spool_entries SET state = 'pending', sender = NULL,"
                          " next_attempt_ms = NULL, updated_ms = $1,"
                          " last_error = 'interrupted while sending; resending'"
                          " WHERE state = 'sending' AND printer = $2") +
                  kHoldsPrinter,
              {now_ms, *printer, pg::kPrinterLockClass, pg::printer_lock_key(*printer)})
        .affected_rows();
  }

  std::int64_t submit(const printer::NewSpoolEntry& entry, std::size_t max_active) override {
    pg::Transaction transaction(connection_);
    connection_.exec("SELECT pg_advisory_xact_lock($1)", {kSubmitLock});
    const auto active = connection_.exec(
        entry.once ? "SELECT id FROM spool_entries WHERE job_id = $1 AND printer = $2"
                     " ORDER BY id DESC LIMIT 1"
                   : "SELECT id FROM spool_entries WHERE job_id = $1 AND printer = $2"
                     " AND state IN ('pending','sending') ORDER BY id LIMIT 1",
        {entry.job_id, entry.printer});
    if (active.rows() == 1) {
      transaction.commit();
      return active.int64(0, 0);
    }
    const auto count =
        connection_.exec("SELECT count(*) FROM spool_entries WHERE state IN ('pending','sending')");
    if (static_cast<std::size_t>(count.int64(0, 0)) >= max_active) {
      throw printer::SpoolRefused("the spool is full (" + std::to_string(max_active) +
                                  " entries waiting)");
    }
    const auto inserted = connection_.exec(
        "INSERT INTO spool_entries (job_id, printer, print_file, ticket, state, created_ms,"
        " updated_ms) VALUES ($1, $2, $3, $4, 'pending', $5, $5) RETURNING id",
        {entry.job_id, entry.printer, entry.print_file.string(), entry.ticket, entry.now_ms});
    transaction.commit();
    return inserted.int64(0, 0);
  }

  bool cancel(std::int64_t id, std::int64_t now_ms) override {
    // A pending entry ends here; a sending one is its sender's to end, which reads the request
    // when its attempt ends.
    return connection_
               .exec(
                   "UPDATE spool_entries SET cancel_requested = true, updated_ms = $2,"
                   " state = CASE WHEN state = 'pending' THEN 'canceled' ELSE state END,"
                   " finished_ms = CASE WHEN state = 'pending' THEN $2 ELSE finished_ms END,"
                   " next_attempt_ms = CASE WHEN state = 'pending' THEN NULL"
                   " ELSE next_attempt_ms END"
                   " WHERE id = $1 AND state IN ('pending','sending')",
                   {id, now_ms})
               .affected_rows() == 1;
  }

  std::vector<SpoolEntry> list(const printer::SpoolQuery& query) override {
    const auto state = query.state ? std::optional<std::string>(state_name(*query.state))
                                   : std::optional<std::string>();
    const auto rows = connection_.exec(
        select_entries() +
            " FROM spool_entries WHERE ($1::text IS NULL OR printer = $1)"
            " AND ($2::text IS NULL OR job_id = $2) AND ($4::text IS NULL OR state = $4)"
            " ORDER BY id DESC LIMIT $3",
        {query.printer, query.job_id, static_cast<std::int64_t>(query.limit), state});
    std::vector<SpoolEntry> entries;
    entries.reserve(static_cast<std::size_t>(rows.rows()));
    for (int r = 0; r < rows.rows(); ++r) entries.push_back(read_row(rows, r).entry);
    return entries;
  }

  std::size_t active_count(const std::string& printer) override {
    return static_cast<std::size_t>(
        connection_
            .exec("SELECT count(*) FROM spool_entries WHERE printer = $1"
                  " AND state IN ('pending','sending')",
                  {printer})
            .int64(0, 0));
  }

 private:
  pg::Connection connection_;
  pg::PrinterLocks locks_;
  std::string sender_;
};

}  // namespace

std::unique_ptr<printer::SpoolStore> open_pg_spool_store(const std::string& url) {
  return std::make_unique<PgSpoolStore>(url);
}

}  // namespace countershade::server
