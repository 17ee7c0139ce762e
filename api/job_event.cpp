#include "api/job_event.h"

#include <stdexcept>

namespace countershade::api {

std::string_view to_string(JobEventType type) {
  switch (type) {
    case JobEventType::state:
      return "state";
    case JobEventType::progress:
      return "progress";
    case JobEventType::auto_print:
      return "auto_print";
  }
  return "state";
}

void to_json(nlohmann::json& json, const JobEvent& event) {
  json = nlohmann::json{{"id", sse_id(event)},
                        {"type", to_string(event.type)},
                        {"job_id", event.job_id},
                        {"state", to_string(event.state)},
                        {"stage", event.stage},
                        {"progress", event.progress},
                        {"at", format_timestamp(event.at_ms)}};
  json["error"] =
      event.error ? nlohmann::json{{"code", event.error->code}, {"message", event.error->message}}
                  : nlohmann::json(nullptr);
  if (event.type == JobEventType::auto_print) {
    json["auto_print_retry"] =
        event.auto_print_retry ? nlohmann::json(*event.auto_print_retry) : nlohmann::json(nullptr);
  }
}

void from_json(const nlohmann::json& json, JobEvent& event) {
  const auto id = json.at("id").get<std::string>();
  const auto state_id = state_id_of(id);
  if (!state_id) throw std::invalid_argument("bad event id " + id);
  event.id = *state_id;
  const auto dot = id.find('.');
  event.progress_index =
      dot == std::string::npos ? 0 : static_cast<std::uint32_t>(std::stoul(id.substr(dot + 1)));
  const auto type = json.at("type").get<std::string>();
  event.type = type == "state"        ? JobEventType::state
               : type == "auto_print" ? JobEventType::auto_print
                                      : JobEventType::progress;
  event.job_id = json.at("job_id").get<std::string>();
  const auto state = job_state_from_string(json.at("state").get<std::string>());
  if (!state) throw std::invalid_argument("unknown job state");
  event.state = *state;
  event.stage = json.at("stage").get<std::string>();
  event.progress = json.at("progress").get<double>();
  event.at_ms = parse_timestamp(json.at("at").get<std::string>());
  event.error.reset();
  if (json.contains("error") && !json.at("error").is_null()) {
    event.error = JobError{json.at("error").at("code").get<std::string>(),
                           json.at("error").at("message").get<std::string>()};
  }
  event.auto_print_retry.reset();
  if (json.contains("auto_print_retry") && !json.at("auto_print_retry").is_null()) {
    event.auto_print_retry = json.at("auto_print_retry").get<AutoPrintRetry>();
  }
}

std::string sse_id(const JobEvent& event) {
  std::string id = std::to_string(event.id);
  if (event.progress_index != 0) id += "." + std::to_string(event.progress_index);
  return id;
}

std::optional<std::uint64_t> state_id_of(std::string_view last_event_id) {
  const auto digits = last_event_id.substr(0, last_event_id.find('.'));
  if (digits.empty() || digits.size() > 18) return std::nullopt;
  std::uint64_t value = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return value;
}

JobEvent progress_event(std::string id, std::uint64_t state_event, std::uint32_t k,
                        std::string stage, double progress, std::int64_t at_ms) {
  JobEvent event;
  event.id = state_event;
  event.progress_index = k;
  event.type = JobEventType::progress;
  event.job_id = std::move(id);
  event.state = JobState::running;
  event.stage = std::move(stage);
  event.progress = progress;
  event.at_ms = at_ms;
  return event;
}

std::string to_sse(const JobEvent& event) {
  return "id: " + sse_id(event) + "\nevent: " + std::string(to_string(event.type)) +
         "\ndata: " + nlohmann::json(event).dump() + "\n\n";
}

}  // namespace countershade::api
