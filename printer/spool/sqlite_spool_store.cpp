// The spool's entries in one process's SQLite file: the statements the spooler ran inline
// before the store had two kinds (spool_store.h), unchanged.
#include "engine/base/sqlite_database.h"
#include "engine/base/sqlite_row.h"
#include "printer/spool/spool_columns.h"
#include "printer/spool/spool_store.h"

namespace countershade::printer {
namespace {

// Version 1 of the spooler's own table; the job store keeps its tables beside it.
constexpr std::string_view kSchema[] = {
    "CREATE TABLE spool_entries ("
    " id INTEGER PRIMARY KEY AUTOINCREMENT,"
    " job_id TEXT NOT NULL,"
    " printer TEXT NOT NULL,"
    " print_file TEXT NOT NULL,"
    " ticket TEXT NOT NULL,"
    " state TEXT NOT NULL"
    "  CHECK (state IN ('pending','sending','completed','failed','canceled')),"
    " attempts INTEGER NOT NULL DEFAULT 0,"
    " last_error TEXT NOT NULL DEFAULT '',"
    " created_ms INTEGER NOT NULL,"
    " updated_ms INTEGER NOT NULL,"
    " started_ms INTEGER,"
    " finished_ms INTEGER,"
    " next_attempt_ms INTEGER,"
    " delivered_ms INTEGER,"
    " cancel_requested INTEGER NOT NULL DEFAULT 0);"
    "CREATE INDEX spool_entries_queue ON spool_entries (printer, state, id);"
    "CREATE INDEX spool_entries_job ON spool_entries (job_id);"};

StoredEntry read_row(const sqlite::Statement& q) {
  return spool_entry_from_columns(sqlite::StatementRow{q});
}

std::string select_entries() {
  return "SELECT " + std::string(kSpoolColumns);
}

class SqliteSpoolStore final : public SpoolStore {
 public:
  explicit SqliteSpoolStore(const std::filesystem::path& database) : db_(database) {
    sqlite::apply_migrations(db_, "printer_spool", kSchema);
  }

  bool shared() const override { return false; }
  bool try_drive(const std::string&) override { return true; }
  void let_go(const std::string&) override {}

  std::optional<StoredEntry> load(std::int64_t id) override {
    auto q = db_.prepare(select_entries() + " FROM spool_entries WHERE id = ?1");
    q.bind(1, id);
    if (!q.step()) return std::nullopt;
    return read_row(q);
  }

  std::optional<StoredEntry> pending_head(const std::string& printer) override {
    auto query = db_.prepare(select_entries() +
                             " FROM spool_entries WHERE printer = ?1 AND state = 'pending'"
                             " ORDER BY id LIMIT 1");
    query.bind(1, printer);
    if (!query.step()) return std::nullopt;
    return read_row(query);
  }

  bool claim(const StoredEntry& head, std::int64_t now_ms) override {
    sqlite::Transaction tx(db_);
    const int claimed =
        db_.prepare(
               "UPDATE spool_entries SET state = 'sending', attempts = attempts + 1,"
               " started_ms = COALESCE(started_ms, ?2), updated_ms = ?2, next_attempt_ms = NULL"
               " WHERE id = ?1 AND state = 'pending'")
            .bind_all(head.entry.id, now_ms)
            .run();
    tx.commit();
    return claimed != 0;
  }

  bool record(std::int64_t id, const SpoolOutcome& outcome) override {
    const bool final = is_final(outcome.state);
    // An attempt with a recorded outcome has dealt with its own hand-over (a withdrawn
    // hot-folder file is gone again), so only an attempt cut short by a crash leaves
    // delivered_ms behind.
    sqlite::Transaction tx(db_);
    db_.prepare(
           "UPDATE spool_entries SET state = ?2, last_error = ?3, updated_ms = ?4,"
           " finished_ms = ?5, next_attempt_ms = ?6, delivered_ms = NULL WHERE id = ?1")
        .bind_all(id, state_name(outcome.state), outcome.message, outcome.now_ms,
                  final ? std::optional<std::int64_t>(outcome.now_ms) : std::nullopt,
                  outcome.next_attempt_ms)
        .run();
    tx.commit();
    return true;
  }

  void mark_delivered(std::int64_t id, std::int64_t now_ms) override {
    db_.prepare("UPDATE spool_entries SET delivered_ms = ?2 WHERE id = ?1")
        .bind_all(id, now_ms)
        .run();
  }

