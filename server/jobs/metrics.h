#pragma once
// Counters for GET /metrics in the Prometheus text format (version 0.0.4). Updated from any
// thread with atomics or a short lock; rendered on a scrape with the store's counts.

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "api/job.h"

namespace countershade::server {

struct Gauges {
  std::vector<std::pair<api::JobState, std::int64_t>> jobs_by_state;
  std::size_t queue_depth = 0;  // the store's queued jobs when it is shared by nodes
  std::size_t jobs_running = 0;
  std::size_t event_streams = 0;
  std::uint64_t data_bytes = 0;     // files under the data dir: database, jobs, uploads
  std::uint64_t free_bytes = 0;     // left on the data dir's file system
  std::uint64_t reserve_bytes = 0;  // below which uploads are refused
};

class Metrics {
 public:
  void count_upload_bytes(std::uint64_t bytes) { upload_bytes_ += bytes; }
  void count_response(unsigned status);
  void observe_queue_seconds(double seconds);
  void observe_stage_seconds(const std::string& stage, double seconds);
  void observe_rays_per_second(double rays_per_second) { rays_per_second_ = rays_per_second; }
  // This node's work on a shared PostgreSQL store (store_worker.h).
  void count_claim() { ++claims_; }
  void count_lease_renewal() { ++lease_renewals_; }
  void count_leases_expired(std::size_t jobs) { leases_expired_ += jobs; }

  std::string render(const Gauges& gauges) const;

 private:
  struct Sum {
    double seconds = 0;
    std::uint64_t count = 0;
  };
  std::atomic<std::uint64_t> upload_bytes_{0};
  std::atomic<double> rays_per_second_{0};
  std::atomic<std::uint64_t> claims_{0};
  std::atomic<std::uint64_t> lease_renewals_{0};
  std::atomic<std::uint64_t> leases_expired_{0};
  mutable std::mutex mutex_;
  std::map<unsigned, std::uint64_t> responses_;
  Sum queue_;
  std::map<std::string, Sum> stages_;
};

}  // namespace countershade::server
