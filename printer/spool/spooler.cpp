#include "printer/spool/spooler.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "engine/base/backoff.h"
#include "engine/base/sqlite_database.h"

namespace countershade::printer {
namespace {

using Clock = std::chrono::system_clock;

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now().time_since_epoch())
      .count();
}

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

constexpr const char* kColumns =
    "id, job_id, printer, print_file, ticket, state, attempts, last_error, created_ms, "
    "updated_ms, started_ms, finished_ms, next_attempt_ms, cancel_requested, delivered_ms";

struct Row {
  SpoolEntry entry;
  bool delivered = false;
};

Row read_row(const sqlite::Statement& q) {
  Row row;
  SpoolEntry& e = row.entry;
  e.id = q.column_int64(0);
  e.job_id = q.column_text(1);
  e.printer = q.column_text(2);
  e.print_file = q.column_text(3);
  e.ticket = nlohmann::json::parse(q.column_text_view(4), nullptr, false);
  if (e.ticket.is_discarded()) e.ticket = nlohmann::json::object();
  e.state = state_from_name(q.column_text_view(5)).value_or(SpoolState::failed);
  e.attempts = q.column_int(6);
  e.last_error = q.column_text(7);
  e.created_ms = q.column_int64(8);
  e.updated_ms = q.column_int64(9);
  e.started_ms = q.column_optional_int64(10);
  e.finished_ms = q.column_optional_int64(11);
  e.next_attempt_ms = q.column_optional_int64(12);
  e.cancel_requested = q.column_int(13) != 0;
  row.delivered = !q.is_null(14);
  return row;
}

}  // namespace

std::string_view state_name(SpoolState state) {
  switch (state) {
    case SpoolState::pending:
      return "pending";
    case SpoolState::sending:
      return "sending";
    case SpoolState::completed:
      return "completed";
    case SpoolState::failed:
      return "failed";
    case SpoolState::canceled:
      return "canceled";
  }
  return "failed";
}

std::optional<SpoolState> state_from_name(std::string_view name) {
  for (SpoolState s : {SpoolState::pending, SpoolState::sending, SpoolState::completed,
                       SpoolState::failed, SpoolState::canceled}) {
    if (state_name(s) == name) return s;
  }
  return std::nullopt;
}

std::string_view state_name(PrinterState state) {
  switch (state) {
    case PrinterState::idle:
      return "idle";
    case PrinterState::busy:
      return "busy";
    case PrinterState::offline:
      return "offline";
  }
  return "offline";
}

// ---- Implementation -----------------------------------------------------------------------

struct Spooler::Impl {
  struct Worker {
    PrinterConfig config;
    std::unique_ptr<Backend> backend;
    std::thread thread;
    std::optional<std::int64_t> current;  // entry being sent
    std::stop_source current_stop;
    bool offline = false;
    std::string last_error;
  };

  SpoolerOptions options;
  mutable std::mutex mutex;  // guards db and everything below
  mutable std::condition_variable changed;
  mutable sqlite::Database db;
  std::vector<std::unique_ptr<Worker>> workers;
  bool started = false;
  bool stopping = false;
  int lock_fd = -1;

  Impl(std::vector<PrinterConfig> printers, SpoolerOptions opts)
      : options(std::move(opts)), db(options.database) {
    sqlite::apply_migrations(db, "printer_spool", kSchema);
    for (auto& printer : printers) {
      auto worker = std::make_unique<Worker>();
      worker->config = std::move(printer);
      workers.push_back(std::move(worker));
    }
  }

  Worker* find_worker(const std::string& name) const {
    for (const auto& w : workers) {
      if (w->config.name == name) return w.get();
    }
    return nullptr;
  }

  std::optional<Row> load(std::int64_t id) const {
    auto q = db.prepare(std::string("SELECT ") + kColumns + " FROM spool_entries WHERE id = ?1");
    q.bind(1, id);
    if (!q.step()) return std::nullopt;
    return read_row(q);
  }

  // Publishes a change: wakes waiters and workers, tells the observer.
  void announce(std::int64_t id) {
    changed.notify_all();
    if (!options.on_change) return;
    if (auto row = load(id)) {
      try {
        options.on_change(row->entry);
      } catch (...) {
        // The observer's failure is its own; the spool's state is already committed.
      }
    }
  }

  std::chrono::milliseconds backoff(int attempts) const {
    return backoff_delay({options.initial_backoff, options.max_backoff, options.backoff_factor},
                         attempts);
  }

