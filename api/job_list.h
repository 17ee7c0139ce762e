#pragma once
// A page of GET /api/v1/jobs: newest first; next_cursor, when present, fetches the next page.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job.h"

namespace countershade::api {

struct JobListPage {
  std::vector<Job> jobs;
  std::optional<std::string> next_cursor;
};

void to_json(nlohmann::json& json, const JobListPage& page);
void from_json(const nlohmann::json& json, JobListPage& page);

}  // namespace countershade::api
