#include "server/jobs/sqlite_job_store.h"

#include <array>
#include <stdexcept>

#include "engine/base/sqlite_row.h"
#include "server/jobs/job_columns.h"
#include "server/jobs/state_events.h"

namespace countershade::server {
namespace {

using api::JobState;

constexpr std::array<std::string_view, 4> kMigrations = {
    "CREATE TABLE jobs ("
    " seq INTEGER PRIMARY KEY AUTOINCREMENT,"
    " id TEXT NOT NULL UNIQUE,"
    " state TEXT NOT NULL,"
    " filename TEXT NOT NULL,"
    " format TEXT NOT NULL,"
    " size_bytes INTEGER NOT NULL,"
    " vertex_count INTEGER,"
    " face_count INTEGER,"
    " sha256 TEXT NOT NULL,"
    " params TEXT NOT NULL,"
    " request_params TEXT NOT NULL,"
    " report TEXT,"
    " error_code TEXT,"
    " error_message TEXT,"
    " cancel_requested INTEGER NOT NULL DEFAULT 0,"
    " attempts INTEGER NOT NULL DEFAULT 0,"
    " created_at_ms INTEGER NOT NULL,"
    " started_at_ms INTEGER,"
    " finished_at_ms INTEGER,"
    " event_seq INTEGER NOT NULL DEFAULT 0);"
    "CREATE INDEX jobs_by_state ON jobs(state, seq);"
    "CREATE TABLE job_events ("
    " job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,"
    " seq INTEGER NOT NULL,"
    " state TEXT NOT NULL,"
    " error_code TEXT,"
    " error_message TEXT,"
    " at_ms INTEGER NOT NULL,"
    " PRIMARY KEY (job_id, seq)) WITHOUT ROWID;",
    // 2: auto-print. The printer a job's "print" param names, and the spool entry it became.
    "ALTER TABLE jobs ADD COLUMN print_printer TEXT;"
    "ALTER TABLE jobs ADD COLUMN print_entry_id INTEGER;",
    // 3: removal. A removed job leaves a tombstone, and its state events stayed (so job_events
    // lost its cascading reference to jobs: SQLite rebuilds a table to drop one; step 4).
    "CREATE TABLE job_tombstones ("
    " id TEXT PRIMARY KEY,"
    " state TEXT NOT NULL,"
    " reason TEXT NOT NULL,"
    " removed_at_ms INTEGER NOT NULL) WITHOUT ROWID;"
    "CREATE TABLE job_events_kept ("
    " job_id TEXT NOT NULL,"
    " seq INTEGER NOT NULL,"
    " state TEXT NOT NULL,"
    " error_code TEXT,"
    " error_message TEXT,"
    " at_ms INTEGER NOT NULL,"
    " PRIMARY KEY (job_id, seq)) WITHOUT ROWID;"
    "INSERT INTO job_events_kept SELECT job_id, seq, state, error_code, error_message, at_ms"
    " FROM job_events;"
    "DROP TABLE job_events;"
    "ALTER TABLE job_events_kept RENAME TO job_events;",
    // 4: a removal takes the job's events too (job_store.h); those of jobs removed before go.
    "DELETE FROM job_events WHERE NOT EXISTS (SELECT 1 FROM jobs WHERE jobs.id = job_id);"};

sqlite::Database open_database(const std::filesystem::path& file) {
  sqlite::Database db(file);
  apply_migrations(db, "jobs", kMigrations);
  return db;
}

api::Job job_from_row(const sqlite::Statement& row) {
  return job_from_columns(sqlite::StatementRow{row});
}

const StateEventTable kEvents{"job_events", "job_id"};

}  // namespace

SqliteJobStore::SqliteJobStore(const std::filesystem::path& file)
    : writer_(open_database(file)),
      reader_(file),
      find_(reader_.prepare("SELECT " + std::string(kJobColumns) + " FROM jobs WHERE id = ?1")) {}

api::JobEvent SqliteJobStore::insert(const api::Job& job, const nlohmann::json& request_params,
                                     const std::optional<std::string>& print_printer) {
  api::JobEvent event;
  event.id = 1;
  event.type = api::JobEventType::state;
  event.job_id = job.id;
  event.state = JobState::queued;
  event.at_ms = job.created_at_ms;
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  writer_
      .prepare(
          "INSERT INTO jobs (id, state, filename, format, size_bytes, vertex_count, face_count,"
          " sha256, params, request_params, created_at_ms, event_seq, print_printer)"
          " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, 1, ?12)")
      .bind(1, job.id)
      .bind(2, api::to_string(JobState::queued))
      .bind(3, job.filename)
      .bind(4, job.format)
      .bind(5, static_cast<std::int64_t>(job.size_bytes))
      .bind(6, job.vertex_count ? std::optional<std::int64_t>(*job.vertex_count) : std::nullopt)
      .bind(7, job.face_count ? std::optional<std::int64_t>(*job.face_count) : std::nullopt)
      .bind(8, job.sha256)
      .bind(9, job.params.dump())
      .bind(10, request_params.dump())
      .bind(11, job.created_at_ms)
      .bind(12, print_printer)
      .run();
  append_state_event(writer_, kEvents, event);
  transaction.commit();
  return event;
}

std::optional<api::JobEvent> SqliteJobStore::transition(const std::string& id,
                                                        std::initializer_list<JobState> from,
                                                        const Transition& change) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  const auto next = next_state_event(writer_, "jobs", id, from);
  if (!next) return std::nullopt;
  api::JobEvent event;
  event.id = *next;
  event.type = api::JobEventType::state;
  event.job_id = id;
  event.state = change.to;
  event.error = change.error;
  event.at_ms = now_ms();
  writer_
      .prepare(
          "UPDATE jobs SET state = ?2, event_seq = ?3,"
          " error_code = ?4, error_message = ?5,"
          " report = COALESCE(?6, report),"
          " attempts = attempts + ?7,"
          " started_at_ms = CASE WHEN ?7 = 1 THEN ?8 ELSE started_at_ms END,"
          " finished_at_ms = CASE WHEN ?9 = 1 THEN ?8 ELSE NULL END"
          " WHERE id = ?1")
      .bind(1, id)
      .bind(2, api::to_string(change.to))
      .bind(3, static_cast<std::int64_t>(event.id))
      .bind(4, change.error ? std::optional<std::string>(change.error->code) : std::nullopt)
      .bind(5, change.error ? std::optional<std::string>(change.error->message) : std::nullopt)
      .bind(6, change.report.is_null() ? std::nullopt : std::optional(change.report.dump()))
      .bind(7, change.start_attempt ? 1 : 0)
      .bind(8, event.at_ms)
      .bind(9, change.finish ? 1 : 0)
      .run();
  append_state_event(writer_, kEvents, event);
  transaction.commit();
  return event;
}