  void record(Worker& w, std::int64_t id, const SendOutcome& outcome) {
    const auto row = load(id);
    if (!row) return;
    const std::int64_t now = now_ms();
    SpoolState next = SpoolState::pending;
    std::optional<std::int64_t> next_attempt;
    std::string message = outcome.message;
    switch (outcome.status) {
      case SendStatus::ok:
        next = SpoolState::completed;
        w.offline = false;
        break;
      case SendStatus::failed:
        next = row->entry.cancel_requested ? SpoolState::canceled : SpoolState::failed;
        w.offline = false;
        w.last_error = message;
        break;
      case SendStatus::canceled:
        // Without a user's cancel this was a stop: the entry waits for the next start.
        next = row->entry.cancel_requested ? SpoolState::canceled : SpoolState::pending;
        break;
      case SendStatus::retry:
        w.offline = outcome.offline;
        w.last_error = message;
        if (row->entry.cancel_requested) {
          next = SpoolState::canceled;
        } else if (row->entry.attempts >= options.max_attempts) {
          next = SpoolState::failed;
          message =
              "gave up after " + std::to_string(row->entry.attempts) + " attempts: " + message;
        } else {
          next_attempt = now + backoff(row->entry.attempts).count();
        }
        break;
    }
    const bool final = is_final(next);
    // An attempt with a recorded outcome has dealt with its own hand-over (a withdrawn hot-folder
    // file is gone again), so only an attempt cut short by a crash leaves delivered_ms behind.
    sqlite::Transaction tx(db);
    db.prepare(
          "UPDATE spool_entries SET state = ?2, last_error = ?3, updated_ms = ?4,"
          " finished_ms = ?5, next_attempt_ms = ?6, delivered_ms = NULL WHERE id = ?1")
        .bind_all(id, state_name(next), message, now,
                  final ? std::optional<std::int64_t>(now) : std::nullopt, next_attempt)
        .run();
    tx.commit();
  }

  // Sends the head of this printer's queue once it is due; waits when there is nothing to do.
  void work(Worker& w, std::unique_lock<std::mutex>& lock) {
    const auto head = pending_head(w);
    if (!head) {
      // Entries may also arrive from another process's submit: look again now and then.
      changed.wait_for(lock, options.idle_poll_interval);
      return;
    }
    const std::int64_t now = now_ms();
    if (head->entry.next_attempt_ms && *head->entry.next_attempt_ms > now) {
      changed.wait_for(lock, std::chrono::milliseconds(*head->entry.next_attempt_ms - now));
      return;
    }
    if (!claim(head->entry.id, now)) return;  // canceled or taken by another process meanwhile
    const std::int64_t id = head->entry.id;
    w.current = id;
    w.current_stop = std::stop_source();
    announce(id);
    const SendOutcome outcome = send(w, send_request(*head), lock);
    record(w, id, outcome);  // if the database fails here, run() puts the entry back
    w.current.reset();
    announce(id);
  }

  std::optional<Row> pending_head(const Worker& w) const {
    auto query = db.prepare(std::string("SELECT ") + kColumns +
                            " FROM spool_entries WHERE printer = ?1 AND state = 'pending'"
                            " ORDER BY id LIMIT 1");
    query.bind(1, w.config.name);
    if (!query.step()) return std::nullopt;
    return read_row(query);
  }

  // Marks a pending entry sending; false when it is no longer pending.
  bool claim(std::int64_t id, std::int64_t now) {
    sqlite::Transaction tx(db);
    const int claimed =
        db.prepare(
              "UPDATE spool_entries SET state = 'sending', attempts = attempts + 1,"
              " started_ms = COALESCE(started_ms, ?2), updated_ms = ?2, next_attempt_ms = NULL"
              " WHERE id = ?1 AND state = 'pending'")
            .bind_all(id, now)
            .run();
    tx.commit();
    return claimed != 0;
  }

  // What the backend gets for this attempt at the entry (as read before it was claimed).
  SendRequest send_request(const Row& head) {
    const std::int64_t id = head.entry.id;
    SendRequest request;
    request.entry_id = id;
    request.job_id = head.entry.job_id;
    request.print_file = head.entry.print_file;
    request.ticket = head.entry.ticket;
    request.ticket["spool_entry"] = id;
    request.attempt = head.entry.attempts + 1;
    request.handover_started = head.delivered;
    request.on_handover = [this, id] {
      std::lock_guard guard(mutex);
      try {
        db.prepare("UPDATE spool_entries SET delivered_ms = ?2 WHERE id = ?1")
            .bind_all(id, now_ms())
            .run();
      } catch (const std::exception&) {
        // Without the mark a restart resends into the same name, which replaces the file.
      }
    };
    return request;
  }

