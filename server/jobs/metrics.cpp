#include "server/jobs/metrics.h"

#include <sstream>

namespace countershade::server {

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
  out << "# HELP countershade_queue_depth Jobs waiting for a worker.\n"
         "# TYPE countershade_queue_depth gauge\ncountershade_queue_depth "
      << gauges.queue_depth << "\n";
  out << "# HELP countershade_jobs_running Jobs on a worker now.\n"
         "# TYPE countershade_jobs_running gauge\ncountershade_jobs_running "
      << gauges.jobs_running << "\n";
  out << "# HELP countershade_event_streams Open Server-Sent Event streams.\n"
         "# TYPE countershade_event_streams gauge\ncountershade_event_streams "
      << gauges.event_streams << "\n";
  out << "# HELP countershade_upload_bytes_total Bytes of uploaded meshes received.\n"
         "# TYPE countershade_upload_bytes_total counter\ncountershade_upload_bytes_total "
      << upload_bytes_.load() << "\n";
  out << "# HELP countershade_ao_rays_per_second Ambient occlusion rays per second of the last "
         "job.\n# TYPE countershade_ao_rays_per_second gauge\ncountershade_ao_rays_per_second "
      << rays_per_second_.load() << "\n";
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