  void put_back(std::int64_t id) override {
    db_.prepare("UPDATE spool_entries SET state = 'pending' WHERE id = ?1 AND state = 'sending'")
        .bind(1, id)
        .run();
  }

  int recover(const std::optional<std::string>& printer, std::int64_t now_ms) override {
    sqlite::Transaction tx(db_);
    const int count = db_.prepare(
                             "UPDATE spool_entries SET state = 'pending', next_attempt_ms = NULL,"
                             " updated_ms = ?1, last_error = 'interrupted while sending; resending'"
                             " WHERE state = 'sending' AND (?2 IS NULL OR printer = ?2)")
                          .bind_all(now_ms, printer)
                          .run();
    tx.commit();
    return count;
  }

  std::int64_t submit(const NewSpoolEntry& entry, std::size_t max_active) override {
    sqlite::Transaction tx(db_);
    auto active = db_.prepare(entry.once ? "SELECT id FROM spool_entries WHERE job_id = ?1 AND"
                                           " printer = ?2 ORDER BY id DESC LIMIT 1"
                                         : "SELECT id FROM spool_entries WHERE job_id = ?1 AND"
                                           " printer = ?2 AND state IN ('pending','sending')"
                                           " ORDER BY id LIMIT 1");
    active.bind_all(entry.job_id, entry.printer);
    if (active.step()) {
      const std::int64_t id = active.column_int64(0);
      active.reset();
      tx.commit();
      return id;
    }
    auto count =
        db_.prepare("SELECT count(*) FROM spool_entries WHERE state IN ('pending','sending')");
    count.step();
    if (static_cast<std::size_t>(count.column_int64(0)) >= max_active) {
      throw SpoolRefused("the spool is full (" + std::to_string(max_active) + " entries waiting)");
    }
    count.reset();
    db_.prepare(
           "INSERT INTO spool_entries (job_id, printer, print_file, ticket, state, created_ms,"
           " updated_ms) VALUES (?1, ?2, ?3, ?4, 'pending', ?5, ?5)")
        .bind_all(entry.job_id, entry.printer, entry.print_file.string(), entry.ticket,
                  entry.now_ms)
        .run();
    const std::int64_t id = db_.last_insert_rowid();
    tx.commit();
    return id;
  }

  bool cancel(std::int64_t id, std::int64_t now_ms) override {
    const auto row = load(id);
    if (!row || is_final(row->entry.state)) return false;
    sqlite::Transaction tx(db_);
    if (row->entry.state == SpoolState::pending) {
      db_.prepare(
             "UPDATE spool_entries SET state = 'canceled', cancel_requested = 1, updated_ms = ?2,"
             " finished_ms = ?2, next_attempt_ms = NULL WHERE id = ?1")
          .bind_all(id, now_ms)
          .run();
    } else {
      db_.prepare("UPDATE spool_entries SET cancel_requested = 1, updated_ms = ?2 WHERE id = ?1")
          .bind_all(id, now_ms)
          .run();
    }
    tx.commit();
    return true;
  }

  std::vector<SpoolEntry> list(const SpoolQuery& query) override {
    auto q = db_.prepare(select_entries() +
                         " FROM spool_entries WHERE (?1 IS NULL OR printer = ?1)"
                         " AND (?2 IS NULL OR job_id = ?2) AND (?4 IS NULL OR state = ?4)"
                         " ORDER BY id DESC LIMIT ?3");
    const auto state_text = query.state ? std::optional<std::string>(state_name(*query.state))
                                        : std::optional<std::string>();
    q.bind_all(query.printer, query.job_id, static_cast<std::int64_t>(query.limit), state_text);
    std::vector<SpoolEntry> entries;
    while (q.step()) entries.push_back(read_row(q).entry);
    return entries;
  }

  std::size_t active_count(const std::string& printer) override {
    auto q = db_.prepare(
        "SELECT count(*) FROM spool_entries WHERE printer = ?1 AND state IN ('pending','sending')");
    q.bind(1, printer);
    return q.step() ? static_cast<std::size_t>(q.column_int64(0)) : 0;
  }

 private:
  sqlite::Database db_;
};

}  // namespace

std::unique_ptr<SpoolStore> open_sqlite_spool_store(const std::filesystem::path& database) {
  return std::make_unique<SqliteSpoolStore>(database);
}

}  // namespace countershade::printer
