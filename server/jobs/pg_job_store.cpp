#include "server/jobs/pg_job_store.h"

#include <array>
#include <stdexcept>

#include "server/jobs/job_columns.h"
#include "server/jobs/pg_state_rows.h"
#include "server/storage/pg_migrations.h"
#include "server/storage/pg_transaction.h"

namespace countershade::server {
namespace {

using api::JobState;

// The SQLite store's schema as it stands after its three steps, in one: PostgreSQL came later.
// JSON stays text (as the client's params were sent, parsed once on read), times are ms since
// the epoch like everywhere else.
constexpr std::array<std::string_view, 4> kMigrations = {
    "CREATE TABLE jobs ("
    " seq BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,"
    " id TEXT NOT NULL UNIQUE,"
    " state TEXT NOT NULL,"
    " filename TEXT NOT NULL,"
    " format TEXT NOT NULL,"
    " size_bytes BIGINT NOT NULL,"
    " vertex_count BIGINT,"
    " face_count BIGINT,"
    " sha256 TEXT NOT NULL,"
    " params TEXT NOT NULL,"
    " request_params TEXT NOT NULL,"
    " report TEXT,"
    " error_code TEXT,"
    " error_message TEXT,"
    " cancel_requested BOOLEAN NOT NULL DEFAULT false,"
    " attempts INTEGER NOT NULL DEFAULT 0,"
    " created_at_ms BIGINT NOT NULL,"
    " started_at_ms BIGINT,"
    " finished_at_ms BIGINT,"
    " event_seq BIGINT NOT NULL DEFAULT 0,"
    " print_printer TEXT,"
    " print_entry_id BIGINT);"
    "CREATE INDEX jobs_by_state ON jobs (state, seq);"
    // No reference to jobs: remove() deletes a job's events itself.
    "CREATE TABLE job_events ("
    " job_id TEXT NOT NULL,"
    " seq BIGINT NOT NULL,"
    " state TEXT NOT NULL,"
    " error_code TEXT,"
    " error_message TEXT,"
    " at_ms BIGINT NOT NULL,"
    " PRIMARY KEY (job_id, seq));"
    "CREATE TABLE job_tombstones ("
    " id TEXT PRIMARY KEY,"
    " state TEXT NOT NULL,"
    " reason TEXT NOT NULL,"
    " removed_at_ms BIGINT NOT NULL);",
    // 2: worker claims. A claimed job's lease: who holds it and until when; its attempt count
    // is the attempt's fencing number.
    "ALTER TABLE jobs ADD COLUMN lease_owner TEXT;"
    "ALTER TABLE jobs ADD COLUMN lease_expires_at_ms BIGINT;"
    "CREATE INDEX jobs_by_lease ON jobs (lease_expires_at_ms) WHERE state = 'running';",
    // 3: wake-ups (pg_job_store.h's channels). Every state change appends an event, so one
    // trigger on the events covers them all, whatever statement made the change; NOTIFY is
    // delivered at commit, and not at all on a rollback.
    "CREATE FUNCTION countershade_notify_job_event() RETURNS trigger LANGUAGE plpgsql AS $$"
    " BEGIN"
    " PERFORM pg_notify('countershade_job_events', NEW.job_id);"
    " IF NEW.state = 'queued' THEN PERFORM pg_notify('countershade_queued', NEW.job_id); END IF;"
    " RETURN NULL;"
    " END $$;"
    "CREATE TRIGGER job_events_notify AFTER INSERT ON job_events"
    " FOR EACH ROW EXECUTE FUNCTION countershade_notify_job_event();",
    // 4: a removal takes the job's events too (job_store.h); those of jobs removed before go.
    "DELETE FROM job_events WHERE NOT EXISTS (SELECT 1 FROM jobs WHERE jobs.id = job_id);"};

pg::Connection open_migrated(const std::string& url) {
  pg::Connection connection(url);
  pg::apply_migrations(connection, "jobs", kMigrations);
  return connection;
}

api::Job job_from_row(const pg::Result& rows, int row) {
  return job_from_columns(pg::ResultRow{rows, row});
}

// A PostgreSQL array literal of state names, for "state = ANY($n::text[])"; the names are
// plain identifiers, so they need no quoting.
std::string state_array(std::initializer_list<JobState> states) {
  std::string text = "{";
  for (const auto state : states) {
    if (text.size() > 1) text += ',';
    text += api::to_string(state);
  }
  return text + "}";
}

std::optional<std::string> error_code(const std::optional<api::JobError>& error) {
  return error ? std::optional(error->code) : std::nullopt;
}

std::optional<std::string> error_message(const std::optional<api::JobError>& error) {
  return error ? std::optional(error->message) : std::nullopt;
}

std::optional<std::int64_t> optional_signed(const std::optional<std::uint64_t>& count) {
  return count ? std::optional(static_cast<std::int64_t>(*count)) : std::nullopt;
}

}  // namespace

PgJobStore::PgJobStore(const std::string& url)
    : url_(url), writer_(open_migrated(url)), reader_(url) {}

api::JobEvent PgJobStore::insert(const api::Job& job, const nlohmann::json& request_params,
                                 const std::optional<std::string>& print_printer) {
  api::JobEvent event;
  event.id = 1;
  event.type = api::JobEventType::state;
  event.job_id = job.id;
  event.state = JobState::queued;
  event.at_ms = job.created_at_ms;
  std::lock_guard lock(write_mutex_);
  // The row and its first event in one statement: both or neither.
  writer_.exec(
      "WITH created AS ("
      " INSERT INTO jobs (id, state, filename, format, size_bytes, vertex_count, face_count,"
      " sha256, params, request_params, created_at_ms, event_seq, print_printer)"
      " VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, 1, $12) RETURNING id)"
      " INSERT INTO job_events (job_id, seq, state, at_ms)"
      " SELECT id, 1, $2, $11 FROM created",
      {job.id, api::to_string(JobState::queued), job.filename, job.format,
       static_cast<std::int64_t>(job.size_bytes), optional_signed(job.vertex_count),
       optional_signed(job.face_count), job.sha256, job.params.dump(), request_params.dump(),
       job.created_at_ms, print_printer});
  return event;
}

std::optional<api::JobEvent> PgJobStore::transition(const std::string& id,
                                                    std::initializer_list<JobState> from,
                                                    const Transition& change) {
  std::lock_guard lock(write_mutex_);
  return apply_transition(id, from, change, std::nullopt);
}

std::optional<api::JobEvent> PgJobStore::transition_fenced(
    const std::string& id, std::int64_t attempt, const Transition& change,
    const std::function<void()>& while_locked) {
  std::lock_guard lock(write_mutex_);
  if (!while_locked) return apply_transition(id, {JobState::running}, change, attempt);
  pg::Transaction transaction(writer_);
  // The row lock makes a requeue (an UPDATE) or a claim (which skips locked rows) wait for, or
  // pass by, this commit; so nothing another attempt does can fall between the check and it.
  const auto current = writer_.exec(
      "SELECT 1 FROM jobs WHERE id = $1 AND attempts = $2 AND state = 'running' FOR UPDATE",
      {id, attempt});
  if (current.rows() == 0) return std::nullopt;
  while_locked();
  auto event = apply_transition(id, {JobState::running}, change, attempt);
  transaction.commit();
  return event;
}

std::optional<api::JobEvent> PgJobStore::apply_transition(const std::string& id,
                                                          std::initializer_list<JobState> from,
                                                          const Transition& change,
                                                          std::optional<std::int64_t> attempt) {
  api::JobEvent event;
  event.type = api::JobEventType::state;
  event.job_id = id;
  event.state = change.to;
  event.error = change.error;
  event.at_ms = now_ms();
  // A job that leaves "running" leaves its lease too; $10, when given, is the fencing check.
  const auto changed = writer_.exec(
      "WITH changed AS ("
      " UPDATE jobs SET state = $2, event_seq = event_seq + 1,"
      " error_code = $4, error_message = $5,"
      " report = COALESCE($6, report),"
      " attempts = attempts + CASE WHEN $7::boolean THEN 1 ELSE 0 END,"
      " started_at_ms = CASE WHEN $7::boolean THEN $8::bigint ELSE started_at_ms END,"
      " finished_at_ms = CASE WHEN $9::boolean THEN $8::bigint ELSE NULL END,"
      " lease_owner = CASE WHEN $2 = 'running' THEN lease_owner END,"
      " lease_expires_at_ms = CASE WHEN $2 = 'running' THEN lease_expires_at_ms END"
      " WHERE id = $1 AND state = ANY($3::text[])"
      " AND ($10::bigint IS NULL OR attempts = $10::bigint) RETURNING id, event_seq)"
      " INSERT INTO job_events (job_id, seq, state, error_code, error_message, at_ms)"
      " SELECT id, event_seq, $2, $4, $5, $8::bigint FROM changed RETURNING seq",
      {id, api::to_string(change.to), state_array(from), error_code(change.error),
       error_message(change.error),
       change.report.is_null() ? std::nullopt : std::optional(change.report.dump()),
       change.start_attempt, event.at_ms, change.finish, attempt});
  if (changed.rows() == 0) return std::nullopt;
  event.id = static_cast<std::uint64_t>(changed.int64(0, 0));
  return event;
}

std::optional<Claim> PgJobStore::claim(const std::string& worker, std::chrono::milliseconds lease) {
  const auto at_ms = now_ms();
  std::lock_guard lock(write_mutex_);
  // One statement: pick the oldest queued row nobody else has locked, run it under a lease,
  // and append its "running" event. A claim racing this one skips the locked row and takes
  // the next, instead of waiting for it and then finding it gone.
  const auto rows = writer_.exec(
      "WITH next AS ("
      " SELECT seq FROM jobs WHERE state = 'queued' ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED),"
      " claimed AS ("
      " UPDATE jobs SET state = 'running', event_seq = event_seq + 1, attempts = attempts + 1,"
      " started_at_ms = $2, finished_at_ms = NULL, error_code = NULL, error_message = NULL,"
      " lease_owner = $1, lease_expires_at_ms = $2::bigint + $3::bigint"
      " FROM next WHERE jobs.seq = next.seq"
      " RETURNING jobs.id, jobs.event_seq, jobs.attempts, jobs.lease_expires_at_ms),"
      " event AS ("
      " INSERT INTO job_events (job_id, seq, state, at_ms)"
      " SELECT id, event_seq, 'running', $2 FROM claimed)"
      " SELECT id, event_seq, attempts, lease_expires_at_ms FROM claimed",
      {worker, at_ms, static_cast<std::int64_t>(lease.count())});
  if (rows.rows() == 0) return std::nullopt;
  Claim claimed;
  claimed.job_id = rows.text(0, 0);
  claimed.attempt = rows.int64(0, 2);
  claimed.lease_expires_at_ms = rows.int64(0, 3);
  claimed.event.id = static_cast<std::uint64_t>(rows.int64(0, 1));
  claimed.event.type = api::JobEventType::state;
  claimed.event.job_id = claimed.job_id;
  claimed.event.state = JobState::running;
  claimed.event.at_ms = at_ms;
  return claimed;
}

LeaseRenewal PgJobStore::renew(const std::string& id, std::int64_t attempt,
                               std::chrono::milliseconds lease) {
  std::lock_guard lock(write_mutex_);
  // The cancel flag comes back with the renewal: a cancel asked on any node reaches the worker
  // at its next heartbeat, at no extra statement.
  const auto rows = writer_.exec(
      "UPDATE jobs SET lease_expires_at_ms = $3::bigint + $4::bigint"
      " WHERE id = $1 AND attempts = $2 AND state = 'running'"
      " AND lease_expires_at_ms IS NOT NULL RETURNING cancel_requested",
      {id, attempt, now_ms(), static_cast<std::int64_t>(lease.count())});
  if (rows.rows() == 0) return {};
  return {true, rows.boolean(0, 0)};
}

void PgJobStore::notify_progress(const api::JobEvent& event) {
  const std::string payload = nlohmann::json(event).dump();
  std::lock_guard lock(write_mutex_);
  writer_.exec("SELECT pg_notify($1, $2)", {kProgressChannel, payload});
}

std::optional<std::string> PgJobStore::unreachable_reason() {
  std::lock_guard lock(read_mutex_);
  try {
    reader_.exec("SELECT 1");
    return std::nullopt;
  } catch (const pg::PgError& e) {
    return e.message();
  }
}

std::vector<std::string> PgJobStore::requeue_expired(std::int64_t at_ms) {
  std::lock_guard lock(write_mutex_);
  const auto rows = writer_.exec(
      "WITH expired AS ("
      " UPDATE jobs SET state = 'queued', event_seq = event_seq + 1,"
      " lease_owner = NULL, lease_expires_at_ms = NULL"
      " WHERE state = 'running' AND lease_expires_at_ms < $1 RETURNING id, event_seq)"
      " INSERT INTO job_events (job_id, seq, state, at_ms)"
      " SELECT id, event_seq, 'queued', $1 FROM expired RETURNING job_id",
      {at_ms});
  std::vector<std::string> ids;
  ids.reserve(static_cast<std::size_t>(rows.rows()));
  for (int row = 0; row < rows.rows(); ++row) ids.push_back(rows.text(row, 0));
  return ids;
}

void PgJobStore::set_cancel_requested(const std::string& id) {
  std::lock_guard lock(write_mutex_);
  writer_.exec("UPDATE jobs SET cancel_requested = true WHERE id = $1", {id});
}

void PgJobStore::set_print_entry(const std::string& id, std::int64_t spool_entry_id) {
  std::lock_guard lock(write_mutex_);
  writer_.exec("UPDATE jobs SET print_entry_id = $2 WHERE id = $1", {id, spool_entry_id});
}

std::vector<std::pair<std::string, std::string>> PgJobStore::unspooled_prints() {
  std::lock_guard lock(read_mutex_);
  const auto rows = reader_.exec(
      "SELECT id, print_printer FROM jobs WHERE state = 'succeeded'"
      " AND print_printer IS NOT NULL AND print_entry_id IS NULL ORDER BY seq");
  std::vector<std::pair<std::string, std::string>> prints;
  prints.reserve(static_cast<std::size_t>(rows.rows()));
  for (int row = 0; row < rows.rows(); ++row)
    prints.emplace_back(rows.text(row, 0), rows.text(row, 1));
  return prints;
}

bool PgJobStore::print_unspooled(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  return reader_
             .exec(
                 "SELECT 1 FROM jobs WHERE id = $1 AND state = 'succeeded'"
                 " AND print_printer IS NOT NULL AND print_entry_id IS NULL",
                 {id})
             .rows() == 1;
}

std::optional<api::Job> PgJobStore::find(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  const auto rows =
      reader_.exec("SELECT " + std::string(kJobColumns) + " FROM jobs WHERE id = $1", {id});
  if (rows.rows() == 0) return std::nullopt;
  return job_from_row(rows, 0);
}

api::JobListPage PgJobStore::list(std::optional<JobState> state, std::optional<std::string> after,
                                  int limit) {
  std::int64_t before_seq = INT64_MAX;
  if (after) {
    try {
      before_seq = std::stoll(*after);
    } catch (const std::exception&) {
      throw std::invalid_argument("cursor");
    }
  }
  std::lock_guard lock(read_mutex_);
  const auto rows = reader_.exec(
      "SELECT " + std::string(kJobColumns) +
          " FROM jobs WHERE seq < $1 AND ($2::text IS NULL OR state = $2::text)"
          " ORDER BY seq DESC LIMIT $3",
      {before_seq, state ? std::optional<std::string>(api::to_string(*state)) : std::nullopt,
       limit + 1});
  api::JobListPage page;
  for (int row = 0; row < rows.rows(); ++row) {
    if (static_cast<int>(page.jobs.size()) == limit) {
      page.next_cursor = rows.text(row - 1, 17);
      break;
    }
    page.jobs.push_back(job_from_row(rows, row));
  }
  return page;
}

nlohmann::json PgJobStore::request_params(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  const auto rows = reader_.exec("SELECT request_params FROM jobs WHERE id = $1", {id});
  if (rows.rows() == 0) return nullptr;
  return nlohmann::json::parse(rows.text_view(0, 0));
}

std::vector<std::string> PgJobStore::ids_in_state(JobState state) {
  std::lock_guard lock(read_mutex_);
  const auto rows =
      reader_.exec("SELECT id FROM jobs WHERE state = $1 ORDER BY seq", {api::to_string(state)});
  std::vector<std::string> ids;
  ids.reserve(static_cast<std::size_t>(rows.rows()));
  for (int row = 0; row < rows.rows(); ++row) ids.push_back(rows.text(row, 0));
  return ids;
}

std::optional<std::int64_t> PgJobStore::queue_position(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  // Claims take the oldest queued job (lowest seq) first, whatever node claims.
  const auto rows = reader_.exec(
      "SELECT (SELECT count(*) FROM jobs ahead WHERE ahead.state = 'queued' AND ahead.seq < "
      "job.seq)"
      " FROM jobs job WHERE job.id = $1 AND job.state = 'queued'",
      {id});
  if (rows.rows() == 0) return std::nullopt;
  return rows.int64(0, 0);
}

std::vector<api::JobEvent> PgJobStore::events_after(const std::string& id, std::uint64_t after) {
  std::lock_guard lock(read_mutex_);
  return pg_state_events_after(reader_, "job_events", "job_id", id, after);
}

std::vector<FinishedJob> PgJobStore::finished_jobs() {
  std::lock_guard lock(read_mutex_);
  // NULLS FIRST: SQLite's order, which the retention sweep was written against.
  const auto rows = reader_.exec(
      "SELECT id, finished_at_ms,"
      " state = 'succeeded' AND print_printer IS NOT NULL AND print_entry_id IS NULL FROM jobs"
      " WHERE state IN ('succeeded', 'failed', 'canceled')"
      " ORDER BY finished_at_ms NULLS FIRST, seq");
  std::vector<FinishedJob> jobs;
  jobs.reserve(static_cast<std::size_t>(rows.rows()));
  for (int row = 0; row < rows.rows(); ++row) {
    jobs.push_back(
        {rows.text(row, 0), rows.optional_int64(row, 1).value_or(0), rows.boolean(row, 2)});
  }
  return jobs;
}

std::optional<Tombstone> PgJobStore::remove(const std::string& id, std::string_view reason) {
  std::lock_guard lock(write_mutex_);
  return pg_remove_into_tombstone(writer_, {"jobs", "job_events", "job_id", "job_tombstones"}, id,
                                  reason, now_ms());
}

std::optional<Tombstone> PgJobStore::tombstone(const std::string& id) {
  std::lock_guard lock(read_mutex_);
  return pg_read_tombstone(reader_, "job_tombstones", id);
}

std::vector<std::pair<JobState, std::int64_t>> PgJobStore::count_by_state() {
  std::lock_guard lock(read_mutex_);
  const auto rows = reader_.exec("SELECT state, COUNT(*) FROM jobs GROUP BY state");
  std::vector<std::pair<JobState, std::int64_t>> counts;
  counts.reserve(static_cast<std::size_t>(rows.rows()));
  for (int row = 0; row < rows.rows(); ++row) {
    if (const auto state = api::job_state_from_string(rows.text_view(row, 0))) {
      counts.emplace_back(*state, rows.int64(row, 1));
    }
  }
  return counts;
}

}  // namespace countershade::server
