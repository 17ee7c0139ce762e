#pragma once
// A build as the API shows it (GET /api/v1/builds/{id}): finished jobs packed into one Z450
// build, printed as one. States are a job's (queued, running, succeeded, failed, canceled);
// progress is a fraction in [0, 1] of the current stage; timestamps are RFC 3339 UTC strings in
// JSON and milliseconds since the Unix epoch in C++.
//
// One build is one print: when the jobs need more than one build, the build holds what fits in
// the first, and left_over_jobs lists the rest (builds_needed says how many builds all of them
// need) for the client to plan another.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job.h"

namespace countershade::api {

enum class BuildRotation { none, quarter, free };  // free: 15-degree steps

std::string_view to_string(BuildRotation rotation);
std::optional<BuildRotation> build_rotation_from_string(std::string_view name);

/// What POST /api/v1/builds asks for.
struct BuildRequest {
  std::vector<std::string> jobs;  // succeeded jobs, each once
  std::optional<std::string> printer;
  double gap_mm = 2.0;  // 0 .. 20
  BuildRotation rotate = BuildRotation::quarter;
};

struct Build {
  std::string id;  // 32 lower-case hex digits
  JobState state = JobState::queued;
  std::string stage;    // engine stage while running, "" otherwise
  double progress = 0;  // of the current stage
  BuildRequest request;
  nlohmann::json report;                    // null until succeeded; report.json holds the same
  std::vector<std::string> left_over_jobs;  // of request.jobs, not in this build
  std::optional<int> builds_needed;         // by all of request.jobs; once succeeded
  std::optional<JobError> error;
  bool cancel_requested = false;
  int attempts = 0;  // runs started (restarts count again)
  std::int64_t created_at_ms = 0;
  std::optional<std::int64_t> started_at_ms;
  std::optional<std::int64_t> finished_at_ms;
  std::optional<JobSpoolEntry> spool_entry;  // once the build was sent to a printer
};

void to_json(nlohmann::json& json, const BuildRequest& request);
void to_json(nlohmann::json& json, const Build& build);

}  // namespace countershade::api
