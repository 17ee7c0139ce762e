#include "printer/spool/spooler.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "engine/base/sqlite_database.h"
#include "support/test_dirs.h"

namespace cp = countershade::printer;
using namespace std::chrono_literals;

namespace {

// A backend whose outcomes the test scripts; it records every call and can hold a send until
// released or stopped.
struct Script {
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<cp::SendOutcome> outcomes;  // empty: ok
  std::vector<cp::SendRequest> calls;
  std::vector<std::chrono::steady_clock::time_point> call_times;
  bool hold = false;     // sends block until released or their stop token fires
  bool in_send = false;  // a send is running right now
  int concurrent = 0, max_concurrent = 0;
  bool throw_next = false;

  void release() {
    std::lock_guard lock(mutex);
    hold = false;
    cv.notify_all();
  }
  bool wait_in_send(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return in_send; });
  }
};

class ScriptedBackend : public cp::Backend {
 public:
  explicit ScriptedBackend(Script& script) : script_(script) {}
  cp::SendOutcome send(const cp::SendRequest& request, std::stop_token stop) override {
    std::unique_lock lock(script_.mutex);
    script_.calls.push_back(request);
    script_.call_times.push_back(std::chrono::steady_clock::now());
    script_.in_send = true;
    script_.max_concurrent = std::max(script_.max_concurrent, ++script_.concurrent);
    script_.cv.notify_all();
    std::stop_callback wake(stop, [&] {
      std::lock_guard inner(script_.mutex);
      script_.cv.notify_all();
    });
    script_.cv.wait_for(lock, 10s, [&] { return !script_.hold || stop.stop_requested(); });
    --script_.concurrent;
    script_.in_send = false;
    if (stop.stop_requested()) return cp::SendOutcome::canceled();
    if (script_.throw_next) {
      script_.throw_next = false;
      throw std::runtime_error("backend exploded");
    }
    if (script_.outcomes.empty()) return cp::SendOutcome::ok();
    auto outcome = script_.outcomes.front();
    script_.outcomes.pop_front();
    return outcome;
  }

 private:
  Script& script_;
};

class SpoolerTest : public countershade::testing::TempDirTest {
 protected:
  std::unique_ptr<cp::Spooler> make(std::vector<std::string> names = {"lab"}) {
    std::vector<cp::PrinterConfig> printers;
    for (const auto& name : names)
      printers.push_back(cp::parse_printer_argument(name + "=hotfolder:/nonexistent"));
    cp::SpoolerOptions options;
    options.database = dir_ / "spool.db";
    options.initial_backoff = 50ms;
    options.max_backoff = 200ms;
    options.max_attempts = 4;
    options.backend_factory = [this](const cp::PrinterConfig&) {
      return std::make_unique<ScriptedBackend>(script_);
    };
    return std::make_unique<cp::Spooler>(std::move(printers), options);
  }
  cp::SpoolEntry finish(cp::Spooler& spooler, std::int64_t id) {
    auto entry = spooler.wait(id, std::chrono::steady_clock::now() + 10s);
    EXPECT_TRUE(entry.has_value());
    return entry.value_or(cp::SpoolEntry{});
  }

  Script script_;
};

TEST_F(SpoolerTest, SendsAndCompletes) {
  auto spooler = make();
  spooler->start();
  const auto file = write_file("a.wrl", "#VRML V2.0 utf8\n");
  const auto entry = spooler->submit("job-1", "lab", file, {{"part_name", "a"}});
  EXPECT_EQ(entry.state, cp::SpoolState::pending);
  const auto done = finish(*spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::completed);
  EXPECT_EQ(done.attempts, 1);
  ASSERT_TRUE(done.started_ms && done.finished_ms);
  std::lock_guard lock(script_.mutex);
  ASSERT_EQ(script_.calls.size(), 1u);
  EXPECT_EQ(script_.calls[0].job_id, "job-1");
  EXPECT_EQ(script_.calls[0].ticket["part_name"], "a");
  EXPECT_EQ(script_.calls[0].ticket["spool_entry"], entry.id);
  // What the API shows of it (run time, the timestamps) is checked in
  // tests/server/jobs/spool_json_test.cpp, where the entry becomes JSON.
  EXPECT_GE(*done.finished_ms, *done.started_ms);
  EXPECT_GE(*done.started_ms, done.created_ms);
  EXPECT_GT(done.created_ms, 0);
  EXPECT_FALSE(done.cancel_requested);
}

