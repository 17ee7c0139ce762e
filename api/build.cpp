#include "api/build.h"

namespace countershade::api {

std::string_view to_string(BuildRotation rotation) {
  switch (rotation) {
    case BuildRotation::quarter:
      return "quarter";
    case BuildRotation::free:
      return "free";
    case BuildRotation::none:
      break;
  }
  return "none";
}

std::optional<BuildRotation> build_rotation_from_string(std::string_view name) {
  if (name == "quarter") return BuildRotation::quarter;
  if (name == "none") return BuildRotation::none;
  if (name == "free") return BuildRotation::free;
  return std::nullopt;
}

void to_json(nlohmann::json& json, const BuildRequest& request) {
  json = {{"jobs", request.jobs},
          {"printer", request.printer ? nlohmann::json(*request.printer) : nullptr},
          {"gap_mm", request.gap_mm},
          {"rotate", to_string(request.rotate)}};
}

void to_json(nlohmann::json& json, const Build& build) {
  const auto timestamp = [](const std::optional<std::int64_t>& ms) {
    return ms ? nlohmann::json(format_timestamp(*ms)) : nlohmann::json(nullptr);
  };
  json = nlohmann::json::object();
  json["id"] = build.id;
  json["state"] = to_string(build.state);
  json["stage"] = build.stage;
  json["progress"] = build.progress;
  nlohmann::json request = build.request;
  for (auto& [key, value] : request.items()) json[key] = value;
  json["report"] = build.report;
  json["left_over_jobs"] = build.left_over_jobs;
  json["builds_needed"] = build.builds_needed ? nlohmann::json(*build.builds_needed) : nullptr;
  json["error"] =
      build.error ? nlohmann::json{{"code", build.error->code}, {"message", build.error->message}}
                  : nlohmann::json(nullptr);
  json["cancel_requested"] = build.cancel_requested;
  json["attempts"] = build.attempts;
  json["created_at"] = format_timestamp(build.created_at_ms);
  json["started_at"] = timestamp(build.started_at_ms);
  json["finished_at"] = timestamp(build.finished_at_ms);
  json["spool_entry"] = build.spool_entry
                            ? nlohmann::json{{"id", build.spool_entry->id},
                                             {"printer", build.spool_entry->printer},
                                             {"state", to_string(build.spool_entry->state)}}
                            : nlohmann::json(nullptr);
}

}  // namespace countershade::api
