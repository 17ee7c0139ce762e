#include "printer/spool/spooler.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>

#include "engine/base/backoff.h"

namespace countershade::printer {
namespace {

using Clock = std::chrono::system_clock;

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now().time_since_epoch())
      .count();
}

}  // namespace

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
    // The outcome of current's send when the database failed as it was being written: the
    // print may have reached the device, so it is written again rather than sent again.
    std::optional<SendOutcome> unrecorded;
    bool offline = false;
    std::string last_error;
    // May be handed entries: always on a local store; on a shared one while this process
    // holds the printer's right and has recovered what an earlier holder left sending.
    bool driving = false;
    std::optional<std::chrono::steady_clock::time_point> held_since;  // shared: right taken
  };

  SpoolerOptions options;
  mutable std::mutex mutex;  // guards store and everything below
  mutable std::condition_variable changed;
  std::condition_variable_any watcher_wake;
  std::shared_ptr<SpoolStore> store;
  std::vector<std::unique_ptr<Worker>> workers;
  std::jthread watcher;  // shared store: takes and confirms the printers' rights
  bool started = false;
  bool stopping = false;
  int lock_fd = -1;

  Impl(std::vector<PrinterConfig> printers, SpoolerOptions opts)
      : options(std::move(opts)),
        store(options.store ? options.store : open_sqlite_spool_store(options.database)) {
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

  std::optional<StoredEntry> load(std::int64_t id) const { return store->load(id); }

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
    // On a shared store a new holder of the printer may have taken the entry back meanwhile:
    // then its attempt is the one that counts, and this outcome is dropped.
    store->record(id, {next, message, now, next_attempt});
  }

  // Sends the head of this printer's queue once it is due; waits when there is nothing to do.
  void work(Worker& w, std::unique_lock<std::mutex>& lock) {
    if (w.current && w.unrecorded) {
      finish(w, *w.current, *w.unrecorded);
      return;
    }
    if (!w.driving) {
      changed.wait_for(lock, options.drive_check_interval);
      return;
    }
    const auto head = store->pending_head(w.config.name);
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
    if (!store->claim(*head, now)) {
      // Canceled or taken by another process meanwhile; on a shared store also refused when
      // the printer's right was lost, which the watcher is about to notice.
      if (store->shared()) changed.wait_for(lock, options.drive_check_interval);
      return;
    }
    const std::int64_t id = head->entry.id;
    w.current = id;
    w.current_stop = std::stop_source();
    announce(id);
    finish(w, id, send(w, send_request(*head), lock));
  }

  void finish(Worker& w, std::int64_t id, const SendOutcome& outcome) {
    w.unrecorded = outcome;
    record(w, id, outcome);  // if the database fails here, run() tries again after a pause
    w.unrecorded.reset();
    w.current.reset();
    announce(id);
  }

  // What the backend gets for this attempt at the entry (as read before it was claimed).
  SendRequest send_request(const StoredEntry& head) {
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
        store->mark_delivered(id, now_ms());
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
        // The database failed (disk full, I/O error, a lost connection): note it, put an
        // entry claimed but not sent back (one sent keeps its outcome to write), and try again
        // after a pause rather than spin or die.
        w.last_error = std::string("spool database: ") + e.what();
        if (w.current && !w.unrecorded) {
          try {
            store->put_back(*w.current);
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

  // One look at a printer's right on a shared store. Lost: no entry is handed to it and its
  // send under way stops at a safe point. Taken: once held for takeover_grace, and this
  // process's own send has ended, what an earlier holder left sending is sent again.
  void watch(Worker& w) {
    bool held = false;
    try {
      held = store->try_drive(w.config.name);
    } catch (const std::exception& e) {
      w.last_error = std::string("spool database: ") + e.what();
    }
    const auto now = std::chrono::steady_clock::now();
    if (!held) {
      w.held_since.reset();
      if (std::exchange(w.driving, false)) {
        w.last_error = "lost the right to drive this printer; waiting to take it again";
        if (w.current) w.current_stop.request_stop();
      }
      return;
    }
    // A cancel asked at another node reaches this one's send through the entry's row: the
    // sender reads it here, as the local cancel() would have stopped it.
    if (w.current && !w.current_stop.stop_requested()) {
      if (const auto row = store->load(*w.current); row && row->entry.cancel_requested) {
        w.current_stop.request_stop();
      }
    }
    if (w.driving) return;
    if (!w.held_since) w.held_since = now;
    if (w.current) return;
    // The grace is for an earlier holder still sending. With nothing left sending on the
    // printer there is none: a claim needs the right, which is this process's now. So a
    // fresh start, or a takeover from an idle holder, drives at once.
    SpoolQuery sending;
    sending.printer = w.config.name;
    sending.state = SpoolState::sending;
    sending.limit = 1;
    const bool left_sending = !store->list(sending).empty();
    if (left_sending && now - *w.held_since < options.takeover_grace) return;
    store->recover(w.config.name, now_ms());
    w.driving = true;
    w.last_error.clear();
    changed.notify_all();
  }

  void watch_rights(const std::stop_token& stop) {
    std::unique_lock lock(mutex);
    while (!stopping && !stop.stop_requested()) {
      for (auto& w : workers) {
        try {
          watch(*w);
        } catch (const std::exception& e) {
          w->last_error = std::string("spool database: ") + e.what();
        }
      }
      watcher_wake.wait_for(lock, stop, options.drive_check_interval, [] { return false; });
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
  const bool shared = impl_->store->shared();
  if (!shared) {
    // One spooler per database: a second one would "recover" the first one's sends.
    const std::string lock_path = impl_->options.database.string() + ".spooler-lock";
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw IoError("cannot open " + lock_path);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      throw SpoolRefused("another spooler is running on " + impl_->options.database.string());
    }
    impl_->lock_fd = fd;
    impl_->store->recover(std::nullopt, now_ms());
  }
  for (auto& w : impl_->workers) {
    w->backend = impl_->options.backend_factory ? impl_->options.backend_factory(w->config)
                                                : make_backend(w->config);
    w->driving = !shared;
    w->held_since.reset();
  }
  impl_->started = true;
  impl_->stopping = false;
  for (auto& w : impl_->workers) {
    Impl::Worker* worker = w.get();
    worker->thread = std::thread([this, worker] { impl_->run(*worker); });
  }
  if (shared) {
    impl_->watcher =
        std::jthread([this](const std::stop_token& stop) { impl_->watch_rights(stop); });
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
  if (impl_->watcher.joinable()) {
    impl_->watcher.request_stop();
    impl_->watcher.join();
  }
  for (auto& w : impl_->workers) {
    if (w->thread.joinable()) w->thread.join();
  }
  std::lock_guard lock(impl_->mutex);
  impl_->started = false;
  if (impl_->store->shared()) {
    for (auto& w : impl_->workers) {
      w->driving = false;
      try {
        impl_->store->let_go(w->config.name);
      } catch (const std::exception&) {
        // Unreachable store: the session's end lets the printer go.
      }
    }
  }
  if (impl_->lock_fd >= 0) {
    ::close(impl_->lock_fd);
    impl_->lock_fd = -1;
  }
}

SpoolEntry Spooler::submit(const std::string& job_id, const std::string& printer,
                           const std::filesystem::path& print_file, nlohmann::json ticket,
                           Resubmit resubmit) {
  if (!has_printer(printer)) throw ParamError("printer", "unknown printer '" + printer + "'");
  if (job_id.empty()) throw ParamError("job_id", "must not be empty");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(print_file, ec)) {
    throw ParamError("print_file", "no such file: " + print_file.string());
  }
  if (ticket.is_null()) ticket = nlohmann::json::object();
  std::unique_lock lock(impl_->mutex);
  if (impl_->stopping) throw SpoolRefused("the spooler is stopping");
  const std::int64_t id =
      impl_->store->submit({job_id, printer, std::filesystem::absolute(print_file), ticket.dump(),
                            now_ms(), resubmit == Resubmit::once},
                           impl_->options.max_active);
  impl_->announce(id);
  return impl_->load(id)->entry;
}

SpoolEntry Spooler::cancel(std::int64_t id) {
  std::unique_lock lock(impl_->mutex);
  auto row = impl_->load(id);
  if (!row) throw SpoolNotFound("no spool entry " + std::to_string(id));
  if (is_final(row->entry.state) || !impl_->store->cancel(id, now_ms())) {
    row = impl_->load(id);
    throw SpoolConflict("spool entry " + std::to_string(id) + " is already " +
                        std::string(state_name(row->entry.state)));
  }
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
  return impl_->store->list({printer, job_id, state, limit});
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
    s.queue_length = impl_->store->active_count(w->config.name);
    out.push_back(std::move(s));
  }
  return out;
}

bool Spooler::has_printer(const std::string& name) const {
  std::lock_guard lock(impl_->mutex);
  return impl_->find_worker(name) != nullptr;
}

}  // namespace countershade::printer