  // Runs the backend without the lock; whatever it throws becomes a failed attempt.
  SendOutcome send(Worker& w, const SendRequest& request, std::unique_lock<std::mutex>& lock) {
    const std::stop_token stop = w.current_stop.get_token();
    lock.unlock();
    SendOutcome outcome;
    try {
      outcome = w.backend->send(request, stop);
    } catch (const std::exception& e) {
      outcome = SendOutcome::failed(std::string("backend error: ") + e.what());
    } catch (...) {
      outcome = SendOutcome::failed("backend error: unknown exception");
    }
    lock.lock();
    return outcome;
  }

  void run(Worker& w) {
    std::unique_lock lock(mutex);
    while (!stopping) {
      try {
        work(w, lock);
      } catch (const std::exception& e) {
        // The database failed (disk full, I/O error): note it, put an entry being sent back,
        // and try again after a pause rather than spin or die.
        w.last_error = std::string("spool database: ") + e.what();
        if (w.current) {
          try {
            db.prepare(
                  "UPDATE spool_entries SET state = 'pending' WHERE id = ?1 AND state = 'sending'")
                .bind(1, *w.current)
                .run();
          } catch (...) {
          }
          w.current.reset();
        }
        changed.wait_for(lock, options.database_retry_interval);
      } catch (...) {
        w.last_error = "spool worker: unknown exception";
        changed.wait_for(lock, options.database_retry_interval);
      }
    }
  }
};

Spooler::Spooler(std::vector<PrinterConfig> printers, SpoolerOptions options)
    : impl_(std::make_unique<Impl>(std::move(printers), std::move(options))) {}

Spooler::~Spooler() {
  stop();
}

void Spooler::start() {
  std::unique_lock lock(impl_->mutex);
  if (impl_->started) return;
  // One spooler per database: a second one would "recover" the first one's sends.
  const std::string lock_path = impl_->options.database.string() + ".spooler-lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError("cannot open " + lock_path);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    throw SpoolRefused("another spooler is running on " + impl_->options.database.string());
  }
  impl_->lock_fd = fd;
  {
    sqlite::Transaction tx(impl_->db);
    impl_->db
        .prepare(
            "UPDATE spool_entries SET state = 'pending', next_attempt_ms = NULL, updated_ms = ?1,"
            " last_error = 'interrupted while sending; resending' WHERE state = 'sending'")
        .bind(1, now_ms())
        .run();
    tx.commit();
  }
  for (auto& w : impl_->workers) {
    w->backend = impl_->options.backend_factory ? impl_->options.backend_factory(w->config)
                                                : make_backend(w->config);
  }
  impl_->started = true;
  impl_->stopping = false;
  for (auto& w : impl_->workers) {
    Impl::Worker* worker = w.get();
    worker->thread = std::thread([this, worker] { impl_->run(*worker); });
  }
}

void Spooler::stop(StopMode mode) {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
    if (!impl_->started) return;
    if (mode == StopMode::abort) {
      for (auto& w : impl_->workers) {
        if (w->current) w->current_stop.request_stop();
      }
    }
  }
  impl_->changed.notify_all();
  for (auto& w : impl_->workers) {
    if (w->thread.joinable()) w->thread.join();
  }
  std::lock_guard lock(impl_->mutex);
  impl_->started = false;
  if (impl_->lock_fd >= 0) {
    ::close(impl_->lock_fd);
    impl_->lock_fd = -1;
  }
}

SpoolEntry Spooler::submit(const std::string& job_id, const std::string& printer,
                           const std::filesystem::path& print_file, nlohmann::json ticket) {
  if (!has_printer(printer)) throw ParamError("printer", "unknown printer '" + printer + "'");
  if (job_id.empty()) throw ParamError("job_id", "must not be empty");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(print_file, ec)) {
    throw ParamError("print_file", "no such file: " + print_file.string());
  }
  if (ticket.is_null()) ticket = nlohmann::json::object();
  std::unique_lock lock(impl_->mutex);
  if (impl_->stopping) throw SpoolRefused("the spooler is stopping");
  auto& db = impl_->db;
  sqlite::Transaction tx(db);
  auto active = db.prepare(
      "SELECT id FROM spool_entries WHERE job_id = ?1 AND printer = ?2"
      " AND state IN ('pending','sending') ORDER BY id LIMIT 1");
  active.bind_all(job_id, printer);
  if (active.step()) {
    const std::int64_t id = active.column_int64(0);
    active.reset();
    tx.commit();
    return impl_->load(id)->entry;
  }
  auto count =
      db.prepare("SELECT count(*) FROM spool_entries WHERE state IN ('pending','sending')");
  count.step();
  if (static_cast<std::size_t>(count.column_int64(0)) >= impl_->options.max_active) {
    throw SpoolRefused("the spool is full (" + std::to_string(impl_->options.max_active) +
                       " entries waiting)");
  }
  count.reset();
  const std::int64_t now = now_ms();
  db.prepare(
        "INSERT INTO spool_entries (job_id, printer, print_file, ticket, state, created_ms,"
        " updated_ms) VALUES (?1, ?2, ?3, ?4, 'pending', ?5, ?5)")
      .bind_all(job_id, printer, std::filesystem::absolute(print_file).string(), ticket.dump(), now)
      .run();
  const std::int64_t id = db.last_insert_rowid();
  tx.commit();
  impl_->announce(id);
  return impl_->load(id)->entry;
}

