// The chaos test of several nodes (issue 17): one API node and three worker nodes (the real
// countershade-server, as processes on loopback) share a PostgreSQL store and a data dir; the
// API node drives a hot-folder printer. 60 jobs of four mesh sizes are uploaded, a third of
// them with a print request, while a random busy worker is disrupted every 1 to 2 s: two
// times in three kill -9 and a restart, else a stall (SIGSTOP for twice its lease, then SIGCONT),
// which makes a stale attempt that comes back after another worker took its job over. The API
// node is killed (-9) and restarted once. An event stream opened at the API node follows each
// job, resumed with Last-Event-ID on the new node.
//
// Checked at the end: every job in the store (those a client got 201 for, and any whose 201 the
// API node's kill swallowed) ended succeeded exactly once, its attempts the number of its runs;
// its results are whole and are the committing attempt's (report.json is the report in the row,
// which differs from run to run by its seconds), so no stale attempt overwrote them; no attempt
// folder or temporary is left; every print reached the hot folder exactly once; every stream
// saw the job's state events, in order, exactly as the store has them. The figures are printed.
// CHAOS_SEED picks another random run.
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/jobs/pg_job_store.h"
#include "server/storage/pg_connection.h"
#include "support/job_results.h"
#include "support/pg_cluster.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;

constexpr int kJobs = 60;
constexpr int kWorkers = 3;
constexpr int kMaxDisruptions = 16;
constexpr int kLeaseSeconds = 2;
constexpr milliseconds kStall{2 * kLeaseSeconds * 1000};
constexpr const char* kPrinter = "chaos";

struct Accepted {
  std::string id;
  bool print = false;
};

/// Plays the printer's watcher: moves every visible file out of the hot folder into
/// processed/ under a new name (so a second delivery cannot hide under the first's name) and
/// counts the print files by the job id that starts their name.
class HotFolderConsumer {
 public:
  explicit HotFolderConsumer(fs::path folder) : folder_(std::move(folder)) {
    fs::create_directories(folder_ / "processed");
    thread_ = std::jthread([this](const std::stop_token& stop) {
      while (!stop.stop_requested()) {
        take_once();
        std::this_thread::sleep_for(milliseconds(20));
      }
    });
  }
  std::map<std::string, int> deliveries() {
    std::lock_guard lock(mutex_);
    return deliveries_;
  }

 private:
  void take_once() {
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(folder_, error)) {
      const auto name = entry.path().filename().string();
      if (name.starts_with(".") || name.ends_with(".failed") || !entry.is_regular_file()) continue;
      fs::rename(entry.path(), folder_ / "processed" / (name + "." + std::to_string(++taken_)),
                 error);
      if (error || !name.ends_with(".wrl")) continue;
      std::lock_guard lock(mutex_);
      ++deliveries_[name.substr(0, name.find('.'))];
    }
  }

  fs::path folder_;
  int taken_ = 0;
  std::mutex mutex_;
  std::map<std::string, int> deliveries_;
  std::jthread thread_;
};

/// A job's event stream at the API node, read until its terminal state; cut by the API node's
/// kill, it is opened again on the node that replaced it, from the last state event seen.
class StreamFollower {
 public:
  StreamFollower(std::string id, const std::atomic<std::uint16_t>& api_port, Clock::time_point end)
      : id_(std::move(id)) {
    thread_ = std::jthread([this, &api_port, end] { follow(api_port, end); });
  }
  void join() { thread_.join(); }
  const std::string& id() const { return id_; }
  /// (event id, state) of the state events received, in arrival order.
  const std::vector<std::pair<std::uint64_t, std::string>>& states() const { return states_; }
  int reopened() const { return reopened_; }

 private:
  void follow(const std::atomic<std::uint16_t>& api_port, Clock::time_point end) {
    while (Clock::now() < end) {
      std::map<std::string, std::string> headers;
      if (!states_.empty()) headers["Last-Event-ID"] = std::to_string(states_.back().first);
      EventsRead read;
      try {
        read = read_events_until_cut(api_port.load(), "/api/v1/jobs/" + id_ + "/events", headers,
                                     seconds(120));
      } catch (const std::exception&) {
        read.cut = true;  // answered, but not with a stream (the node was starting)
      }
      for (const auto& event : read.events) {
        if (event.event == "state") {
          states_.emplace_back(std::stoull(event.id), event.data["state"].get<std::string>());
        }
      }
      if (!states_.empty() && states_.back().second == "succeeded") return;
      ++reopened_;
      std::this_thread::sleep_for(milliseconds(100));
    }
  }

  std::string id_;
  std::vector<std::pair<std::uint64_t, std::string>> states_;
  int reopened_ = 0;
  std::jthread thread_;
};

class StoreChaosTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (PgCluster::shared() == nullptr) GTEST_SKIP() << PgCluster::missing_reason();
    url_ = PgCluster::shared()->fresh_schema_url();
    dir_ = make_temp_dir("store-chaos");
    fs::create_directories(dir_ / "logs");
    std::ofstream(dir_ / "lease.json")
        << "{\"lease_seconds\": " << kLeaseSeconds << ", \"heartbeat_seconds\": 1}";
    const char* seed = std::getenv("CHAOS_SEED");
    seed_ = seed != nullptr ? std::stoul(seed) : 1;
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  std::unique_ptr<ChildServer> node(const std::string& role, const std::string& log_name) {
    std::vector<std::string> args{"--store", url_,       "--role",
                                  role,      "--config", (dir_ / "lease.json").string()};
    if (role == "api") {
      args.insert(args.end(),
                  {"--printer", std::string(kPrinter) + "=hotfolder:" + (dir_ / "hot").string()});
    }
    return std::make_unique<ChildServer>(dir_ / "data", args, dir_ / "logs" / log_name);
  }

  std::string url_;
  fs::path dir_;
  unsigned seed_ = 1;
};

/// Uploads the jobs one by one at the API node of the moment; an upload the node's kill cut
/// off is sent again (its first copy may have been stored all the same: the store's list
/// shows it).
class Submitter {
 public:
  /// `on_accepted` runs on the submitter's thread, as soon as a job is answered 201.
  Submitter(const std::atomic<std::uint16_t>& api_port, Clock::time_point end,
            std::function<void(const Accepted&)> on_accepted)
      : on_accepted_(std::move(on_accepted)) {
    thread_ = std::jthread([this, &api_port, end] { submit_all(api_port, end); });
  }
  void join() { thread_.join(); }
  bool done() const { return done_; }
  std::vector<Accepted> accepted() {
    std::lock_guard lock(mutex_);
    return accepted_;
  }
  int unanswered() const { return unanswered_; }

 private:
  void submit_all(const std::atomic<std::uint16_t>& api_port, Clock::time_point end) {
    for (int i = 0; i < kJobs && Clock::now() < end; ++i) {
      // Four sizes (2562 to 163842 vertices, 40 ms to a few seconds of work each) and two ray
      // counts: the workers keep a backlog, so that kills find jobs running. A third print.
      static const std::array<std::string, 4> meshes{sphere_ply(4), sphere_ply(5), sphere_ply(6),
                                                     sphere_ply(7)};
      const auto& mesh = meshes[i % 4];
      const bool print = i % 3 == 0;
      const std::string params =
          std::string("%7B%22rays%22%3A") + (i % 2 == 0 ? "64" : "128") +
          (print ? "%2C%22print%22%3A%7B%22printer%22%3A%22chaos%22%7D" : "") + "%7D";
      while (Clock::now() < end) {
        try {
          const auto created =
              upload_raw(api_port.load(), mesh, "?filename=part.ply&params=" + params);
          if (created.status == 201u) {
            const Accepted job{created.json()["id"].get<std::string>(), print};
            on_accepted_(job);
            std::lock_guard lock(mutex_);
            accepted_.push_back(job);
            break;
          }
        } catch (const std::exception&) {
          ++unanswered_;  // the API node is down or was killed under the upload
        }
        std::this_thread::sleep_for(milliseconds(100));
      }
      std::this_thread::sleep_for(milliseconds(150));
    }
    done_ = true;
  }

  const std::function<void(const Accepted&)> on_accepted_;
  std::mutex mutex_;
  std::vector<Accepted> accepted_;
  std::atomic<int> unanswered_{0};
  std::atomic<bool> done_{false};
  std::jthread thread_;
};

struct JobRow {
  std::string state;
  std::int64_t attempts = 0;
};

std::map<std::string, JobRow> job_rows(pg::Connection& store) {
  std::map<std::string, JobRow> rows;
  const auto result = store.exec("SELECT id, state, attempts FROM jobs");
  for (int i = 0; i < result.rows(); ++i) {
    rows[result.text(i, 0)] = {result.text(i, 1), result.int64(i, 2)};
  }
  return rows;
}

/// The indexes of the workers that hold a running job's lease ("host:pid").
std::vector<int> busy_workers(pg::Connection& store,
                              const std::vector<std::unique_ptr<ChildServer>>& workers) {
  std::set<int> pids;
  const auto owners = store.exec(
      "SELECT lease_owner FROM jobs WHERE state = 'running' AND lease_owner IS NOT NULL");
  for (int i = 0; i < owners.rows(); ++i) {
    const auto owner = owners.text(i, 0);
    pids.insert(std::stoi(owner.substr(owner.rfind(':') + 1)));
  }
  std::vector<int> busy;
  for (int i = 0; i < static_cast<int>(workers.size()); ++i) {
    if (pids.contains(workers[i]->pid())) busy.push_back(i);
  }
  return busy;
}

