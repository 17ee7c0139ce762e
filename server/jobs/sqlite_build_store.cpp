#include "server/jobs/sqlite_build_store.h"

#include <array>

#include "server/jobs/build_columns.h"
#include "server/jobs/job_store.h"
#include "server/jobs/state_events.h"

namespace countershade::server {
namespace {

using api::JobState;

constexpr std::array<std::string_view, 3> kMigrations = {
    "CREATE TABLE builds ("
    " seq INTEGER PRIMARY KEY AUTOINCREMENT,"
    " id TEXT NOT NULL UNIQUE,"
    " state TEXT NOT NULL,"
    " jobs TEXT NOT NULL,"  // JSON array of job ids, as requested
    " printer TEXT,"
    " gap_mm REAL NOT NULL,"
    " rotate TEXT NOT NULL,"
    " report TEXT,"
    " left_over_jobs TEXT,"  // JSON array, with the report
    " builds_needed INTEGER,"
    " error_code TEXT,"
    " error_message TEXT,"
    " cancel_requested INTEGER NOT NULL DEFAULT 0,"
    " attempts INTEGER NOT NULL DEFAULT 0,"
    " created_at_ms INTEGER NOT NULL,"
    " started_at_ms INTEGER,"
    " finished_at_ms INTEGER,"
    " event_seq INTEGER NOT NULL DEFAULT 0,"
    " print_entry_id INTEGER);"
    "CREATE INDEX builds_by_state ON builds(state, seq);"
    "CREATE TABLE build_events ("
    " build_id TEXT NOT NULL,"
    " seq INTEGER NOT NULL,"
    " state TEXT NOT NULL,"
    " error_code TEXT,"
    " error_message TEXT,"
    " at_ms INTEGER NOT NULL,"
    " PRIMARY KEY (build_id, seq)) WITHOUT ROWID;",
    // 2: a removed build leaves a tombstone, so that its address answers 410 Gone (as a
    // removed job's does) rather than 404, and a client can tell "removed" from "mistyped".
    "CREATE TABLE build_tombstones ("
    " id TEXT PRIMARY KEY,"
    " state TEXT NOT NULL,"
    " reason TEXT NOT NULL,"
    " removed_at_ms INTEGER NOT NULL) WITHOUT ROWID;",
    // 3: auto-batching (issue 14). A job's print waiting for its printer's batch, and the
    // builds batches became; a batch build is settled once spooled (or failed), so that a
    // restart spools each exactly once.
    "CREATE TABLE batch_waits ("
    " job_id TEXT PRIMARY KEY,"
    " printer TEXT NOT NULL,"
    " waiting_since_ms INTEGER NOT NULL,"
    " build_id TEXT) WITHOUT ROWID;"  // NULL while it waits
    "CREATE TABLE batch_builds ("
    " build_id TEXT PRIMARY KEY,"
    " printer TEXT NOT NULL,"
    " settled INTEGER NOT NULL DEFAULT 0) WITHOUT ROWID;"};

sqlite::Database open_database(const std::filesystem::path& file) {
  sqlite::Database db(file);
  apply_migrations(db, "builds", kMigrations);
  return db;
}

/// The statement's current row, as build_from_columns reads it.
struct SqliteBuildRow {
  const sqlite::Statement& row;
  std::string text(int c) const { return row.column_text(c); }
  std::string_view text_view(int c) const { return row.column_text_view(c); }
  std::int64_t int64(int c) const { return row.column_int64(c); }
  std::optional<std::int64_t> optional_int64(int c) const { return row.column_optional_int64(c); }
  double real(int c) const { return row.column_double(c); }
  bool is_null(int c) const { return row.is_null(c); }
  bool boolean(int c) const { return row.column_int(c) != 0; }
};

api::Build build_from_row(const sqlite::Statement& row) {
  return build_from_columns(SqliteBuildRow{row});
}

const StateEventTable kEvents{"build_events", "build_id"};

api::JobEvent insert_build(sqlite::Database& db, const api::Build& build) {
  api::JobEvent event;
  event.id = 1;
  event.job_id = build.id;
  event.state = JobState::queued;
  event.at_ms = build.created_at_ms;
  db.prepare(
        "INSERT INTO builds (id, state, jobs, printer, gap_mm, rotate, created_at_ms,"
        " event_seq) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 1)")
      .bind(1, build.id)
      .bind(2, api::to_string(JobState::queued))
      .bind(3, nlohmann::json(build.request.jobs).dump())
      .bind(4, build.request.printer)
      .bind(5, build.request.gap_mm)
      .bind(6, api::to_string(build.request.rotate))
      .bind(7, build.created_at_ms)
      .run();
  append_state_event(db, kEvents, event);
  return event;
}

BatchWait wait_from_row(const sqlite::Statement& row) {
  BatchWait wait;
  wait.job_id = row.column_text(0);
  wait.printer = row.column_text(1);
  wait.waiting_since_ms = row.column_int64(2);
  if (!row.is_null(3)) wait.build_id = row.column_text(3);
  return wait;
}

}  // namespace

SqliteBuildStore::SqliteBuildStore(const std::filesystem::path& file)
    : writer_(open_database(file)), reader_(file) {}

api::JobEvent SqliteBuildStore::insert(const api::Build& build) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto event = insert_build(writer_, build);
  transaction.commit();
  return event;
}

