// The printer spool on the PostgreSQL store (issue 17): two spoolers, as two api nodes, on one
// store's entries and one printer. Each node's hot folder is its own directory here (on a real
// site it is one shared folder), so that which node printed an entry is seen on disk: an entry
// printed twice would be in both.
//
// The node that holds the printer's lock prints everything submitted to either node. When the
// server terminates its session (pg_terminate_backend, as a database restart or a cut network
// would end it), the standby takes the lock over and prints from then on, and the first node
// stops printing until it holds the lock again: no entry printed twice, none lost.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <set>
#include <thread>

#include "printer/backends/backend.h"
#include "printer/spool/spooler.h"
#include "server/jobs/job_store.h"
#include "server/jobs/pg_spool_store.h"
#include "server/storage/pg_connection.h"
#include "server/storage/pg_printer_locks.h"
#include "support/pg_cluster.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;
namespace cp = countershade::printer;
using std::chrono::milliseconds;

// A printer that takes its time: a send lasts until it is told to stop (or 20 s), so that an
// entry can be canceled while it is being sent. Counts its sends and the stops it saw.
class SlowPrinter final : public cp::Backend {
 public:
  cp::SendOutcome send(const cp::SendRequest&, std::stop_token stop) override {
    ++sends;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!stop.stop_requested() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(milliseconds(5));
    }
    if (!stop.stop_requested()) return cp::SendOutcome::ok();
    ++stops;
    return cp::SendOutcome::canceled("stopped");
  }
  std::atomic<int> sends{0};
  std::atomic<int> stops{0};
};

// The spooler owns its backends; the test keeps the one they forward to.
class Forwarding final : public cp::Backend {
 public:
  explicit Forwarding(std::shared_ptr<cp::Backend> to) : to_(std::move(to)) {}
  cp::SendOutcome send(const cp::SendRequest& request, std::stop_token stop) override {
    return to_->send(request, std::move(stop));
  }

 private:
  std::shared_ptr<cp::Backend> to_;
};

class PgSpoolStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (PgCluster::shared() == nullptr) GTEST_SKIP() << PgCluster::missing_reason();
    url_ = PgCluster::shared()->fresh_schema_url();
    dir_ = make_temp_dir("pg-spool");
    std::ofstream(dir_ / "part.wrl") << "#VRML V2.0 utf8\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A node's spooler: printer "spool-lab" into the node's own folder.
  // user: another role than the cluster's postgres.
  std::unique_ptr<cp::Spooler> node(const std::string& name, const std::string& user = {},
                                    std::shared_ptr<cp::Backend> backend = {},
                                    milliseconds takeover_grace = milliseconds(500)) {
    fs::create_directories(dir_ / name);
    cp::SpoolerOptions options;
    auto url = url_;
    if (!user.empty()) url.replace(url.find("postgres@"), 8, user);
    options.store = server::open_pg_spool_store(url);
    options.idle_poll_interval = milliseconds(50);
    options.drive_check_interval = milliseconds(100);
    options.takeover_grace = takeover_grace;
    options.database_retry_interval = milliseconds(100);
    if (backend) {
      options.backend_factory = [backend](const cp::PrinterConfig&) {
        return std::make_unique<Forwarding>(backend);
      };
    }
    auto spooler = std::make_unique<cp::Spooler>(
        std::vector{cp::parse_printer_argument("spool-lab=hotfolder:" + (dir_ / name).string())},
        std::move(options));
    spooler->start();
    return spooler;
  }

  // Entries whose print is in a node's folder.
  std::set<std::int64_t> printed_by(const std::string& name) const {
    std::set<std::int64_t> ids;
    for (const auto& file : fs::directory_iterator(dir_ / name)) {
      if (file.path().extension() != ".wrl") continue;
      const auto stem = file.path().stem().string();  // <job>.<entry>
      ids.insert(std::stoll(stem.substr(stem.rfind('.') + 1)));
    }
    return ids;
  }

  cp::SpoolEntry wait_final(const cp::Spooler& spooler, std::int64_t id) const {
    const auto entry =
        spooler.wait(id, std::chrono::steady_clock::now() + std::chrono::seconds(20));
    EXPECT_TRUE(entry && cp::is_final(entry->state)) << "entry " << id;
    return entry.value_or(cp::SpoolEntry{});
  }

  std::string url_;
  fs::path dir_;
};

// The backend pid of the session holding the printer's lock; 0 if none.
int lock_holder(pg::Connection& connection, const std::string& printer) {
  const auto rows = connection.exec(
      "SELECT pid FROM pg_locks WHERE locktype = 'advisory' AND granted"
      " AND classid = $1::int4::oid AND objid = $2::int4::oid AND objsubid = 2",
      {pg::kPrinterLockClass, pg::printer_lock_key(printer)});
  return rows.rows() == 1 ? static_cast<int>(rows.int64(0, 0)) : 0;
}