/// How many of the worker logs' lines name `event` (event=...).
int logged(const fs::path& logs, const std::string& event) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(logs)) {
    std::ifstream in(entry.path());
    for (std::string line; std::getline(in, line);) {
      count += line.find(" event=" + event + " ") != std::string::npos ||
               line.ends_with(" event=" + event);
    }
  }
  return count;
}

/// Files a kill may leave and a later start or attempt must clean: attempt folders,
/// AtomicFile's .NAME.tmp-XXXXXX, upload parts.
std::vector<fs::path> leftovers(const fs::path& data_dir) {
  std::vector<fs::path> found;
  for (const auto& entry : fs::recursive_directory_iterator(data_dir)) {
    const auto name = entry.path().filename().string();
    if (name.starts_with("attempt-") || name.find(".tmp-") != std::string::npos ||
        name.ends_with(".part")) {
      found.push_back(entry.path());
    }
  }
  return found;
}

TEST_F(StoreChaosTest, SixtyJobsThroughWorkerKillsStallsAndAnApiRestart) {
  const auto started = Clock::now();
  const auto end = started + seconds(150);
  HotFolderConsumer consumer(dir_ / "hot");
  auto api = node("api", "api.log");
  std::atomic<std::uint16_t> api_port{api->port()};
  std::vector<std::unique_ptr<ChildServer>> workers;
  workers.reserve(kWorkers);
  for (int i = 0; i < kWorkers; ++i) {
    workers.push_back(node("worker", "worker-" + std::to_string(i) + ".log"));
  }

  // Each job's stream is opened as soon as the job is accepted, before it runs.
  std::vector<std::unique_ptr<StreamFollower>> followers;
  std::mutex followers_mutex;
  Submitter submitter(api_port, end, [&](const Accepted& job) {
    std::lock_guard lock(followers_mutex);
    followers.push_back(std::make_unique<StreamFollower>(job.id, api_port, end));
  });

  // The disruptions, until every job is submitted and finished (or there were enough).
  pg::Connection store(url_);
  std::mt19937 rng(seed_);
  int kills = 0;
  int kills_mid_job = 0;
  int stalls = 0;
  int stalls_mid_job = 0;
  bool api_restarted = false;
  const auto unfinished = [&] {
    return store.exec("SELECT count(*) FROM jobs WHERE state IN ('queued', 'running')").int64(0, 0);
  };
  for (int disruption = 0; disruption < kMaxDisruptions && Clock::now() < end; ++disruption) {
    std::this_thread::sleep_for(milliseconds(std::uniform_int_distribution(1000, 2000)(rng)));
    if (submitter.done() && unfinished() == 0) break;
    if (!api_restarted && Clock::now() - started > seconds(8)) {
      api->kill_now();
      api = node("api", "api.log");
      api_port = api->port();
      api_restarted = true;
      continue;
    }
    // A random worker of those running a job, or of all when none is.
    const auto busy = busy_workers(store, workers);
    const bool mid_job = !busy.empty();
    const int chosen =
        mid_job ? busy[std::uniform_int_distribution<std::size_t>(0, busy.size() - 1)(rng)]
                : std::uniform_int_distribution(0, kWorkers - 1)(rng);
    auto& worker = workers[chosen];
    const int pid = worker->pid();
    if ((kills + stalls) % 3 == 1) {
      ::kill(pid, SIGSTOP);
      std::this_thread::sleep_for(kStall);
      ::kill(pid, SIGCONT);
      ++stalls;
      stalls_mid_job += mid_job;
      continue;
    }
    kills_mid_job += mid_job;
    worker->kill_now();
    ++kills;
    worker = node("worker", "worker-" + std::to_string(chosen) + ".log");
  }
  submitter.join();
  while (Clock::now() < end && unfinished() > 0) std::this_thread::sleep_for(milliseconds(100));
  for (auto& follower : followers) follower->join();

  // Every job the store has ended succeeded exactly once, its attempts its runs.
  const auto accepted = submitter.accepted();
  ASSERT_EQ(accepted.size(), static_cast<std::size_t>(kJobs)) << "not every job was accepted";
  server::PgJobStore reader(url_);
  const auto rows = job_rows(store);
  int succeeded = 0;
  int doubled = 0;
  int reruns = 0;
  int bad_results = 0;
  for (const auto& [id, row] : rows) {
    const auto events = reader.events_after(id, 0);
    int runs = 0;
    int successes = 0;
    for (const auto& event : events) {
      runs += event.state == api::JobState::running;
      successes += event.state == api::JobState::succeeded;
    }
    EXPECT_EQ(row.state, "succeeded") << id;
    EXPECT_EQ(successes, 1) << id;
    EXPECT_EQ(events.back().state, api::JobState::succeeded) << id;
    EXPECT_EQ(row.attempts, runs) << id;
    succeeded += row.state == "succeeded" && successes == 1;
    doubled += successes > 1;
    reruns += static_cast<int>(row.attempts) - 1;
    if (row.state != "succeeded") continue;
    const auto problem = result_problem(api->port(), id, reader.find(id)->report, dir_.string());
    EXPECT_EQ(problem, "") << id;
    bad_results += !problem.empty();
  }
  for (const auto& job : accepted) EXPECT_TRUE(rows.contains(job.id)) << job.id;
  const auto left = leftovers(dir_ / "data");
  for (const auto& path : left) ADD_FAILURE() << "left behind: " << path;

  // Every print reached the hot folder once.
  std::set<std::string> printed;
  for (const auto& job : accepted) {
    if (job.print) printed.insert(job.id);
  }
  auto deliveries = consumer.deliveries();
  while (Clock::now() < end + seconds(20) &&
         std::ranges::any_of(printed, [&](const auto& id) { return !deliveries.contains(id); })) {
    std::this_thread::sleep_for(milliseconds(100));
    deliveries = consumer.deliveries();
  }
  std::this_thread::sleep_for(seconds(1));  // a late duplicate would arrive now
  deliveries = consumer.deliveries();
  int lost_prints = 0;
  int doubled_prints = 0;
  int delivered = 0;
  for (const auto& id : printed) {
    const int count = deliveries.contains(id) ? deliveries[id] : 0;
    EXPECT_EQ(count, 1) << "job " << id << "'s print was delivered " << count << " times";
    lost_prints += count == 0;
    doubled_prints += count > 1;
  }
  for (const auto& [id, count] : deliveries) {
    delivered += count;
    EXPECT_TRUE(printed.contains(id)) << "job " << id << " printed without a print request";
  }

  // Each stream saw the job's state events in order, exactly as the store has them.
  int streams_in_order = 0;
  int reopened = 0;
  for (const auto& follower : followers) {
    std::vector<std::pair<std::uint64_t, std::string>> stored;
    for (const auto& event : reader.events_after(follower->id(), 0)) {
      stored.emplace_back(event.id, std::string(api::to_string(event.state)));
    }
    EXPECT_EQ(follower->states(), stored) << "the stream of " << follower->id();
    streams_in_order += follower->states() == stored;
    reopened += follower->reopened();
  }

  const int lost = static_cast<int>(rows.size()) - succeeded - doubled;
  const int fenced = logged(dir_ / "logs", "commit_refused") + logged(dir_ / "logs", "lease_lost");
  std::printf(
      "store chaos (seed %u): %d jobs accepted, %zu in the store (%zu whose 201 was lost in the "
      "API kill; %d uploads sent again), succeeded once %d, lost %d, doubled %d; worker kills "
      "%d (%d mid-job), stalls %d (%d mid-job), API restarts %d; reruns %d, stale attempts fenced "
      "%d "
      "(commits refused %d, runs stopped on a lost lease %d), bad results %d, leftovers %zu; "
      "prints %zu, delivered %d, lost %d, doubled %d; streams %zu, in order %d, reopened %d; "
      "%.0f s\n",
      seed_, kJobs, rows.size(), rows.size() - accepted.size(), submitter.unanswered(), succeeded,
      lost, doubled, kills, kills_mid_job, stalls, stalls_mid_job, api_restarted ? 1 : 0, reruns,
      fenced, logged(dir_ / "logs", "commit_refused"), logged(dir_ / "logs", "lease_lost"),
      bad_results, left.size(), printed.size(), delivered, lost_prints, doubled_prints,
      followers.size(), streams_in_order, reopened,
      std::chrono::duration<double>(Clock::now() - started).count());
  EXPECT_TRUE(api_restarted);
  EXPECT_GT(reopened, 0) << "no stream was cut by the API node's restart";
  EXPECT_GT(kills_mid_job, 0) << "no kill hit a running job";
  // A stalled worker's attempt came back after its job was requeued: it was refused.
  if (stalls_mid_job > 0) {
    EXPECT_GT(fenced, 0) << "no stale attempt was seen fenced";
  }
}

}  // namespace
}  // namespace countershade::testing