TEST_F(SpoolerTest, OfflinePrinterIsRetriedWithBackoffThenSucceeds) {
  script_.outcomes = {cp::SendOutcome::retry("printer offline", true),
                      cp::SendOutcome::retry("printer offline", true)};
  auto spooler = make();
  spooler->start();
  const auto entry = spooler->submit("job-1", "lab", write_file("a.wrl", "x"));
  const auto done = finish(*spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::completed);
  EXPECT_EQ(done.attempts, 3);
  std::lock_guard lock(script_.mutex);
  ASSERT_EQ(script_.call_times.size(), 3u);
  // Backoff 50 ms, then 100 ms (exponential).
  EXPECT_GE(script_.call_times[1] - script_.call_times[0], 45ms);
  EXPECT_GE(script_.call_times[2] - script_.call_times[1], 95ms);
  EXPECT_EQ(script_.calls[2].attempt, 3);
}

TEST_F(SpoolerTest, PrinterStatusShowsOfflineAndQueueLength) {
  script_.outcomes = {cp::SendOutcome::retry("hot folder missing", true)};
  auto spooler = make();
  spooler->start();
  const auto entry = spooler->submit("job-1", "lab", write_file("a.wrl", "x"));
  // After the first refusal the printer is offline with one entry waiting.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  cp::PrinterStatus status;
  while (std::chrono::steady_clock::now() < deadline) {
    status = spooler->printers().at(0);
    if (status.state == cp::PrinterState::offline) break;
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(status.state, cp::PrinterState::offline);
  EXPECT_EQ(status.last_error, "hot folder missing");
  EXPECT_EQ(status.queue_length, 1u);
  EXPECT_EQ(finish(*spooler, entry.id).state, cp::SpoolState::completed);
  const auto after = spooler->printers().at(0);
  EXPECT_EQ(after.state, cp::PrinterState::idle);
  EXPECT_EQ(after.queue_length, 0u);
}

TEST_F(SpoolerTest, RetryLimitFailsTheEntry) {
  for (int i = 0; i < 10; ++i) script_.outcomes.push_back(cp::SendOutcome::retry("busy"));
  auto spooler = make();
  spooler->start();
  const auto done = finish(*spooler, spooler->submit("job-1", "lab", write_file("a.wrl", "x")).id);
  EXPECT_EQ(done.state, cp::SpoolState::failed);
  EXPECT_EQ(done.attempts, 4);
  EXPECT_NE(done.last_error.find("gave up after 4 attempts: busy"), std::string::npos);
}

TEST_F(SpoolerTest, FailedOutcomeAndThrowingBackendFailAtOnce) {
  script_.outcomes = {cp::SendOutcome::failed("No space left on device")};
  auto spooler = make();
  spooler->start();
  const auto a = finish(*spooler, spooler->submit("job-1", "lab", write_file("a.wrl", "x")).id);
  EXPECT_EQ(a.state, cp::SpoolState::failed);
  EXPECT_EQ(a.attempts, 1);
  EXPECT_EQ(a.last_error, "No space left on device");
  {
    std::lock_guard lock(script_.mutex);
    script_.throw_next = true;
  }
  const auto b = finish(*spooler, spooler->submit("job-2", "lab", write_file("b.wrl", "x")).id);
  EXPECT_EQ(b.state, cp::SpoolState::failed);
  EXPECT_NE(b.last_error.find("backend exploded"), std::string::npos);
  // The worker survived: the next entry is sent.
  EXPECT_EQ(finish(*spooler, spooler->submit("job-3", "lab", write_file("c.wrl", "x")).id).state,
            cp::SpoolState::completed);
}

TEST_F(SpoolerTest, OnePrinterSendsInOrderOneAtATime) {
  auto spooler = make();
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 5; ++i) {
    ids.push_back(spooler->submit("job-" + std::to_string(i), "lab", write_file("a.wrl", "x")).id);
  }
  spooler->start();
  for (auto id : ids) EXPECT_EQ(finish(*spooler, id).state, cp::SpoolState::completed);
  std::lock_guard lock(script_.mutex);
  ASSERT_EQ(script_.calls.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(script_.calls[i].entry_id, ids[i]);
  EXPECT_EQ(script_.max_concurrent, 1);
}

TEST_F(SpoolerTest, CancelPendingEntry) {
  script_.hold = true;
  auto spooler = make();
  spooler->start();
  const auto first = spooler->submit("job-1", "lab", write_file("a.wrl", "x"));
  ASSERT_TRUE(script_.wait_in_send(5s));
  const auto second = spooler->submit("job-2", "lab", write_file("b.wrl", "x"));
  const auto canceled = spooler->cancel(second.id);
  EXPECT_EQ(canceled.state, cp::SpoolState::canceled);
  EXPECT_THROW(spooler->cancel(second.id), cp::SpoolConflict);
  EXPECT_THROW(spooler->cancel(9999), cp::SpoolNotFound);
  script_.release();
  EXPECT_EQ(finish(*spooler, first.id).state, cp::SpoolState::completed);
  spooler->stop();
  std::lock_guard lock(script_.mutex);
  EXPECT_EQ(script_.calls.size(), 1u);  // the canceled entry never reached the backend
}

TEST_F(SpoolerTest, CancelSendingEntryStopsTheBackend) {
  script_.hold = true;
  auto spooler = make();
  spooler->start();
  const auto entry = spooler->submit("job-1", "lab", write_file("a.wrl", "x"));
  ASSERT_TRUE(script_.wait_in_send(5s));
  EXPECT_EQ(spooler->get(entry.id)->state, cp::SpoolState::sending);
  EXPECT_EQ(spooler->printers().at(0).state, cp::PrinterState::busy);
  const auto requested = spooler->cancel(entry.id);
  EXPECT_TRUE(requested.cancel_requested);
  const auto done = finish(*spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::canceled);
  EXPECT_EQ(done.attempts, 1);
}

TEST_F(SpoolerTest, AbortingStopKeepsTheRunningEntryForTheNextStart) {
  script_.hold = true;
  std::int64_t id = 0;
  {
    auto spooler = make();
    spooler->start();
    id = spooler->submit("job-1", "lab", write_file("a.wrl", "x")).id;
    ASSERT_TRUE(script_.wait_in_send(5s));
    spooler->stop(cp::Spooler::StopMode::abort);  // returns although the backend was holding
    EXPECT_EQ(spooler->get(id)->state, cp::SpoolState::pending);
  }
  script_.release();
  auto spooler = make();
  spooler->start();
  const auto done = finish(*spooler, id);
  EXPECT_EQ(done.state, cp::SpoolState::completed);
  EXPECT_EQ(done.attempts, 2);
}

TEST_F(SpoolerTest, SpoolSurvivesARestart) {
  std::int64_t id = 0;
  {
    auto spooler = make();  // never started: the entry is only persisted
    id = spooler->submit("job-1", "lab", write_file("a.wrl", "x")).id;
  }
  auto spooler = make();
  ASSERT_TRUE(spooler->get(id));
  EXPECT_EQ(spooler->get(id)->state, cp::SpoolState::pending);
  spooler->start();
  EXPECT_EQ(finish(*spooler, id).state, cp::SpoolState::completed);
  EXPECT_EQ(spooler->list().size(), 1u);
}

TEST_F(SpoolerTest, EntryFoundSendingIsResentOnceAfterRestart) {
  std::int64_t id = 0;
  {
    auto spooler = make();
    id = spooler->submit("job-1", "lab", write_file("a.wrl", "x")).id;
    // What a crash mid-send leaves behind.
    countershade::sqlite::Database db(dir_ / "spool.db");
    db.prepare("UPDATE spool_entries SET state = 'sending', attempts = 1 WHERE id = ?1")
        .bind(1, id)
        .run();
  }
  auto spooler = make();
  spooler->start();
  const auto done = finish(*spooler, id);
  EXPECT_EQ(done.state, cp::SpoolState::completed);
  EXPECT_EQ(done.attempts, 2);
  spooler->stop();
  std::lock_guard lock(script_.mutex);
  ASSERT_EQ(script_.calls.size(), 1u);
  EXPECT_EQ(script_.calls[0].attempt, 2);
}

TEST_F(SpoolerTest, SubmitRules) {
  auto spooler = make();
  const auto file = write_file("a.wrl", "x");
  EXPECT_THROW(spooler->submit("job-1", "nope", file), countershade::ParamError);
  EXPECT_THROW(spooler->submit("job-1", "lab", dir_ / "missing.wrl"), countershade::ParamError);
  const auto a = spooler->submit("job-1", "lab", file);
  EXPECT_EQ(spooler->submit("job-1", "lab", file).id, a.id);  // no second print while active
  spooler->stop();
  EXPECT_THROW(spooler->submit("job-2", "lab", file), cp::SpoolRefused);
}

TEST_F(SpoolerTest, AnOnceSubmitReturnsTheJobsEntryInAnyState) {
  // An automatic print is made once per job and printer: submitted again once its entry is
  // final, it is that entry; a print asked again (merge_active) is a new one.
  auto spooler = make();
  spooler->start();
  const auto file = write_file("a.wrl", "x");
  using Resubmit = cp::Spooler::Resubmit;
  const auto first = spooler->submit("job-1", "lab", file, {}, Resubmit::once);
  ASSERT_EQ(finish(*spooler, first.id).state, cp::SpoolState::completed);
  const auto again = spooler->submit("job-1", "lab", file, {}, Resubmit::once);
  EXPECT_EQ(again.id, first.id);
  EXPECT_EQ(again.state, cp::SpoolState::completed);
  EXPECT_NE(spooler->submit("job-2", "lab", file, {}, Resubmit::once).id, first.id);
  const auto reprint = spooler->submit("job-1", "lab", file);
  EXPECT_NE(reprint.id, first.id);
  EXPECT_EQ(finish(*spooler, reprint.id).state, cp::SpoolState::completed);
  // The newest of the job's entries is the one an automatic print then finds.
  EXPECT_EQ(spooler->submit("job-1", "lab", file, {}, Resubmit::once).id, reprint.id);
  std::lock_guard lock(script_.mutex);
  EXPECT_EQ(script_.calls.size(), 3u);  // job-1 twice (the reprint asked for), job-2 once
}

TEST_F(SpoolerTest, BoundedQueueRefusesWhenFull) {
  std::vector<cp::PrinterConfig> printers = {cp::parse_printer_argument("lab=hotfolder:/x")};
  cp::SpoolerOptions options;
  options.database = dir_ / "spool.db";
  options.max_active = 2;
  cp::Spooler spooler(printers, options);
  const auto file = write_file("a.wrl", "x");
  spooler.submit("job-1", "lab", file);
  spooler.submit("job-2", "lab", file);
  EXPECT_THROW(spooler.submit("job-3", "lab", file), cp::SpoolRefused);
}

TEST_F(SpoolerTest, SecondSpoolerOnTheSameDatabaseIsRefused) {
  auto first = make();
  first->start();
  auto second = make();
  EXPECT_THROW(second->start(), cp::SpoolRefused);
  first->stop();
  EXPECT_NO_THROW(second->start());
}

TEST_F(SpoolerTest, ObserverSeesEveryStateChange) {
  std::mutex mutex;
  std::vector<std::string> seen;
  std::vector<cp::PrinterConfig> printers = {cp::parse_printer_argument("lab=hotfolder:/x")};
  cp::SpoolerOptions options;
  options.database = dir_ / "spool.db";
  options.backend_factory = [this](const cp::PrinterConfig&) {
    return std::make_unique<ScriptedBackend>(script_);
  };
  options.on_change = [&](const cp::SpoolEntry& e) {
    std::lock_guard lock(mutex);
    seen.emplace_back(cp::state_name(e.state));
  };
  cp::Spooler spooler(printers, options);
  spooler.start();
  const auto id = spooler.submit("job-1", "lab", write_file("a.wrl", "x")).id;
  EXPECT_EQ(finish(spooler, id).state, cp::SpoolState::completed);
  std::lock_guard lock(mutex);
  EXPECT_EQ(seen, (std::vector<std::string>{"pending", "sending", "completed"}));
}

}  // namespace

TEST_F(SpoolerTest, IdleWorkerFindsAnotherProcesssEntryWithinItsPollInterval) {
  const std::vector<cp::PrinterConfig> printers = {cp::parse_printer_argument("lab=hotfolder:/x")};
  cp::SpoolerOptions options;
  options.database = dir_ / "spool.db";
  options.idle_poll_interval = 50ms;  // the default is 2 s
  options.backend_factory = [this](const cp::PrinterConfig&) {
    return std::make_unique<ScriptedBackend>(script_);
  };
  cp::Spooler running(printers, options);
  running.start();
  // A second spooler on the database that is never started stands for another process: its
  // submit wakes no worker of the first, which has to find the entry by looking again.
  cp::Spooler other(printers, options);
  const auto submitted = std::chrono::steady_clock::now();
  const auto id = other.submit("job-1", "lab", write_file("a.wrl", "x")).id;
  EXPECT_EQ(finish(running, id).state, cp::SpoolState::completed);
  std::lock_guard lock(script_.mutex);
  ASSERT_EQ(script_.call_times.size(), 1u);
  EXPECT_LT(script_.call_times[0] - submitted, 1500ms);
}
