#include "printer/backends/hotfolder_backend.h"

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "engine/base/sqlite_database.h"
#include "printer/spool/spooler.h"
#include "support/test_dirs.h"

namespace cp = countershade::printer;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> visible_files(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& item : fs::directory_iterator(folder)) {
    const std::string name = item.path().filename().string();
    if (item.is_regular_file() && name[0] != '.') names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// Waits up to 5 s until the folder shows `count` visible files (a print and its ticket).
bool wait_for_visible_files(const fs::path& folder, std::size_t count) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (visible_files(folder).size() < count && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  return visible_files(folder).size() == count;
}

// What a printer's software does with a watched folder: take each print (with its ticket) and
// move both to processed/, or reject it by renaming it to NAME.failed.
class Consumer {
 public:
  struct Taken {
    std::string name;
    std::size_t size = 0;
    bool ticket_present = false;
    nlohmann::json ticket;
  };

  Consumer(fs::path folder, bool reject = false) : folder_(std::move(folder)), reject_(reject) {
    fs::create_directories(folder_ / "processed");
    thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
  }

  std::vector<Taken> taken() const {
    std::lock_guard lock(mutex_);
    return taken_;
  }
  bool wait_for_count(std::size_t n, std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (taken().size() >= n) return true;
      std::this_thread::sleep_for(5ms);
    }
    return taken().size() >= n;
  }

 private:
  void run(std::stop_token stop) {
    while (!stop.stop_requested()) {
      std::error_code ec;
      for (const auto& item : fs::directory_iterator(folder_, ec)) {
        const fs::path path = item.path();
        if (path.filename().string()[0] == '.' || path.extension() != ".wrl") continue;
        Taken t;
        t.name = path.filename().string();
        t.size = fs::file_size(path, ec);
        const fs::path ticket = fs::path(path).replace_extension(".json");
        t.ticket_present = fs::exists(ticket);
        if (t.ticket_present) t.ticket = nlohmann::json::parse(read_all(ticket), nullptr, false);
        {
          // Recorded before the move, so the spooler cannot see the hand-over first.
          std::lock_guard lock(mutex_);
          taken_.push_back(std::move(t));
        }
        if (reject_) {
          fs::rename(path, path.string() + ".failed", ec);
        } else {
          fs::rename(path, folder_ / "processed" / path.filename(), ec);
          if (!ec) fs::rename(ticket, folder_ / "processed" / ticket.filename(), ec);
        }
        if (ec) {
          // The spooler withdrew it first: not taken after all.
          std::lock_guard lock(mutex_);
          taken_.pop_back();
        }
      }
      std::this_thread::sleep_for(5ms);
    }
  }

  fs::path folder_;
  bool reject_;
  mutable std::mutex mutex_;
  std::vector<Taken> taken_;
  std::jthread thread_;
};

class HotFolderTest : public countershade::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    folder_ = dir_ / "in";
    fs::create_directories(folder_);
  }
  cp::SpoolerOptions options(cp::HotFolderOptions hot = {}) {
    cp::SpoolerOptions o;
    o.database = dir_ / "spool.db";
    o.initial_backoff = 30ms;
    o.max_backoff = 100ms;
    if (hot.before_rename) {
      o.backend_factory = [hot](const cp::PrinterConfig& p) {
        return std::make_unique<cp::HotFolderBackend>(std::get<cp::HotFolderUri>(p.device), hot);
      };
    }
    return o;
  }
  std::vector<cp::PrinterConfig> printer(const std::string& query = "") {
    return {cp::parse_printer_argument("lab=hotfolder:" + folder_.string() + query)};
  }
  cp::HotFolderBackend backend() {
    return cp::HotFolderBackend(std::get<cp::HotFolderUri>(printer()[0].device));
  }
  // A request as the spooler would make it, for calling the backend directly.
  cp::SendRequest request(const std::string& job_id, const std::string& contents,
                          std::int64_t entry_id = 1) {
    cp::SendRequest r;
    r.entry_id = entry_id;
    r.job_id = job_id;
    r.print_file = write_file(job_id + "-source.wrl", contents);
    return r;
  }
  cp::SpoolEntry finish(cp::Spooler& spooler, std::int64_t id, std::chrono::seconds limit = 10s) {
    return spooler.wait(id, std::chrono::steady_clock::now() + limit).value_or(cp::SpoolEntry{});
  }

  fs::path folder_;
};