BatchWait SqliteBuildStore::add_batch_wait(const std::string& job_id, const std::string& printer,
                                           std::int64_t now_ms, bool renew) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto query = writer_.prepare(
      "SELECT job_id, printer, waiting_since_ms, build_id FROM batch_waits WHERE job_id = ?1");
  query.bind(1, job_id);
  if (query.step()) {
    auto existing = wait_from_row(query);
    // Still waiting, or in a batch not yet spooled: asked again, it is the same print.
    if (!renew || !existing.build_id || !batch_settled_locked(*existing.build_id)) return existing;
  }
  query.reset();
  writer_
      .prepare(
          "INSERT INTO batch_waits (job_id, printer, waiting_since_ms, build_id)"
          " VALUES (?1, ?2, ?3, NULL) ON CONFLICT (job_id) DO UPDATE SET printer = ?2,"
          " waiting_since_ms = ?3, build_id = NULL")
      .bind(1, job_id)
      .bind(2, printer)
      .bind(3, now_ms)
      .run();
  transaction.commit();
  return {job_id, printer, now_ms, std::nullopt};
}

bool SqliteBuildStore::batch_settled_locked(const std::string& build_id) {
  auto query = writer_.prepare("SELECT settled FROM batch_builds WHERE build_id = ?1");
  query.bind(1, build_id);
  return !query.step() || query.column_int(0) != 0;
}

void SqliteBuildStore::drop_batch_wait(const std::string& job_id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("DELETE FROM batch_waits WHERE job_id = ?1 AND build_id IS NULL")
      .bind(1, job_id)
      .run();
}

std::optional<BatchWait> SqliteBuildStore::batch_wait(const std::string& job_id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT job_id, printer, waiting_since_ms, build_id FROM batch_waits WHERE job_id = ?1");
  query.bind(1, job_id);
  if (!query.step()) return std::nullopt;
  return wait_from_row(query);
}

bool SqliteBuildStore::batch_holds(const std::string& job_id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT 1 FROM batch_waits w LEFT JOIN batch_builds b ON b.build_id = w.build_id"
      " WHERE w.job_id = ?1 AND (w.build_id IS NULL OR b.settled = 0)");
  query.bind(1, job_id);
  return query.step();
}

std::vector<BatchWait> SqliteBuildStore::waiting_prints() {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT job_id, printer, waiting_since_ms, build_id FROM batch_waits"
      " WHERE build_id IS NULL ORDER BY waiting_since_ms, job_id");
  std::vector<BatchWait> waits;
  while (query.step()) waits.push_back(wait_from_row(query));
  return waits;
}

