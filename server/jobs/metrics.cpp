#include "server/jobs/metrics.h"

#include <sstream>
#include <string_view>

namespace countershade::server {
namespace {

/// A metric of one value, with its help and type lines.
template <typename Value>
void single(std::ostringstream& out, std::string_view name, std::string_view type,
            std::string_view help, Value value) {
  out << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n"
      << name << " " << value << "\n";
}

}  // namespace

void Metrics::count_response(unsigned status) {
  std::lock_guard lock(mutex_);
  ++responses_[status];
}

void Metrics::observe_queue_seconds(double seconds) {
  std::lock_guard lock(mutex_);
  queue_.seconds += seconds;
  ++queue_.count;
}

void Metrics::observe_stage_seconds(const std::string& stage, double seconds) {
  std::lock_guard lock(mutex_);
  auto& sum = stages_[stage];
  sum.seconds += seconds;
  ++sum.count;
}

std::string Metrics::render(const Gauges& gauges) const {
  std::ostringstream out;
  out << "# HELP countershade_jobs Jobs in the store by state.\n# TYPE countershade_jobs gauge\n";
  for (const auto state : {api::JobState::queued, api::JobState::running, api::JobState::succeeded,
                           api::JobState::failed, api::JobState::canceled}) {
    std::int64_t count = 0;
    for (const auto& [s, n] : gauges.jobs_by_state) {
      if (s == state) count = n;
    }
    out << "countershade_jobs{state=\"" << api::to_string(state) << "\"} " << count << "\n";
  }
  single(out, "countershade_queue_depth", "gauge", "Jobs waiting for a worker.",
         gauges.queue_depth);
  single(out, "countershade_jobs_running", "gauge", "Jobs on a worker now.", gauges.jobs_running);
  single(out, "countershade_event_streams", "gauge", "Open Server-Sent Event streams.",
         gauges.event_streams);
  single(out, "countershade_data_bytes", "gauge", "Bytes of the files under the data dir.",
         gauges.data_bytes);
  single(out, "countershade_data_free_bytes", "gauge",
         "Bytes free for the service on the data dir's file system.", gauges.free_bytes);
  single(out, "countershade_data_reserve_bytes", "gauge",
         "Free bytes below which uploads are answered 507.", gauges.reserve_bytes);
  single(out, "countershade_upload_bytes_total", "counter", "Bytes of uploaded meshes received.",
         upload_bytes_.load());
  single(out, "countershade_ao_rays_per_second", "gauge",
         "Ambient occlusion rays per second of the last job.", rays_per_second_.load());
  single(out, "countershade_store_claims_total", "counter",
         "Jobs this node claimed from the shared store.", claims_.load());
  single(out, "countershade_store_lease_renewals_total", "counter",
         "Lease renewals of this node's running jobs.", lease_renewals_.load());
  single(out, "countershade_store_lease_expiries_total", "counter",
         "Jobs whose lease ran out that this node put back to queued.", leases_expired_.load());
  std::lock_guard lock(mutex_);
  out << "# HELP countershade_queue_seconds Time jobs waited in the queue.\n"
         "# TYPE countershade_queue_seconds summary\n"
      << "countershade_queue_seconds_sum " << queue_.seconds << "\n"
      << "countershade_queue_seconds_count " << queue_.count << "\n";
  out << "# HELP countershade_stage_seconds Time spent per engine stage.\n"
         "# TYPE countershade_stage_seconds summary\n";
  for (const auto& [stage, sum] : stages_) {
    out << "countershade_stage_seconds_sum{stage=\"" << stage << "\"} " << sum.seconds << "\n"
        << "countershade_stage_seconds_count{stage=\"" << stage << "\"} " << sum.count << "\n";
  }
  out << "# HELP countershade_http_responses_total HTTP responses by status.\n"
         "# TYPE countershade_http_responses_total counter\n";
  for (const auto& [status, count] : responses_) {
    out << "countershade_http_responses_total{status=\"" << status << "\"} " << count << "\n";
  }
  return out.str();
}

}  // namespace countershade::server