TEST_F(HotFolderTest, ConsumerTakesPrintWithTicket) {
  Consumer consumer(folder_);
  cp::Spooler spooler(printer("?pickup_timeout_s=10"), options());
  spooler.start();
  const std::string body(300'000, 'v');
  const auto ticket = cp::make_ticket({.job_id = "job/1",
                                       .part_name = "bunny",
                                       .size_x_mm = 50,
                                       .size_y_mm = 40,
                                       .size_z_mm = 30,
                                       .layers = 295,
                                       .layer_mm = 0.102,
                                       .estimated_minutes = 89.4,
                                       .drying_minutes = 90,
                                       .params = {{"strength", 0.5}}});
  const auto entry = spooler.submit("job/1", "lab", write_file("bunny.wrl", body), ticket);
  const auto done = finish(spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::completed) << done.last_error;
  EXPECT_EQ(done.last_error, "moved to processed/");
  const auto taken = consumer.taken();
  ASSERT_EQ(taken.size(), 1u);
  EXPECT_EQ(taken[0].name, "job_1." + std::to_string(entry.id) + ".wrl");
  EXPECT_EQ(taken[0].size, body.size());
  ASSERT_TRUE(taken[0].ticket_present);  // the ticket is in place before the print appears
  EXPECT_EQ(taken[0].ticket["job_id"], "job/1");
  EXPECT_EQ(taken[0].ticket["layers"], 295);
  EXPECT_EQ(taken[0].ticket["size_mm"], nlohmann::json({50.0, 40.0, 30.0}));
  EXPECT_EQ(taken[0].ticket["spool_entry"], entry.id);
  EXPECT_TRUE(visible_files(folder_).empty());
}

TEST_F(HotFolderTest, WithoutPickupTimeoutDeliveryCompletes) {
  cp::Spooler spooler(printer(), options());
  spooler.start();
  const auto entry = spooler.submit("job-2", "lab", write_file("p.wrl", "#VRML V2.0 utf8\n"));
  EXPECT_EQ(finish(spooler, entry.id).state, cp::SpoolState::completed);
  const std::string base = "job-2." + std::to_string(entry.id);
  EXPECT_EQ(visible_files(folder_), (std::vector<std::string>{base + ".json", base + ".wrl"}));
  EXPECT_EQ(read_all(folder_ / (base + ".wrl")), "#VRML V2.0 utf8\n");
}

TEST_F(HotFolderTest, RejectionByFailedRenameFails) {
  Consumer consumer(folder_, /*reject=*/true);
  cp::Spooler spooler(printer("?pickup_timeout_s=10"), options());
  spooler.start();
  const auto done = finish(spooler, spooler.submit("job-3", "lab", write_file("p.wrl", "x")).id);
  EXPECT_EQ(done.state, cp::SpoolState::failed);
  EXPECT_NE(done.last_error.find(".failed"), std::string::npos) << done.last_error;
  EXPECT_EQ(done.attempts, 1);
}

TEST_F(HotFolderTest, MissingFolderIsRetriedUntilItIsBack) {
  fs::remove_all(folder_);
  cp::Spooler spooler(printer(), options());
  spooler.start();
  const auto entry = spooler.submit("job-4", "lab", write_file("p.wrl", "x"));
  // Offline while the folder is gone (a removed mount, an unplugged share).
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (spooler.printers().at(0).state != cp::PrinterState::offline &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(spooler.printers().at(0).state, cp::PrinterState::offline);
  EXPECT_NE(spooler.printers().at(0).last_error.find("is not there"), std::string::npos);
  fs::create_directories(folder_);
  const auto done = finish(spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::completed);
  EXPECT_GE(done.attempts, 2);
  EXPECT_EQ(visible_files(folder_).size(), 2u);
}

TEST_F(HotFolderTest, NotPickedUpInTimeIsWithdrawnAndRetried) {
  cp::Spooler spooler(printer("?pickup_timeout_s=1"), options());
  spooler.start();
  const auto entry = spooler.submit("job-5", "lab", write_file("p.wrl", "x"));
  // The first attempt times out after a second and withdraws its files; then a consumer
  // appears and the resend is taken, once.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (spooler.get(entry.id)->attempts < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  Consumer consumer(folder_);
  const auto done = finish(spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::completed) << done.last_error;
  EXPECT_EQ(consumer.taken().size(), 1u);
}

TEST_F(HotFolderTest, CancelWhileWaitingWithdrawsTheFile) {
  cp::Spooler spooler(printer("?pickup_timeout_s=30"), options());
  spooler.start();
  const auto entry = spooler.submit("job-6", "lab", write_file("p.wrl", "x"));
  ASSERT_TRUE(wait_for_visible_files(folder_, 2)) << "the print and its ticket never arrived";
  spooler.cancel(entry.id);
  const auto done = finish(spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::canceled);
  EXPECT_TRUE(visible_files(folder_).empty());
}

TEST_F(HotFolderTest, ResendReplacesInsteadOfDoubling) {
  auto hot = backend();
  auto first = request("job-7", "first", 7);
  EXPECT_EQ(hot.send(first, {}).status, cp::SendStatus::ok);
  auto second = request("job-7", "second", 7);
  second.attempt = 2;
  EXPECT_EQ(hot.send(second, {}).status, cp::SendStatus::ok);
  EXPECT_EQ(visible_files(folder_), (std::vector<std::string>{"job-7.7.json", "job-7.7.wrl"}));
  EXPECT_EQ(read_all(folder_ / "job-7.7.wrl"), "second");
  // Once the consumer has it in processed/, a resend does not deliver it again.
  fs::create_directories(folder_ / "processed");
  fs::rename(folder_ / "job-7.7.wrl", folder_ / "processed" / "job-7.7.wrl");
  fs::remove(folder_ / "job-7.7.json");
  second.attempt = 3;
  EXPECT_EQ(hot.send(second, {}).status, cp::SendStatus::ok);
  EXPECT_TRUE(visible_files(folder_).empty());
}

// After a crash around the rename, the hidden temporary tells "never renamed" (send again)
// from "renamed and taken" (done): neither a double nor a lost print.
TEST_F(HotFolderTest, RecoveryAfterHandoverNeitherDoublesNorLoses) {
  auto hot = backend();
  auto before_rename = request("job-8", "print", 8);
  before_rename.attempt = 2;
  before_rename.handover_started = true;
  std::ofstream(folder_ / ".job-8.8.wrl.tmp-dead") << "pri";  // what the killed attempt left
  const auto resent = hot.send(before_rename, {});
  EXPECT_EQ(resent.status, cp::SendStatus::ok) << resent.message;
  EXPECT_EQ(visible_files(folder_), (std::vector<std::string>{"job-8.8.json", "job-8.8.wrl"}));
  EXPECT_EQ(read_all(folder_ / "job-8.8.wrl"), "print");
  EXPECT_FALSE(fs::exists(folder_ / ".job-8.8.wrl.tmp-dead"));

  auto after_rename = request("job-9", "print", 9);  // renamed, then taken by a deleting consumer
  after_rename.attempt = 2;
  after_rename.handover_started = true;
  const auto taken = hot.send(after_rename, {});
  EXPECT_EQ(taken.status, cp::SendStatus::ok);
  EXPECT_EQ(taken.message, "taken by the consumer on an earlier attempt");
  EXPECT_FALSE(fs::exists(folder_ / "job-9.9.wrl"));  // not written a second time
}

TEST_F(HotFolderTest, UnreadablePrintFileFails) {
  auto missing = request("j", "");
  missing.print_file = dir_ / "missing.wrl";
  const auto outcome = backend().send(missing, {});
  EXPECT_EQ(outcome.status, cp::SendStatus::failed);
  EXPECT_TRUE(visible_files(folder_).empty());
}

TEST_F(HotFolderTest, PermissionDeniedFailsWithTheOsError) {
  if (::geteuid() == 0) GTEST_SKIP() << "root bypasses directory permissions";
  fs::permissions(folder_, fs::perms::owner_read | fs::perms::owner_exec);
  const auto outcome = backend().send(request("j", "x"), {});
  fs::permissions(folder_, fs::perms::owner_all);
  EXPECT_EQ(outcome.status, cp::SendStatus::failed);
  EXPECT_NE(outcome.message.find("Permission denied"), std::string::npos) << outcome.message;
  EXPECT_TRUE(visible_files(folder_).empty());
}

// Disk full: a hot folder on a 256 KiB tmpfs (where the test may mount one) and a 1 MB print.
TEST_F(HotFolderTest, DiskFullFailsWithTheOsErrorAndLeavesNothing) {
  if (::mount("tmpfs", folder_.c_str(), "tmpfs", 0, "size=256k") != 0) {
    GTEST_SKIP() << "cannot mount a small tmpfs here: " << std::strerror(errno);
  }
  struct Unmount {
    fs::path at;
    ~Unmount() { ::umount2(at.c_str(), MNT_DETACH); }
  } unmount{folder_};
  const auto outcome = backend().send(request("big", std::string(1'000'000, 'b')), {});
  EXPECT_EQ(outcome.status, cp::SendStatus::failed);
  EXPECT_NE(outcome.message.find("No space left on device"), std::string::npos) << outcome.message;
  EXPECT_TRUE(fs::is_empty(folder_)) << "no visible or hidden leftovers";
}

// A writer killed -9 between writing and renaming leaves no visible file, and the restarted
// spool delivers the print exactly once.
TEST_F(HotFolderTest, CrashBetweenWriteAndRenameThenExactlyOnce) {
  const auto print_file = write_file("part.wrl", std::string(2'000'000, 'p'));
  int seam[2];
  ASSERT_EQ(::pipe(seam), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(seam[0]);
    try {
      cp::HotFolderOptions hot;
      hot.before_rename = [&](const fs::path&) {
        const char ready = 'x';
        (void)!::write(seam[1], &ready, 1);
        for (;;) ::pause();  // wait here for the parent's SIGKILL
      };
      cp::Spooler spooler(printer(), options(hot));
      spooler.submit("job-crash", "lab", print_file);
      spooler.start();
      ::sleep(30);
    } catch (...) {
    }
    ::_exit(1);
  }
  ::close(seam[1]);
  pollfd ready{seam[0], POLLIN, 0};
  const int polled = ::poll(&ready, 1, 20'000);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(seam[0]);
  ASSERT_EQ(polled, 1) << "the child never reached the seam";
  ASSERT_TRUE(WIFSIGNALED(status));

  EXPECT_TRUE(visible_files(folder_).empty());  // only hidden temporaries, if anything

  Consumer consumer(folder_);
  cp::Spooler spooler(printer("?pickup_timeout_s=10"), options());
  const auto entries = spooler.list();
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].state, cp::SpoolState::sending);  // as the crash left it
  {
    // The hand-over was recorded before the kill, so recovery relies on the hidden temporary.
    countershade::sqlite::Database db(dir_ / "spool.db");
    auto q = db.prepare("SELECT delivered_ms FROM spool_entries");
    ASSERT_TRUE(q.step());
    EXPECT_FALSE(q.is_null(0));
  }
  spooler.start();
  const auto done = finish(spooler, entries[0].id);
  EXPECT_EQ(done.state, cp::SpoolState::completed) << done.last_error;
  EXPECT_EQ(done.attempts, 2);
  spooler.stop();
  std::this_thread::sleep_for(50ms);  // give a double, if there were one, time to show
  const auto taken = consumer.taken();
  ASSERT_EQ(taken.size(), 1u);
  EXPECT_EQ(taken[0].size, 2'000'000u);
  // The dead attempt's temporary was cleaned up.
  for (const auto& item : fs::directory_iterator(folder_)) {
    EXPECT_FALSE(item.is_regular_file()) << item.path();
  }
}

// While the hot folder is gone the entry is retried (never failed) with the printer offline;
// once the folder is back, a consumer takes the print exactly once, whole, with its ticket.
void expect_retried_while_gone_then_delivered_once(cp::Spooler& spooler, std::int64_t id,
                                                   const fs::path& folder,
                                                   std::size_t print_bytes) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while ((spooler.get(id)->attempts < 2 ||
          spooler.printers().at(0).state != cp::PrinterState::offline) &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  const auto waiting = spooler.get(id).value();
  EXPECT_FALSE(cp::is_final(waiting.state)) << waiting.last_error;
  EXPECT_GE(waiting.attempts, 2);
  EXPECT_EQ(spooler.printers().at(0).state, cp::PrinterState::offline);

  fs::create_directories(folder);
  Consumer consumer(folder);
  const auto done = spooler.wait(id, std::chrono::steady_clock::now() + 10s).value();
  EXPECT_EQ(done.state, cp::SpoolState::completed) << done.last_error;
  EXPECT_EQ(done.last_error, "moved to processed/");
  spooler.stop();
  const auto taken = consumer.taken();
  ASSERT_EQ(taken.size(), 1u);
  EXPECT_EQ(taken[0].size, print_bytes);
  EXPECT_TRUE(taken[0].ticket_present);
  EXPECT_TRUE(visible_files(folder).empty());
}

// The hot folder vanishes (a share unmounted, the folder deleted) while the print file is being
// written, just before its rename.
TEST_F(HotFolderTest, FolderRemovedDuringTheWriteIsRetriedAndDeliveredOnceBack) {
  std::atomic<bool> removed{false};
  cp::HotFolderOptions hot;
  hot.before_rename = [&](const fs::path&) {
    // First attempt only: the temporaries are written, the rename is next.
    if (!removed.exchange(true)) fs::remove_all(folder_);
  };
  cp::Spooler spooler(printer("?pickup_timeout_s=10"), options(hot));
  spooler.start();
  const std::string body(500'000, 'w');
  const auto entry = spooler.submit("job-gone", "lab", write_file("p.wrl", body));
  expect_retried_while_gone_then_delivered_once(spooler, entry.id, folder_, body.size());
  EXPECT_TRUE(removed);
}

// The folder vanishes while the print waits there for the consumer: the file went with the
// folder, which is not a pickup.
TEST_F(HotFolderTest, FolderRemovedWhileWaitingForPickupIsRetriedAndDeliveredOnceBack) {
  cp::Spooler spooler(printer("?pickup_timeout_s=30"), options());
  spooler.start();
  const std::string body(200'000, 'q');
  const auto entry = spooler.submit("job-unmounted", "lab", write_file("p.wrl", body));
  ASSERT_TRUE(wait_for_visible_files(folder_, 2)) << "the print and its ticket never arrived";
  fs::remove_all(folder_);
  expect_retried_while_gone_then_delivered_once(spooler, entry.id, folder_, body.size());
}

// A folder being removed loses its files a moment before the folder itself (rm -r, remove_all,
// an unmount under way). Seen in that moment, a missing print file must not read as a pickup:
// here the files go 300 ms before the folder, well inside the backend's settle time.
TEST_F(HotFolderTest, AFileGoneJustBeforeItsFolderIsNotAPickup) {
  cp::Spooler spooler(printer("?pickup_timeout_s=30"), options());
  spooler.start();
  const std::string body(100'000, 'r');
  const auto entry = spooler.submit("job-rm-r", "lab", write_file("p.wrl", body));
  ASSERT_TRUE(wait_for_visible_files(folder_, 2)) << "the print and its ticket never arrived";
  for (const std::string& name : visible_files(folder_)) fs::remove(folder_ / name);
  std::this_thread::sleep_for(300ms);
  fs::remove_all(folder_);
  expect_retried_while_gone_then_delivered_once(spooler, entry.id, folder_, body.size());
}

// A consumer that deletes the file instead of moving it to processed/ has taken it, once the
// folder is seen to stay.
TEST_F(HotFolderTest, AFileDeletedFromAFolderThatStaysIsTaken) {
  cp::Spooler spooler(printer("?pickup_timeout_s=30"), options());
  spooler.start();
  const auto entry = spooler.submit("job-deleted", "lab", write_file("p.wrl", "x"));
  ASSERT_TRUE(wait_for_visible_files(folder_, 2)) << "the print and its ticket never arrived";
  for (const std::string& name : visible_files(folder_)) fs::remove(folder_ / name);
  const auto done = finish(spooler, entry.id);
  EXPECT_EQ(done.state, cp::SpoolState::completed) << done.last_error;
  EXPECT_EQ(done.last_error, "taken by the consumer");
  EXPECT_EQ(done.attempts, 1);
}

}  // namespace
