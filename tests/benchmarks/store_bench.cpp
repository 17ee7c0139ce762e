// The PostgreSQL store's worker loop (issue 17) on a throwaway local cluster
// (tests/server/support/pg_cluster.h), with a run that does nothing, so that what is measured is
// the queue: claim, NOTIFY, fenced commit with the rename of an empty result folder.
// - claim latency: one idle worker, one job queued at a time; from the insert's call to the
//   run's start (insert, commit, NOTIFY, claim); p50, p99 and max over the jobs;
// - throughput: W workers (each on its own connections, as separate nodes), N jobs queued at
//   once; jobs finished per second.
// - cost per job against SQLite: one thread, the same tiny jobs through the JobStore interface
//   (insert, queued -> running, running -> succeeded with a report, find), on the PostgreSQL
//   store and on the SQLite one (synchronous=FULL) in the temporary folder and in /dev/shm;
//   the cluster runs with fsync off, so the /dev/shm figure (fsync nearly free) is the like one.
// Prints a table; no pass or fail.
// Usage: store_bench [latency_jobs=200] [throughput_jobs=1000] [cost_jobs=500]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/jobs/sqlite_job_store.h"
#include "server/jobs/store_worker.h"
#include "server/log.h"
#include "server/support/pg_cluster.h"
#include "server/support/sample_job.h"

namespace {

using namespace countershade;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

server::StoreWorkerOptions bench_options(const std::filesystem::path& jobs_dir, int node) {
  server::StoreWorkerOptions options;
  options.node = "bench-" + std::to_string(node);
  options.jobs_dir = jobs_dir;
  options.heartbeat = milliseconds(1'000);
  return options;
}

double percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1));
  return values[index];
}

void claim_latency(const std::string& url, const std::filesystem::path& jobs_dir, int jobs) {
  server::PgJobStore api(url);
  server::PgJobStore node(url);
  server::Metrics metrics;
  std::mutex mutex;
  std::promise<Clock::time_point>* started = nullptr;
  server::StoreWorkerHooks hooks;
  hooks.run = [&](const server::Claim&, const std::filesystem::path&, const std::stop_token&) {
    const auto now = Clock::now();
    const std::lock_guard lock(mutex);
    started->set_value(now);
    return server::AttemptResult{};
  };
  server::StoreWorker worker(node, bench_options(jobs_dir, 0), hooks, metrics);
  worker.start();
  std::this_thread::sleep_for(milliseconds(300));  // its first claim finds nothing
  std::vector<double> latencies_ms;
  for (int i = 0; i < jobs; ++i) {
    std::promise<Clock::time_point> start;
    auto future = start.get_future();
    {
      const std::lock_guard lock(mutex);
      started = &start;
    }
    // From before the insert: the NOTIFY goes out at its commit, often before its answer
    // is back here.
    const auto queued = Clock::now();
    api.insert(testing::sample_job(), nlohmann::json::object(), std::nullopt);
    const auto at = future.get();
    latencies_ms.push_back(std::chrono::duration<double, std::milli>(at - queued).count());
    // Lets the worker finish and wait again, so that every job starts from an idle worker.
    while (worker.running() > 0) std::this_thread::sleep_for(milliseconds(1));
    std::this_thread::sleep_for(milliseconds(5));
  }
  worker.stop();
  std::printf(
      "| claim latency, insert -> run starts (1 idle worker, %d jobs) | p50 %.2f ms | "
      "p99 %.2f ms | max %.2f ms |\n",
      jobs, percentile(latencies_ms, 0.5), percentile(latencies_ms, 0.99),
      percentile(latencies_ms, 1.0));
}

void throughput(const std::string& url, const std::filesystem::path& jobs_dir, int workers,
                int jobs) {
  server::PgJobStore api(url);
  server::Metrics metrics;
  std::vector<std::unique_ptr<server::PgJobStore>> stores;
  std::vector<std::unique_ptr<server::StoreWorker>> nodes;
  server::StoreWorkerHooks hooks;
  hooks.run = [](const server::Claim&, const std::filesystem::path&, const std::stop_token&) {
    return server::AttemptResult{};
  };
  for (int i = 0; i < jobs; ++i) {
    api.insert(testing::sample_job(), nlohmann::json::object(), std::nullopt);
  }
  const auto start = Clock::now();
  for (int w = 0; w < workers; ++w) {
    stores.push_back(std::make_unique<server::PgJobStore>(url));
    nodes.push_back(std::make_unique<server::StoreWorker>(
        *stores.back(), bench_options(jobs_dir, w + 1), hooks, metrics));
    nodes.back()->start();
  }
  std::size_t done = 0;
  while ((done = api.ids_in_state(api::JobState::succeeded).size()) <
         static_cast<std::size_t>(jobs)) {
    std::this_thread::sleep_for(milliseconds(2));
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  for (auto& node : nodes) node->stop();
  std::printf("| throughput, %d workers, %d jobs queued at once | %.0f jobs/s | %.2f s | |\n",
              workers, jobs, static_cast<double>(jobs) / seconds, seconds);
}

/// Milliseconds per job of a tiny job's whole life in the store, as one node makes it.
double ms_per_job(server::JobStore& store, int jobs) {
  using enum api::JobState;
  const nlohmann::json report = {{"vertices", 12}};
  const auto start = Clock::now();
  for (int i = 0; i < jobs; ++i) {
    const auto job = testing::sample_job();
    store.insert(job, nlohmann::json::object(), std::nullopt);
    store.transition(job.id, {queued}, {.to = running, .start_attempt = true});
    store.transition(job.id, {running}, {.to = succeeded, .report = report, .finish = true});
    if (!store.find(job.id)) std::abort();
  }
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count() / jobs;
}

void store_cost(const std::string& url, int jobs) {
  server::PgJobStore pg(url);
  const double pg_ms = ms_per_job(pg, jobs);
  for (const std::filesystem::path& dir :
       {std::filesystem::temp_directory_path(), std::filesystem::path("/dev/shm")}) {
    if (!std::filesystem::is_directory(dir)) continue;
    const auto file = dir / ("cs-store-bench-" + std::to_string(getpid()) + ".db");
    double sqlite_ms = 0;
    {
      server::SqliteJobStore sqlite(file);
      sqlite_ms = ms_per_job(sqlite, jobs);
    }
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(file.string() + suffix);
    std::printf(
        "| cost per job, %d jobs: PostgreSQL %.3f ms, SQLite in %s %.3f ms | ratio %.2f | | |\n",
        jobs, pg_ms, dir.c_str(), sqlite_ms, pg_ms / sqlite_ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int latency_jobs = argc > 1 ? std::stoi(argv[1]) : 200;
  const int throughput_jobs = argc > 2 ? std::stoi(argv[2]) : 1000;
  const int cost_jobs = argc > 3 ? std::stoi(argv[3]) : 500;
  server::set_log_enabled(false);
  auto* cluster = testing::PgCluster::shared();
  if (cluster == nullptr) {
    std::printf("store_bench: %s\n", testing::PgCluster::missing_reason().c_str());
    return 0;
  }
  const auto jobs_dir =
      std::filesystem::temp_directory_path() / ("cs-store-bench-" + std::to_string(getpid()));
  std::printf("| measurement | figure | | |\n|---|---|---|---|\n");
  claim_latency(cluster->fresh_schema_url(), jobs_dir, latency_jobs);
  for (const int workers : {1, 4}) {
    throughput(cluster->fresh_schema_url(), jobs_dir, workers, throughput_jobs);
  }
  store_cost(cluster->fresh_schema_url(), cost_jobs);
  std::filesystem::remove_all(jobs_dir);
  return 0;
}
