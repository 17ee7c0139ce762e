#pragma once
// One Server-Sent Event of GET /api/v1/jobs/{id}/events. A state event's id is "N": N counts
// the job's state changes, is stored with them and survives restarts. A progress event's id is
// "N.k", the k-th progress report after state event N; progress is sent live only. A client
// reconnecting with Last-Event-ID "N" or "N.k" gets every state event after N, then live ones.
// An auto_print event ("N.k" too, live only, after the succeeded state event N) says that the
// job's auto-print could not be spooled and when it is tried again, or (auto_print_retry null)
// that it is spooled now; a stream stays open past "succeeded" while such a retry waits.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "api/job.h"

namespace countershade::api {

enum class JobEventType { state, progress, auto_print };

std::string_view to_string(JobEventType type);

struct JobEvent {
  std::uint64_t id = 0;              // N: the job's state event count
  std::uint32_t progress_index = 0;  // k for progress events, 0 for state events
  JobEventType type = JobEventType::state;
  std::string job_id;
  JobState state = JobState::queued;
  std::string stage;
  double progress = 0;
  std::optional<JobError> error;                   // with state failed
  std::optional<AutoPrintRetry> auto_print_retry;  // auto_print events: null once spooled
  std::int64_t at_ms = 0;
};

void to_json(nlohmann::json& json, const JobEvent& event);
void from_json(const nlohmann::json& json, JobEvent& event);

/// The k-th progress event after state event N of a running job or build.
JobEvent progress_event(std::string id, std::uint64_t state_event, std::uint32_t k,
                        std::string stage, double progress, std::int64_t at_ms);

/// "N" or "N.k".
std::string sse_id(const JobEvent& event);
/// N of a Last-Event-ID ("N" or "N.k"); nullopt when malformed.
std::optional<std::uint64_t> state_id_of(std::string_view last_event_id);

/// The event in the text/event-stream framing: "id: ..\nevent: ..\ndata: {..}\n\n".
std::string to_sse(const JobEvent& event);

}  // namespace countershade::api