std::optional<api::JobEvent> SqliteBuildStore::insert_batch(
    api::Build& build, const std::string& printer, const std::optional<std::string>& from_build) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  // One writer: what this transaction reads of the waits nobody changes before its commit.
  std::vector<std::string> members;
  for (const auto& job_id : build.request.jobs) {
    auto query = writer_.prepare("SELECT build_id FROM batch_waits WHERE job_id = ?1");
    query.bind(1, job_id);
    if (!query.step()) continue;
    const auto current =
        query.is_null(0) ? std::nullopt : std::optional<std::string>(query.column_text(0));
    if (current == from_build) members.push_back(job_id);
  }
  if (members.empty()) return std::nullopt;
  build.request.jobs = std::move(members);
  auto event = insert_build(writer_, build);
  writer_.prepare("INSERT INTO batch_builds (build_id, printer) VALUES (?1, ?2)")
      .bind(1, build.id)
      .bind(2, printer)
      .run();
  for (const auto& job_id : build.request.jobs) {
    writer_.prepare("UPDATE batch_waits SET build_id = ?2 WHERE job_id = ?1")
        .bind(1, job_id)
        .bind(2, build.id)
        .run();
  }
  transaction.commit();
  return event;
}

std::vector<std::pair<std::string, std::string>> SqliteBuildStore::unsettled_batches() {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT b.build_id, b.printer FROM batch_builds b JOIN builds ON builds.id = b.build_id"
      " WHERE b.settled = 0 ORDER BY builds.seq");
  std::vector<std::pair<std::string, std::string>> batches;
  while (query.step()) batches.emplace_back(query.column_text(0), query.column_text(1));
  return batches;
}

std::vector<std::string> SqliteBuildStore::batch_members(const std::string& build_id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT job_id FROM batch_waits WHERE build_id = ?1");
  query.bind(1, build_id);
  std::vector<std::string> jobs;
  while (query.step()) jobs.push_back(query.column_text(0));
  return jobs;
}

void SqliteBuildStore::settle_batch(const std::string& build_id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE batch_builds SET settled = 1 WHERE build_id = ?1")
      .bind(1, build_id)
      .run();
}

std::optional<api::JobEvent> SqliteBuildStore::transition(const std::string& id,
                                                          std::initializer_list<JobState> from,
                                                          const BuildTransition& change) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto event = apply_transition(id, from, change);
  if (event) transaction.commit();
  return event;
}

std::optional<BuildStart> SqliteBuildStore::start(const std::string& id) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto event =
      apply_transition(id, {JobState::queued}, {.to = JobState::running, .start_attempt = true});
  if (!event) return std::nullopt;
  const auto attempt = running_attempt_locked(id);
  transaction.commit();
  return BuildStart{std::move(*event), attempt.value_or(0)};
}

std::optional<api::JobEvent> SqliteBuildStore::end_attempt(
    const std::string& id, std::int64_t attempt, const BuildTransition& change,
    const std::function<void()>& while_locked) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  if (running_attempt_locked(id) != attempt) return std::nullopt;
  if (while_locked) while_locked();
  auto event = apply_transition(id, {JobState::running}, change);
  if (event) transaction.commit();
  return event;
}

bool SqliteBuildStore::holds_run(const std::string& id, std::int64_t attempt) {
  std::lock_guard lock(write_mutex_);
  return running_attempt_locked(id) == attempt;
}

std::optional<std::int64_t> SqliteBuildStore::running_attempt_locked(const std::string& id) {
  auto query = writer_.prepare("SELECT attempts FROM builds WHERE id = ?1 AND state = 'running'");
  query.bind(1, id);
  if (!query.step()) return std::nullopt;
  return query.column_int64(0);
}