SpoolEntry Spooler::cancel(std::int64_t id) {
  std::unique_lock lock(impl_->mutex);
  auto row = impl_->load(id);
  if (!row) throw SpoolNotFound("no spool entry " + std::to_string(id));
  if (is_final(row->entry.state)) {
    throw SpoolConflict("spool entry " + std::to_string(id) + " is already " +
                        std::string(state_name(row->entry.state)));
  }
  const std::int64_t now = now_ms();
  sqlite::Transaction tx(impl_->db);
  if (row->entry.state == SpoolState::pending) {
    impl_->db
        .prepare(
            "UPDATE spool_entries SET state = 'canceled', cancel_requested = 1, updated_ms = ?2,"
            " finished_ms = ?2, next_attempt_ms = NULL WHERE id = ?1")
        .bind_all(id, now)
        .run();
  } else {
    impl_->db
        .prepare("UPDATE spool_entries SET cancel_requested = 1, updated_ms = ?2 WHERE id = ?1")
        .bind_all(id, now)
        .run();
  }
  tx.commit();
  for (auto& w : impl_->workers) {
    if (w->current == id) w->current_stop.request_stop();
  }
  impl_->announce(id);
  return impl_->load(id)->entry;
}

std::optional<SpoolEntry> Spooler::get(std::int64_t id) const {
  std::lock_guard lock(impl_->mutex);
  auto row = impl_->load(id);
  if (!row) return std::nullopt;
  return row->entry;
}

std::vector<SpoolEntry> Spooler::list(const std::optional<std::string>& printer,
                                      const std::optional<std::string>& job_id, std::size_t limit,
                                      std::optional<SpoolState> state) const {
  std::lock_guard lock(impl_->mutex);
  auto q = impl_->db.prepare(std::string("SELECT ") + kColumns +
                             " FROM spool_entries WHERE (?1 IS NULL OR printer = ?1)"
                             " AND (?2 IS NULL OR job_id = ?2) AND (?4 IS NULL OR state = ?4)"
                             " ORDER BY id DESC LIMIT ?3");
  const auto state_text =
      state ? std::optional<std::string>(state_name(*state)) : std::optional<std::string>();
  q.bind_all(printer, job_id, static_cast<std::int64_t>(limit), state_text);
  std::vector<SpoolEntry> entries;
  while (q.step()) entries.push_back(read_row(q).entry);
  return entries;
}

std::optional<SpoolEntry> Spooler::wait(std::int64_t id,
                                        std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(impl_->mutex);
  for (;;) {
    auto row = impl_->load(id);
    if (!row) return std::nullopt;
    if (is_final(row->entry.state) || std::chrono::steady_clock::now() >= deadline) {
      return row->entry;
    }
    // Re-read now and then too: another process may own the workers for this database.
    impl_->changed.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() +
                                                           impl_->options.wait_poll_interval));
  }
}

std::vector<PrinterStatus> Spooler::printers() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<PrinterStatus> out;
  auto q = impl_->db.prepare(
      "SELECT count(*) FROM spool_entries WHERE printer = ?1 AND state IN ('pending','sending')");
  for (const auto& w : impl_->workers) {
    PrinterStatus s;
    s.name = w->config.name;
    s.uri = w->config.uri;
    s.model = w->config.model;
    // A printer known to be offline stays offline while the spooler probes it again.
    s.state = w->offline   ? PrinterState::offline
              : w->current ? PrinterState::busy
                           : PrinterState::idle;
    s.last_error = w->last_error;
    q.bind(1, w->config.name);
    if (q.step()) s.queue_length = static_cast<std::size_t>(q.column_int64(0));
    q.reset();
    out.push_back(std::move(s));
  }
  return out;
}

bool Spooler::has_printer(const std::string& name) const {
  std::lock_guard lock(impl_->mutex);
  return impl_->find_worker(name) != nullptr;
}

}  // namespace countershade::printer
