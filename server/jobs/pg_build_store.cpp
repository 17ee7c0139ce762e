#include "server/jobs/pg_build_store.h"

#include <algorithm>
#include <array>

#include "server/jobs/build_columns.h"
#include "server/jobs/job_store.h"
#include "server/jobs/pg_state_rows.h"
#include "server/storage/pg_array.h"
#include "server/storage/pg_migrations.h"
#include "server/storage/pg_printer_locks.h"
#include "server/storage/pg_transaction.h"

namespace countershade::server {
namespace {

using api::JobState;

// The SQLite build store's schema after its three steps, in one (as the job store's), and the
// NOTIFY of its events.
constexpr std::array<std::string_view, 1> kMigrations = {
    "CREATE TABLE builds ("
    " seq BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,"
    " id TEXT NOT NULL UNIQUE,"
    " state TEXT NOT NULL,"
    " jobs TEXT NOT NULL,"  // JSON array of job ids, as requested
    " printer TEXT,"
    " gap_mm DOUBLE PRECISION NOT NULL,"
    " rotate TEXT NOT NULL,"
    " report TEXT,"
    " left_over_jobs TEXT,"  // JSON array, with the report
    " builds_needed INTEGER,"
    " error_code TEXT,"
    " error_message TEXT,"
    " cancel_requested BOOLEAN NOT NULL DEFAULT false,"
    " attempts INTEGER NOT NULL DEFAULT 0,"
    " created_at_ms BIGINT NOT NULL,"
    " started_at_ms BIGINT,"
    " finished_at_ms BIGINT,"
    " event_seq BIGINT NOT NULL DEFAULT 0,"
    " print_entry_id BIGINT);"
    "CREATE INDEX builds_by_state ON builds (state, seq);"
    "CREATE TABLE build_events ("
    " build_id TEXT NOT NULL,"
    " seq BIGINT NOT NULL,"
    " state TEXT NOT NULL,"
    " error_code TEXT,"
    " error_message TEXT,"
    " at_ms BIGINT NOT NULL,"
    " PRIMARY KEY (build_id, seq));"
    "CREATE TABLE build_tombstones ("
    " id TEXT PRIMARY KEY,"
    " state TEXT NOT NULL,"
    " reason TEXT NOT NULL,"
    " removed_at_ms BIGINT NOT NULL);"
    "CREATE TABLE batch_waits ("
    " job_id TEXT PRIMARY KEY,"
    " printer TEXT NOT NULL,"
    " waiting_since_ms BIGINT NOT NULL,"
    " build_id TEXT);"  // NULL while it waits
    "CREATE INDEX batch_waits_by_build ON batch_waits (build_id);"
    "CREATE TABLE batch_builds ("
    " build_id TEXT PRIMARY KEY,"
    " printer TEXT NOT NULL,"
    " settled BOOLEAN NOT NULL DEFAULT false);"
    "CREATE FUNCTION countershade_notify_build_event() RETURNS trigger LANGUAGE plpgsql AS $$"
    " BEGIN PERFORM pg_notify('countershade_build_events', NEW.build_id); RETURN NULL; END $$;"
    "CREATE TRIGGER build_events_notify AFTER INSERT ON build_events"
    " FOR EACH ROW EXECUTE FUNCTION countershade_notify_build_event();"};

// The batching lock: a class of its own, so no run lock's hash can meet it.
constexpr std::int32_t kBatchingLockClass = 1731;

constexpr std::string_view kWaitColumns = "job_id, printer, waiting_since_ms, build_id";

pg::Connection open_migrated(const std::string& url) {
  pg::Connection connection(url);
  pg::apply_migrations(connection, "builds", kMigrations);
  return connection;
}

std::vector<api::Build> builds_of(const pg::Result& rows) {
  std::vector<api::Build> builds;
  builds.reserve(static_cast<std::size_t>(rows.rows()));
  for (int r = 0; r < rows.rows(); ++r)
    builds.push_back(build_from_columns(pg::ResultRow{rows, r}));
  return builds;
}

std::vector<BatchWait> waits_of(const pg::Result& rows) {
  std::vector<BatchWait> waits;
  waits.reserve(static_cast<std::size_t>(rows.rows()));
  for (int r = 0; r < rows.rows(); ++r) {
    waits.push_back({rows.text(r, 0), rows.text(r, 1), rows.int64(r, 2), rows.optional_text(r, 3)});
  }
  return waits;
}

std::vector<std::string> texts_of(const pg::Result& rows) {
  std::vector<std::string> texts;
  texts.reserve(static_cast<std::size_t>(rows.rows()));
  for (int r = 0; r < rows.rows(); ++r) texts.push_back(rows.text(r, 0));
  return texts;
}

std::string states_array(std::initializer_list<JobState> states) {
  std::vector<std::string> names;
  names.reserve(states.size());
  for (const auto state : states) names.emplace_back(api::to_string(state));
  return pg::text_array(names);
}

std::optional<std::string> error_code(const std::optional<api::JobError>& error) {
  return error ? std::optional(error->code) : std::nullopt;
}

std::optional<std::string> error_message(const std::optional<api::JobError>& error) {
  return error ? std::optional(error->message) : std::nullopt;
}

// The row and its first event in one statement: both or neither.
api::JobEvent insert_build(pg::Connection& connection, const api::Build& build) {
  connection.exec(
      "WITH created AS ("
      " INSERT INTO builds (id, state, jobs, printer, gap_mm, rotate, created_at_ms, event_seq)"
      " VALUES ($1, 'queued', $2, $3, $4::float8, $5, $6, 1) RETURNING id)"
      " INSERT INTO build_events (build_id, seq, state, at_ms)"
      " SELECT id, 1, 'queued', $6 FROM created",
      {build.id, nlohmann::json(build.request.jobs).dump(), build.request.printer,
       build.request.gap_mm, api::to_string(build.request.rotate), build.created_at_ms});
  api::JobEvent event;
  event.id = 1;
  event.job_id = build.id;
  event.state = JobState::queued;
  event.at_ms = build.created_at_ms;
  return event;
}

}  // namespace

PgBuildStore::PgBuildStore(const std::string& url)
    : writer_(open_migrated(url)), reader_(url), locks_(url) {}

api::JobEvent PgBuildStore::insert(const api::Build& build) {
  std::lock_guard lock(write_mutex_);
  return insert_build(writer_, build);
}

bool PgBuildStore::try_run_lock(const std::string& id) {
  if (running_here_.contains(id)) return true;
  const bool taken = locks_
                         .exec("SELECT pg_try_advisory_lock($1::int4, $2::int4)",
                               {kBuildRunLockClass, pg::printer_lock_key(id)})
                         .boolean(0, 0);
  if (taken) running_here_.insert(id);
  return taken;
}

void PgBuildStore::run_unlock(const std::string& id) {
  if (running_here_.erase(id) == 0) return;
  locks_.exec("SELECT pg_advisory_unlock($1::int4, $2::int4)",
              {kBuildRunLockClass, pg::printer_lock_key(id)});
}

std::optional<api::JobEvent> PgBuildStore::transition(const std::string& id,
                                                      std::initializer_list<JobState> from,
                                                      const BuildTransition& change) {
  std::optional<BuildStart> applied;
  if (change.to == JobState::running) {
    applied = into_running(id, from, change);
  } else {
    // Lock order: locks_mutex_, then write_mutex_.
    std::lock_guard locks(locks_mutex_);
    {
      std::lock_guard lock(write_mutex_);
      applied = apply_transition(id, from, change);
    }
    if (applied) run_unlock(id);  // out of "running": the run is over here
  }
  if (!applied) return std::nullopt;
  return std::move(applied->event);
}

std::optional<BuildStart> PgBuildStore::start(const std::string& id) {
  return into_running(id, {JobState::queued}, {.to = JobState::running, .start_attempt = true});
}

std::optional<BuildStart> PgBuildStore::into_running(const std::string& id,
                                                     std::initializer_list<JobState> from,
                                                     const BuildTransition& change) {
  std::lock_guard locks(locks_mutex_);
  if (!try_run_lock(id)) return std::nullopt;  // another node is starting it
  std::optional<BuildStart> applied;
  try {
    std::lock_guard lock(write_mutex_);
    applied = apply_transition(id, from, change);
  } catch (...) {
    run_unlock(id);
    throw;
  }
  if (!applied) run_unlock(id);  // the lock was taken for this change only
  return applied;
}

std::optional<api::JobEvent> PgBuildStore::end_attempt(const std::string& id, std::int64_t attempt,
                                                       const BuildTransition& change,
                                                       const std::function<void()>& while_locked) {
  std::lock_guard locks(locks_mutex_);
  std::optional<BuildStart> ended;
  {
    std::lock_guard lock(write_mutex_);
    pg::Transaction transaction(writer_);
    // The row lock makes a requeue or a start by another node wait for this commit (or this
    // check fail), so no other attempt's change can fall between the check and the commit.
    const auto current = writer_.exec(
        "SELECT 1 FROM builds WHERE id = $1 AND attempts = $2 AND state = 'running' FOR UPDATE",
        {id, attempt});
    if (current.rows() == 1) {
      if (while_locked) while_locked();
      ended = apply_transition(id, {JobState::running}, change, attempt);
      transaction.commit();
    }
  }
  // The run is over here, committed or refused. Its lock may have gone with a lost session;
  // unlocking a lock not held only earns a server warning.
  if (session_holds(kBuildRunLockClass, pg::printer_lock_key(id))) {
    run_unlock(id);
  } else {
    running_here_.erase(id);
  }
  if (!ended) return std::nullopt;
  return std::move(ended->event);
}

bool PgBuildStore::holds_run(const std::string& id, std::int64_t attempt) {
  {
    std::lock_guard locks(locks_mutex_);
    if (!session_holds(kBuildRunLockClass, pg::printer_lock_key(id))) {
      // Dropped with a lost session: taken back unless another node has it now.
      running_here_.erase(id);
      if (!try_run_lock(id)) return false;
    }
  }
  std::lock_guard lock(read_mutex_);
  return reader_
             .exec("SELECT 1 FROM builds WHERE id = $1 AND attempts = $2 AND state = 'running'",
                   {id, attempt})
             .rows() == 1;
}

bool PgBuildStore::session_holds(std::int32_t lock_class, std::int32_t key) {
  // pg_locks shows the two int4 keys as oids (a negative key as its unsigned value) and
  // objsubid 2 for the two-key form.
  return locks_
             .exec(
                 "SELECT 1 FROM pg_locks WHERE locktype = 'advisory' AND granted"
                 " AND pid = pg_backend_pid() AND classid = $1::int4::oid"
                 " AND objid = $2::int4::oid AND objsubid = 2",
                 {lock_class, key})
             .rows() == 1;
}

std::optional<BuildStart> PgBuildStore::apply_transition(const std::string& id,
                                                         std::initializer_list<JobState> from,
                                                         const BuildTransition& change,
                                                         std::optional<std::int64_t> fence) {
  api::JobEvent event;
  event.job_id = id;
  event.state = change.to;
  event.error = change.error;
  event.at_ms = now_ms();
  const bool planned = !change.report.is_null();
  const auto changed = writer_.exec(
      "WITH changed AS ("
      " UPDATE builds SET state = $2, event_seq = event_seq + 1,"
      " error_code = $4, error_message = $5,"
      " report = CASE WHEN $10::boolean THEN $6 ELSE report END,"
      " left_over_jobs = CASE WHEN $10::boolean THEN $11 ELSE left_over_jobs END,"
      " builds_needed = CASE WHEN $10::boolean THEN $12::int ELSE builds_needed END,"
      " attempts = attempts + CASE WHEN $7::boolean THEN 1 ELSE 0 END,"
      " started_at_ms = CASE WHEN $7::boolean THEN $8::bigint ELSE started_at_ms END,"
      " finished_at_ms = CASE WHEN $9::boolean THEN $8::bigint ELSE NULL END"
      " WHERE id = $1 AND state = ANY($3::text[])"
      " AND ($13::bigint IS NULL OR attempts = $13::bigint) RETURNING id, event_seq, attempts)"
      " INSERT INTO build_events (build_id, seq, state, error_code, error_message, at_ms)"
      " SELECT id, event_seq, $2, $4, $5, $8::bigint FROM changed"
      " RETURNING seq, (SELECT attempts FROM changed)",
      {id, api::to_string(change.to), states_array(from), error_code(change.error),
       error_message(change.error), change.report.dump(), change.start_attempt, event.at_ms,
       change.finish, planned, nlohmann::json(change.left_over_jobs).dump(), change.builds_needed,
       fence});
  if (changed.rows() == 0) return std::nullopt;
  event.id = static_cast<std::uint64_t>(changed.int64(0, 0));
  return BuildStart{std::move(event), changed.int64(0, 1)};
}

void PgBuildStore::set_cancel_requested(const std::string& id) {
  std::lock_guard lock(write_mutex_);
  writer_.exec("UPDATE builds SET cancel_requested = true WHERE id = $1", {id});
}

void PgBuildStore::notify_progress(const api::JobEvent& event) {
  const std::string payload = nlohmann::json(event).dump();
  std::lock_guard lock(write_mutex_);
  writer_.exec("SELECT pg_notify($1, $2)", {kBuildProgressChannel, payload});
}

std::vector<std::string> PgBuildStore::abandoned_running() {
  std::vector<std::string> abandoned;
  std::lock_guard locks(locks_mutex_);
  for (const auto& id : ids_in_state(JobState::running)) {
    if (running_here_.contains(id) || !try_run_lock(id)) continue;
    abandoned.push_back(id);
  }
  return abandoned;
}

bool PgBuildStore::lead_batching() {
  std::lock_guard locks(locks_mutex_);
  // Taken only while it is not held, so one unlock (the end of the session) is enough.
  if (session_holds(kBatchingLockClass, 0)) return true;
  return locks_.exec("SELECT pg_try_advisory_lock($1::int4, $2::int4)", {kBatchingLockClass, 0})
      .boolean(0, 0);
}

BatchWait PgBuildStore::add_batch_wait(const std::string& job_id, const std::string& printer,
                                       std::int64_t now_ms, bool renew) {
  std::lock_guard lock(write_mutex_);
  pg::Transaction transaction(writer_);
  // Locking the row (when there is one) makes a batch planned meanwhile wait, or be seen.
  const auto existing = waits_of(writer_.exec(
      "SELECT " + std::string(kWaitColumns) + " FROM batch_waits WHERE job_id = $1 FOR UPDATE",
      {job_id}));
  if (!existing.empty()) {
    const auto& wait = existing.front();
    // Still waiting, or in a batch not yet spooled: asked again, it is the same print.
    const bool settled =
        wait.build_id &&
        writer_.exec("SELECT 1 FROM batch_builds WHERE build_id = $1 AND NOT settled",
                     {*wait.build_id})
                .rows() == 0;
    if (!renew || !wait.build_id || !settled) {
      transaction.commit();
      return wait;
    }
  }
  // Two first asks at once: the later one's insert finds the earlier's row and leaves it.
  const auto stored = waits_of(writer_.exec(
      "INSERT INTO batch_waits (job_id, printer, waiting_since_ms, build_id)"
      " VALUES ($1, $2, $3, NULL) ON CONFLICT (job_id) DO UPDATE SET printer = excluded.printer,"
      " waiting_since_ms = excluded.waiting_since_ms, build_id = NULL"
      " WHERE $4::boolean RETURNING " +
          std::string(kWaitColumns),
      {job_id, printer, now_ms, !existing.empty()}));
  transaction.commit();
  if (!stored.empty()) return stored.front();
  return batch_wait(job_id).value_or(BatchWait{job_id, printer, now_ms, std::nullopt});
}

void PgBuildStore::drop_batch_wait(const std::string& job_id) {
  std::lock_guard lock(write_mutex_);
  writer_.exec("DELETE FROM batch_waits WHERE job_id = $1 AND build_id IS NULL", {job_id});
}

std::optional<BatchWait> PgBuildStore::batch_wait(const std::string& job_id) {
  std::lock_guard lock(read_mutex_);
  auto waits = waits_of(reader_.exec(
      "SELECT " + std::string(kWaitColumns) + " FROM batch_waits WHERE job_id = $1", {job_id}));
  if (waits.empty()) return std::nullopt;
  return std::move(waits.front());
}

bool PgBuildStore::batch_holds(const std::string& job_id) {
  std::lock_guard lock(read_mutex_);
  return reader_
             .exec(
                 "SELECT 1 FROM batch_waits w LEFT JOIN batch_builds b ON b.build_id = w.build_id"
                 " WHERE w.job_id = $1 AND (w.build_id IS NULL OR NOT b.settled)",
                 {job_id})
             .rows() > 0;
}

std::vector<BatchWait> PgBuildStore::waiting_prints() {
  std::lock_guard lock(read_mutex_);
  return waits_of(reader_.exec("SELECT " + std::string(kWaitColumns) +
                               " FROM batch_waits WHERE build_id IS NULL"
                               " ORDER BY waiting_since_ms, job_id"));
}

std::optional<api::JobEvent> PgBuildStore::insert_batch(
    api::Build& build, const std::string& printer, const std::optional<std::string>& from_build) {
  std::lock_guard lock(write_mutex_);
  pg::Transaction transaction(writer_);
  // The members' rows locked in one order, each re-read after any commit it waited for: a
  // job another planner put into its batch first no longer points to from_build, and stays
  // out of this one.
  const auto free =
      texts_of(writer_.exec("SELECT job_id FROM batch_waits WHERE job_id = ANY($1::text[])"
                            " AND build_id IS NOT DISTINCT FROM $2 ORDER BY job_id FOR UPDATE",
                            {pg::text_array(build.request.jobs), from_build}));
  std::vector<std::string> members;
  for (const auto& id : build.request.jobs) {
    if (std::find(free.begin(), free.end(), id) != free.end()) members.push_back(id);
  }
  if (members.empty()) return std::nullopt;  // rolled back: nothing was written
  build.request.jobs = std::move(members);
  auto event = insert_build(writer_, build);
  writer_.exec("INSERT INTO batch_builds (build_id, printer) VALUES ($1, $2)", {build.id, printer});
  writer_.exec("UPDATE batch_waits SET build_id = $2 WHERE job_id = ANY($1::text[])",
               {pg::text_array(build.request.jobs), build.id});
  transaction.commit();
  return event;
}

std::vector<std::pair<std::string, std::string>> PgBuildStore::unsettled_batches() {
  std::lock_guard lock(read_mutex_);
  const auto rows = reader_.exec(
      "SELECT b.build_id, b.printer FROM batch_builds b JOIN builds ON builds.id = b.build_id"
      " WHERE NOT b.settled ORDER BY builds.seq");
  std::vector<std::pair<std::string, std::string>> batches;
  batches.reserve(static_cast<std::size_t>(rows.rows()));
  for (int r = 0; r < rows.rows(); ++r) batches.emplace_back(rows.text(r, 0), rows.text(r, 1));
  return batches;
}

std::vector<std::string> PgBuildStore::batch_members(const std::string& build_id) {
  std::lock_guard lock(read_mutex_);
  return texts_of(reader_.exec("SELECT job_id FROM batch_waits WHERE build_id = $1", {build_id}));
}

void PgBuildStore::settle_batch(const std::string& build_id) {
  std::lock_guard lock(write_mutex_);
  writer_.exec("UPDATE batch_builds SET settled = true WHERE build_id = $1", {build_id});
}

void PgBuildStore::set_print_entry(const std::string& id, std::int64_t spool_entry_id) {
  std::lock_guard lock(write_mutex_);
  writer_.exec("UPDATE builds SET print_entry_id = $2 WHERE id = $1", {id, spool_entry_id});
}

std::optional<api::Build> PgBuildStore::find(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  auto builds = builds_of(
      reader_.exec("SELECT " + std::string(kBuildColumns) + " FROM builds WHERE id = $1", {id}));
  if (builds.empty()) return std::nullopt;
  return std::move(builds.front());
}

std::vector<api::Build> PgBuildStore::list(int limit) {
  std::lock_guard lock(read_mutex_);
  return builds_of(reader_.exec(
      "SELECT " + std::string(kBuildColumns) + " FROM builds ORDER BY seq DESC LIMIT $1", {limit}));
}

std::vector<std::string> PgBuildStore::ids_in_state(JobState state) {
  std::lock_guard lock(read_mutex_);
  return texts_of(
      reader_.exec("SELECT id FROM builds WHERE state = $1 ORDER BY seq", {api::to_string(state)}));
}

std::vector<api::JobEvent> PgBuildStore::events_after(const std::string& id, std::uint64_t after) {
  std::lock_guard lock(read_mutex_);
  return pg_state_events_after(reader_, "build_events", "build_id", id, after);
}

std::optional<Tombstone> PgBuildStore::remove(const std::string& id, std::string_view reason) {
  std::lock_guard lock(write_mutex_);
  return pg_remove_into_tombstone(
      writer_, {"builds", "build_events", "build_id", "build_tombstones"}, id, reason, now_ms());
}

std::optional<Tombstone> PgBuildStore::tombstone(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  return pg_read_tombstone(reader_, "build_tombstones", id);
}

}  // namespace countershade::server