void SqliteJobStore::set_cancel_requested(const std::string& id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE jobs SET cancel_requested = 1 WHERE id = ?1").bind(1, id).run();
}

void SqliteJobStore::set_print_entry(const std::string& id, std::int64_t spool_entry_id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE jobs SET print_entry_id = ?2 WHERE id = ?1")
      .bind(1, id)
      .bind(2, spool_entry_id)
      .run();
}

std::vector<std::pair<std::string, std::string>> SqliteJobStore::unspooled_prints() {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT id, print_printer FROM jobs WHERE state = 'succeeded'"
      " AND print_printer IS NOT NULL AND print_entry_id IS NULL ORDER BY seq");
  std::vector<std::pair<std::string, std::string>> prints;
  while (query.step()) prints.emplace_back(query.column_text(0), query.column_text(1));
  return prints;
}

bool SqliteJobStore::print_unspooled(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT 1 FROM jobs WHERE id = ?1 AND state = 'succeeded'"
      " AND print_printer IS NOT NULL AND print_entry_id IS NULL");
  query.bind(1, id);
  return query.step();
}

std::optional<api::Job> SqliteJobStore::find(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  find_.reset();
  find_.bind(1, id);
  std::optional<api::Job> job;
  if (find_.step()) job = job_from_row(find_);
  find_.reset();
  return job;
}

api::JobListPage SqliteJobStore::list(std::optional<JobState> state,
                                      std::optional<std::string> after, int limit) {
  std::int64_t before_seq = INT64_MAX;
  if (after) {
    try {
      before_seq = std::stoll(*after);
    } catch (const std::exception&) {
      throw std::invalid_argument("cursor");
    }
  }
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT " + std::string(kJobColumns) +
                               " FROM jobs WHERE seq < ?1 AND (?2 IS NULL OR state = ?2)"
                               " ORDER BY seq DESC LIMIT ?3");
  query.bind(1, before_seq)
      .bind(2, state ? std::optional<std::string>(api::to_string(*state)) : std::nullopt)
      .bind(3, limit + 1);
  api::JobListPage page;
  std::int64_t last_seq = 0;
  while (query.step()) {
    if (static_cast<int>(page.jobs.size()) == limit) {
      page.next_cursor = std::to_string(last_seq);
      break;
    }
    page.jobs.push_back(job_from_row(query));
    last_seq = query.column_int64(17);
  }
  return page;
}

nlohmann::json SqliteJobStore::request_params(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT request_params FROM jobs WHERE id = ?1");
  query.bind(1, id);
  if (!query.step()) return nullptr;
  return nlohmann::json::parse(query.column_text_view(0));
}

std::vector<std::string> SqliteJobStore::ids_in_state(JobState state) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT id FROM jobs WHERE state = ?1 ORDER BY seq");
  query.bind(1, api::to_string(state));
  std::vector<std::string> ids;
  while (query.step()) ids.push_back(query.column_text(0));
  return ids;
}

std::vector<api::JobEvent> SqliteJobStore::events_after(const std::string& id,
                                                        std::uint64_t after) {
  std::lock_guard lock(read_mutex_);
  return state_events_after(reader_, kEvents, id, after);
}

std::vector<FinishedJob> SqliteJobStore::finished_jobs() {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT id, finished_at_ms,"
      " state = 'succeeded' AND print_printer IS NOT NULL AND print_entry_id IS NULL FROM jobs"
      " WHERE state IN ('succeeded', 'failed', 'canceled') ORDER BY finished_at_ms, seq");
  std::vector<FinishedJob> jobs;
  while (query.step()) {
    jobs.push_back({query.column_text(0), query.column_optional_int64(1).value_or(0),
                    query.column_int(2) != 0});
  }
  return jobs;
}

std::optional<Tombstone> SqliteJobStore::remove(const std::string& id, std::string_view reason) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto tombstone =
      remove_into_tombstone(writer_, "jobs", kEvents, "job_tombstones", id, reason, now_ms());
  if (tombstone) transaction.commit();
  return tombstone;
}

std::optional<Tombstone> SqliteJobStore::tombstone(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  return read_tombstone(reader_, "job_tombstones", id);
}

std::vector<std::pair<JobState, std::int64_t>> SqliteJobStore::count_by_state() {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT state, COUNT(*) FROM jobs GROUP BY state");
  std::vector<std::pair<JobState, std::int64_t>> counts;
  while (query.step()) {
    if (const auto state = api::job_state_from_string(query.column_text_view(0))) {
      counts.emplace_back(*state, query.column_int64(1));
    }
  }
  return counts;
}

}  // namespace countershade::server