TEST_F(PgSpoolStoreTest, BothNodesSeeOneSpoolAndOneSubmitPerJobAndPrinter) {
  const auto a = node("a");
  const auto b = node("b");
  const auto entry = a->submit("job-1", "spool-lab", dir_ / "part.wrl");
  // The same job's active print on the same printer, submitted at the other node: the same entry.
  EXPECT_EQ(b->submit("job-1", "spool-lab", dir_ / "part.wrl").id, entry.id);
  EXPECT_EQ(wait_final(*b, entry.id).state, cp::SpoolState::completed);
  ASSERT_EQ(b->list().size(), 1u);
  EXPECT_EQ(a->list()[0].id, entry.id);
  EXPECT_EQ(printed_by("a").size() + printed_by("b").size(), 1u);
  // A pending entry canceled at the node that does not drive the printer ends canceled.
  const auto holder = printed_by("a").empty() ? b.get() : a.get();
  const auto standby = holder == a.get() ? b.get() : a.get();
  holder->stop();
  const auto second = standby->submit("job-2", "spool-lab", dir_ / "part.wrl");
  EXPECT_EQ(standby->cancel(second.id).state, cp::SpoolState::canceled);
  EXPECT_THROW(standby->cancel(second.id), cp::SpoolConflict);
}

TEST_F(PgSpoolStoreTest, ACancelAskedAtTheOtherNodeStopsTheSendUnderWay) {
  const auto printer_a = std::make_shared<SlowPrinter>();
  const auto printer_b = std::make_shared<SlowPrinter>();
  const auto a = node("a", {}, printer_a);
  const auto b = node("b", {}, printer_b);
  const auto entry = b->submit("job-1", "spool-lab", dir_ / "part.wrl");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (printer_a->sends + printer_b->sends == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_EQ(printer_a->sends + printer_b->sends, 1) << "no node sent the entry";
  // Canceled at the node that does not send it.
  const bool a_sends = printer_a->sends == 1;
  auto& other = a_sends ? *b : *a;
  const auto& sending = a_sends ? *printer_a : *printer_b;
  ASSERT_EQ(other.get(entry.id)->state, cp::SpoolState::sending);
  const auto asked = std::chrono::steady_clock::now();
  EXPECT_TRUE(other.cancel(entry.id).cancel_requested);
  const auto done = wait_final(other, entry.id);
  const auto took =
      std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() - asked);
  EXPECT_EQ(done.state, cp::SpoolState::canceled);
  EXPECT_EQ(sending.stops, 1) << "the send under way was not stopped";
  EXPECT_EQ(printer_a->sends + printer_b->sends, 1) << "sent again";
  // Within the sender's check interval (100 ms here), far below the send's 20 s.
  EXPECT_LT(took.count(), 5'000);
  std::cout << "a cancel at the other node: the send stopped and the entry canceled "
            << took.count() << " ms after it (checks every 100 ms)\n";
}

TEST_F(PgSpoolStoreTest, AnAutomaticPrintSubmittedByBothNodesIsPrintedOnce) {
  // Both api nodes hear of a job's success. The first one's print may be completed before the
  // second submits it: submitted once, it is still the one entry.
  const auto a = node("a");
  const auto b = node("b");
  using Resubmit = cp::Spooler::Resubmit;
  const auto first = a->submit("job-1", "spool-lab", dir_ / "part.wrl", {}, Resubmit::once);
  ASSERT_EQ(wait_final(*a, first.id).state, cp::SpoolState::completed);
  const auto second = b->submit("job-1", "spool-lab", dir_ / "part.wrl", {}, Resubmit::once);
  EXPECT_EQ(second.id, first.id);
  EXPECT_EQ(second.state, cp::SpoolState::completed);
  EXPECT_EQ(b->list().size(), 1u);
  EXPECT_EQ(printed_by("a").size() + printed_by("b").size(), 1u);
}

// The takeover grace is for an earlier holder still sending: with nothing left sending, a node
// drives the printer as soon as it holds it; with an entry a dead node left sending, it waits
// the grace before sending that entry again.
TEST_F(PgSpoolStoreTest, TheTakeoverGraceAppliesOnlyToWhatWasLeftSending) {
  const auto grace = milliseconds(3000);
  {
    auto started = std::chrono::steady_clock::now();
    const auto fresh = node("fresh", {}, {}, grace);
    const auto id = fresh->submit("job-fresh", "spool-lab", dir_ / "part.wrl").id;
    EXPECT_EQ(wait_final(*fresh, id).state, cp::SpoolState::completed);
    EXPECT_LT(std::chrono::steady_clock::now() - started, grace) << "nothing was left sending";
  }
  // A node that claimed an entry and died while sending it (its session ends with the store).
  std::int64_t left = 0;
  {
    const auto dead = server::open_pg_spool_store(url_);
    ASSERT_TRUE(dead->try_drive("spool-lab"));
    left = dead->submit({.job_id = "job-left",
                         .printer = "spool-lab",
                         .print_file = dir_ / "part.wrl",
                         .ticket = "{}",
                         .now_ms = server::now_ms()},
                        10);
    const auto head = dead->pending_head("spool-lab");
    ASSERT_TRUE(head);
    ASSERT_TRUE(dead->claim(*head, server::now_ms()));
    ASSERT_EQ(dead->load(left)->entry.state, cp::SpoolState::sending);
  }
  const auto started = std::chrono::steady_clock::now();
  const auto standby = node("standby", {}, {}, grace);
  EXPECT_EQ(wait_final(*standby, left).state, cp::SpoolState::completed);
  EXPECT_GE(std::chrono::steady_clock::now() - started, grace) << "sent again before the grace";
  EXPECT_EQ(printed_by("standby"), std::set<std::int64_t>{left});
}

TEST_F(PgSpoolStoreTest, ALockHolderCutOffStopsPrintingAndTheStandbyTakesOverOnce) {
  // Node a logs in as its own role, so that the test can keep it from reconnecting (as a cut
  // network would) once the server has ended its session.
  pg::Connection admin(url_);
  admin.execute(
      "DO $$ BEGIN CREATE ROLE spool_node_a SUPERUSER; EXCEPTION WHEN duplicate_object THEN"
      " NULL; END $$; ALTER ROLE spool_node_a LOGIN");
  const auto a = node("a", "spool_node_a");
  const auto holder = [&] { return lock_holder(admin, "spool-lab"); };
  // One sample per look: pg_terminate_backend returns before the backend is gone, so two
  // reads in one condition could see the old holder, then none, and return "none".
  const auto wait_for_holder = [&](int other_than) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    int seen = holder();
    while ((seen == 0 || seen == other_than) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(milliseconds(10));
      seen = holder();
    }
    return seen;
  };
  const int first_holder = wait_for_holder(0);
  ASSERT_NE(first_holder, 0);
  auto b = node("b");  // stands by: the lock is a's

  // Entries submitted at both nodes while a holds the printer: printed by a.
  const auto submit = [&](cp::Spooler& at, int i) {
    return at.submit("job-" + std::to_string(i), "spool-lab", dir_ / "part.wrl").id;
  };
  std::vector<std::int64_t> before;
  for (int i = 0; i < 10; ++i) before.push_back(submit(i % 2 == 0 ? *a : *b, i));
  // a drives the printer once it has held the lock for the takeover grace.
  EXPECT_EQ(wait_final(*a, before[2]).state, cp::SpoolState::completed);
  // The server ends a's session while entries are still being printed, and a cannot log in
  // again: b takes the lock over and prints the rest.
  admin.exec("ALTER ROLE spool_node_a NOLOGIN");
  admin.exec("SELECT pg_terminate_backend($1)", {first_holder});
  const int second_holder = wait_for_holder(first_holder);
  ASSERT_NE(second_holder, 0);
  ASSERT_NE(second_holder, first_holder);
  std::vector<std::int64_t> after;
  for (int i = 10; i < 20; ++i) after.push_back(submit(*b, i));
  for (const auto id : before) EXPECT_EQ(wait_final(*b, id).state, cp::SpoolState::completed);
  for (const auto id : after) EXPECT_EQ(wait_final(*b, id).state, cp::SpoolState::completed);
  const auto printed_by_a = printed_by("a");

  // a may log in again: its new session finds the lock taken, and a stays a standby.
  admin.exec("ALTER ROLE spool_node_a LOGIN");
  for (int i = 20; i < 30; ++i) after.push_back(submit(i % 2 == 0 ? *a : *b, i));
  for (const auto id : after) EXPECT_EQ(wait_final(*a, id).state, cp::SpoolState::completed);

  const auto final_a = printed_by("a");
  const auto final_b = printed_by("b");
  EXPECT_EQ(final_a, printed_by_a) << "a printed after it lost the printer";
  for (const auto id : after) EXPECT_TRUE(final_b.contains(id)) << "entry " << id;
  // The one entry a may have been sending when it was cut off is b's to send again (a could
  // not record its outcome): into the same name of the one hot folder of a real site, which
  // replaces the file. Any other entry in both folders would be printed twice.
  std::size_t resent = 0;
  for (const auto id : final_a) {
    if (!final_b.contains(id)) continue;
    const auto entry = b->get(id).value();
    EXPECT_EQ(entry.attempts, 2) << "entry " << id << " was not a's cut-off attempt";
    ++resent;
  }
  EXPECT_LE(resent, 1u) << "entries printed by both nodes";
  EXPECT_EQ(final_a.size() + final_b.size() - resent, before.size() + after.size());
  EXPECT_GT(final_a.size(), 0u) << "a printed nothing before it was cut off";
  EXPECT_EQ(holder(), second_holder);

  // b stops (its node ends): a takes the printer again on its new session.
  b.reset();
  const auto last = submit(*a, 30);
  EXPECT_EQ(wait_final(*a, last).state, cp::SpoolState::completed);
  EXPECT_TRUE(printed_by("a").contains(last));
  std::cout << "printed by a " << final_a.size() << " (before the cut), by b " << final_b.size()
            << ", resent by b after the cut " << resent << "\n";
}

}  // namespace
}  // namespace countershade::testing
