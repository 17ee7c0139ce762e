#include "server/jobs/build_store.h"

#include <array>

#include "server/jobs/job_store.h"
#include "server/jobs/state_events.h"

namespace countershade::server {
namespace {

using api::JobState;

constexpr std::string_view kBuildColumns =
    "id, state, jobs, printer, gap_mm, rotate, report, left_over_jobs, builds_needed,"
    " error_code, error_message, cancel_requested, attempts, created_at_ms, started_at_ms,"
    " finished_at_ms";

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

api::Build build_from_row(const sqlite::Statement& row) {
  api::Build build;
  build.id = row.column_text(0);
  build.state = api::job_state_from_string(row.column_text_view(1)).value_or(JobState::failed);
  build.request.jobs =
      nlohmann::json::parse(row.column_text_view(2)).get<std::vector<std::string>>();
  if (!row.is_null(3)) build.request.printer = row.column_text(3);
  build.request.gap_mm = row.column_double(4);
  build.request.rotate =
      api::build_rotation_from_string(row.column_text_view(5)).value_or(api::BuildRotation::none);
  if (!row.is_null(6)) build.report = nlohmann::json::parse(row.column_text_view(6));
  if (!row.is_null(7)) {
    build.left_over_jobs =
        nlohmann::json::parse(row.column_text_view(7)).get<std::vector<std::string>>();
  }
  if (!row.is_null(8)) build.builds_needed = row.column_int(8);
  if (!row.is_null(9)) build.error = api::JobError{row.column_text(9), row.column_text(10)};
  build.cancel_requested = row.column_int(11) != 0;
  build.attempts = row.column_int(12);
  build.created_at_ms = row.column_int64(13);
  build.started_at_ms = row.column_optional_int64(14);
  build.finished_at_ms = row.column_optional_int64(15);
  return build;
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

BuildStore::BuildStore(const std::filesystem::path& file)
    : writer_(open_database(file)), reader_(file) {}

api::JobEvent BuildStore::insert(const api::Build& build) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto event = insert_build(writer_, build);
  transaction.commit();
  return event;
}

BatchWait BuildStore::add_batch_wait(const std::string& job_id, const std::string& printer,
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

bool BuildStore::batch_settled_locked(const std::string& build_id) {
  auto query = writer_.prepare("SELECT settled FROM batch_builds WHERE build_id = ?1");
  query.bind(1, build_id);
  return !query.step() || query.column_int(0) != 0;
}

void BuildStore::drop_batch_wait(const std::string& job_id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("DELETE FROM batch_waits WHERE job_id = ?1 AND build_id IS NULL")
      .bind(1, job_id)
      .run();
}

std::optional<BatchWait> BuildStore::batch_wait(const std::string& job_id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT job_id, printer, waiting_since_ms, build_id FROM batch_waits WHERE job_id = ?1");
  query.bind(1, job_id);
  if (!query.step()) return std::nullopt;
  return wait_from_row(query);
}

bool BuildStore::batch_holds(const std::string& job_id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT 1 FROM batch_waits w LEFT JOIN batch_builds b ON b.build_id = w.build_id"
      " WHERE w.job_id = ?1 AND (w.build_id IS NULL OR b.settled = 0)");
  query.bind(1, job_id);
  return query.step();
}

std::vector<BatchWait> BuildStore::waiting_prints() {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT job_id, printer, waiting_since_ms, build_id FROM batch_waits"
      " WHERE build_id IS NULL ORDER BY waiting_since_ms, job_id");
  std::vector<BatchWait> waits;
  while (query.step()) waits.push_back(wait_from_row(query));
  return waits;
}

api::JobEvent BuildStore::insert_batch(const api::Build& build, const std::string& printer) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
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

std::vector<std::pair<std::string, std::string>> BuildStore::unsettled_batches() {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare(
      "SELECT b.build_id, b.printer FROM batch_builds b JOIN builds ON builds.id = b.build_id"
      " WHERE b.settled = 0 ORDER BY builds.seq");
  std::vector<std::pair<std::string, std::string>> batches;
  while (query.step()) batches.emplace_back(query.column_text(0), query.column_text(1));
  return batches;
}

std::vector<std::string> BuildStore::batch_members(const std::string& build_id) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT job_id FROM batch_waits WHERE build_id = ?1");
  query.bind(1, build_id);
  std::vector<std::string> jobs;
  while (query.step()) jobs.push_back(query.column_text(0));
  return jobs;
}

void BuildStore::settle_batch(const std::string& build_id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE batch_builds SET settled = 1 WHERE build_id = ?1")
      .bind(1, build_id)
      .run();
}

std::optional<api::JobEvent> BuildStore::transition(const std::string& id,
                                                    std::initializer_list<JobState> from,
                                                    const BuildTransition& change) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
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
  transaction.commit();
  return event;
}

void BuildStore::set_cancel_requested(const std::string& id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE builds SET cancel_requested = 1 WHERE id = ?1").bind(1, id).run();
}

void BuildStore::set_print_entry(const std::string& id, std::int64_t spool_entry_id) {
  std::lock_guard lock(write_mutex_);
  writer_.prepare("UPDATE builds SET print_entry_id = ?2 WHERE id = ?1")
      .bind(1, id)
      .bind(2, spool_entry_id)
      .run();
}

std::optional<api::Build> BuildStore::find(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  auto query =
      reader_.prepare("SELECT " + std::string(kBuildColumns) + " FROM builds WHERE id = ?1");
  query.bind(1, id);
  if (!query.step()) return std::nullopt;
  return build_from_row(query);
}

std::vector<api::Build> BuildStore::list(int limit) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT " + std::string(kBuildColumns) +
                               " FROM builds ORDER BY seq DESC LIMIT ?1");
  query.bind(1, limit);
  std::vector<api::Build> builds;
  while (query.step()) builds.push_back(build_from_row(query));
  return builds;
}

std::vector<std::string> BuildStore::ids_in_state(JobState state) {
  std::lock_guard lock(read_mutex_);
  auto query = reader_.prepare("SELECT id FROM builds WHERE state = ?1 ORDER BY seq");
  query.bind(1, api::to_string(state));
  std::vector<std::string> ids;
  while (query.step()) ids.push_back(query.column_text(0));
  return ids;
}

std::vector<api::JobEvent> BuildStore::events_after(const std::string& id, std::uint64_t after) {
  std::lock_guard lock(read_mutex_);
  return state_events_after(reader_, kEvents, id, after);
}

std::optional<Tombstone> BuildStore::remove(const std::string& id, std::string_view reason) {
  std::lock_guard lock(write_mutex_);
  sqlite::Transaction transaction(writer_);
  auto query = writer_.prepare("SELECT state FROM builds WHERE id = ?1");
  query.bind(1, id);
  if (!query.step()) return std::nullopt;
  const auto state = api::job_state_from_string(query.column_text_view(0));
  query.reset();
  if (!state || !api::is_terminal(*state)) return std::nullopt;
  const Tombstone tombstone{*state, std::string(reason), now_ms()};
  write_tombstone(writer_, "build_tombstones", id, tombstone);
  writer_.prepare("DELETE FROM build_events WHERE build_id = ?1").bind(1, id).run();
  writer_.prepare("DELETE FROM builds WHERE id = ?1").bind(1, id).run();
  transaction.commit();
  return tombstone;
}

std::optional<Tombstone> BuildStore::tombstone(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  return read_tombstone(reader_, "build_tombstones", id);
}

}  // namespace countershade::server
