#include "api/job_list.h"

namespace countershade::api {

void to_json(nlohmann::json& json, const JobListPage& page) {
  json = nlohmann::json{{"jobs", page.jobs}};
  json["next_cursor"] = page.next_cursor ? nlohmann::json(*page.next_cursor) : nullptr;
}

void from_json(const nlohmann::json& json, JobListPage& page) {
  page.jobs = json.at("jobs").get<std::vector<Job>>();
  page.next_cursor.reset();
  if (json.contains("next_cursor") && !json.at("next_cursor").is_null()) {
    page.next_cursor = json.at("next_cursor").get<std::string>();
  }
}

}  // namespace countershade::api