std::optional<api::JobEvent> SqliteBuildStore::apply_transition(
    const std::string& id, std::initializer_list<JobState> from, const BuildTransition& change) {
  const auto next = next_state_event(writer_, "builds", id, from);
  if (!next) return std::nullopt;
  api::JobEvent event;
  event.id = *next;
  event.job_id = id;
  event.state = change.to;
  event.error = change.error;
  event.at_ms = now_ms();

  const bool planned = !change.report.is_null();
  writer_
      .prepare(
          "UPDATE builds SET state = ?2, event_seq = ?3, error_code = ?4, error_message = ?5,"
          " report = CASE WHEN ?10 = 1 THEN ?6 ELSE report END,"
          " left_over_jobs = CASE WHEN ?10 = 1 THEN ?11 ELSE left_over_jobs END,"
          " builds_needed = CASE WHEN ?10 = 1 THEN ?12 ELSE builds_needed END,"
          " attempts = attempts + ?7,"
          " started_at_ms = CASE WHEN ?7 = 1 THEN ?8 ELSE started_at_ms END,"
          " finished_at_ms = CASE WHEN ?9 = 1 THEN ?8 ELSE NULL END"
          " WHERE id = ?1")
      .bind(1, id)
      .bind(2, api::to_string(change.to))
      .bind(3, static_cast<std::int64_t>(event.id))
      .bind(4, change.error ? std::optional<std::string>(change.error->code) : std::nullopt)
      .bind(5, change.error ? std::optional<std::string>(change.error->message) : std::nullopt)
      .bind(6, change.report.dump())
      .bind(7, change.start_attempt ? 1 : 0)
      .bind(8, event.at_ms)
      .bind(9, change.finish ? 1 : 0)
      .bind(10, planned ? 1 : 0)
      .bind(11, nlohmann::json(change.left_over_jobs).dump())
      .bind(12, change.builds_needed)
      .run();
  append_state_event(writer_, kEvents, event);
  return event;
}

void SqliteBuildStore::set_cancel_requested(const std::string& id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE builds SET cancel_requested = 1 WHERE id = ?1").bind(1, id).run();
}

std::vector<std::string> SqliteBuildStore::abandoned_running() {
  return ids_in_state(JobState::running);
}

void SqliteBuildStore::set_print_entry(const std::string& id, std::int64_t spool_entry_id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE builds SET print_entry_id = ?2 WHERE id = ?1")
      .bind(1, id)
      .bind(2, spool_entry_id)
      .run();
}

std::optional<api::Build> SqliteBuildStore::find(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  auto query =
      reader_.prepare("SELECT " + std::string(kBuildColumns) + " FROM builds WHERE id = ?1");
  query.bind(1, id);
  if (!query.step()) return std::nullopt;
  return build_from_row(query);
}

std::vector<api::Build> SqliteBuildStore::list(int limit) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT " + std::string(kBuildColumns) +
                               " FROM builds ORDER BY seq DESC LIMIT ?1");
  query.bind(1, limit);
  std::vector<api::Build> builds;
  while (query.step()) builds.push_back(build_from_row(query));
  return builds;
}

std::vector<std::string> SqliteBuildStore::ids_in_state(JobState state) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT id FROM builds WHERE state = ?1 ORDER BY seq");
  query.bind(1, api::to_string(state));
  std::vector<std::string> ids;
  while (query.step()) ids.push_back(query.column_text(0));
  return ids;
}

std::vector<api::JobEvent> SqliteBuildStore::events_after(const std::string& id,
                                                          std::uint64_t after) {
  std::lock_guard lock(read_mutex_);
  return state_events_after(reader_, kEvents, id, after);
}

std::optional<Tombstone> SqliteBuildStore::remove(const std::string& id, std::string_view reason) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto tombstone =
      remove_into_tombstone(writer_, "builds", kEvents, "build_tombstones", id, reason, now_ms());
  if (tombstone) transaction.commit();
  return tombstone;
}

std::optional<Tombstone> SqliteBuildStore::tombstone(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  return read_tombstone(reader_, "build_tombstones", id);
}

}  // namespace countershade::server
