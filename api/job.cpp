#include "api/job.h"

#include <array>
#include <cstdio>
#include <ctime>
#include <stdexcept>

namespace countershade::api {
namespace {

constexpr std::array<std::string_view, 5> kStateNames = {"queued", "running", "succeeded", "failed",
                                                         "canceled"};

template <typename T>
void put_optional(nlohmann::json& json, const char* key, const std::optional<T>& value) {
  json[key] = value ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

void put_timestamp(nlohmann::json& json, const char* key, const std::optional<std::int64_t>& ms) {
  json[key] = ms ? nlohmann::json(format_timestamp(*ms)) : nlohmann::json(nullptr);
}

std::optional<std::int64_t> get_timestamp(const nlohmann::json& json, const char* key) {
  if (!json.contains(key) || json.at(key).is_null()) return std::nullopt;
  return parse_timestamp(json.at(key).get<std::string>());
}

template <typename T>
std::optional<T> get_optional(const nlohmann::json& json, const char* key) {
  if (!json.contains(key) || json.at(key).is_null()) return std::nullopt;
  return json.at(key).get<T>();
}

}  // namespace

std::string_view to_string(JobState state) {
  return kStateNames.at(static_cast<int>(state));
}

std::optional<JobState> job_state_from_string(std::string_view name) {
  for (std::size_t i = 0; i < kStateNames.size(); ++i) {
    if (kStateNames[i] == name) return static_cast<JobState>(i);
  }
  return std::nullopt;
}

bool is_terminal(JobState state) {
  return state == JobState::succeeded || state == JobState::failed || state == JobState::canceled;
}

std::string format_timestamp(std::int64_t ms) {
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[64];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(ms % 1000));
  return text;
}

std::int64_t parse_timestamp(std::string_view text) {
  std::tm utc{};
  int millis = 0;
  const std::string copy(text);
  if (std::sscanf(copy.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d.%3dZ", &utc.tm_year, &utc.tm_mon,
                  &utc.tm_mday, &utc.tm_hour, &utc.tm_min, &utc.tm_sec, &millis) != 7) {
    throw std::invalid_argument("not an RFC 3339 UTC timestamp: " + copy);
  }
  utc.tm_year -= 1900;
  utc.tm_mon -= 1;
  return static_cast<std::int64_t>(timegm(&utc)) * 1000 + millis;
}

void to_json(nlohmann::json& json, const Job& job) {
  json = nlohmann::json::object();
  json["id"] = job.id;
  json["state"] = to_string(job.state);
  json["stage"] = job.stage;
  json["progress"] = job.progress;
  put_optional(json, "queue_position", job.queue_position);
  json["filename"] = job.filename;
  json["format"] = job.format;
  json["size_bytes"] = job.size_bytes;
  put_optional(json, "vertex_count", job.vertex_count);
  put_optional(json, "face_count", job.face_count);
  json["sha256"] = job.sha256;
  json["params"] = job.params;
  json["report"] = job.report;
  json["error"] = job.error
                      ? nlohmann::json{{"code", job.error->code}, {"message", job.error->message}}
                      : nlohmann::json(nullptr);
  json["cancel_requested"] = job.cancel_requested;
  json["attempts"] = job.attempts;
  json["created_at"] = format_timestamp(job.created_at_ms);
  put_timestamp(json, "started_at", job.started_at_ms);
  put_timestamp(json, "finished_at", job.finished_at_ms);
  json["spool_entry"] = job.spool_entry
                            ? nlohmann::json{{"id", job.spool_entry->id},
                                             {"printer", job.spool_entry->printer},
                                             {"state", to_string(job.spool_entry->state)}}
                            : nlohmann::json(nullptr);
  put_optional(json, "auto_print_retry", job.auto_print_retry);
  put_optional(json, "auto_batch", job.auto_batch);
  if (!job.results.empty()) json["results"] = job.results;
}

void to_json(nlohmann::json& json, const AutoBatch& batch) {
  json = nlohmann::json{{"printer", batch.printer},
                        {"waiting_since", format_timestamp(batch.waiting_since_ms)},
                        {"due_at", format_timestamp(batch.due_ms)},
                        {"build_id", nullptr},
                        {"spool_entry_id", nullptr}};
  if (batch.build_id) json["build_id"] = *batch.build_id;
  if (batch.spool_entry_id) json["spool_entry_id"] = *batch.spool_entry_id;
}

void from_json(const nlohmann::json& json, AutoBatch& batch) {
  batch.printer = json.at("printer").get<std::string>();
  batch.waiting_since_ms = parse_timestamp(json.at("waiting_since").get<std::string>());
  batch.due_ms = parse_timestamp(json.at("due_at").get<std::string>());
  if (!json.at("build_id").is_null()) batch.build_id = json["build_id"].get<std::string>();
  if (!json.at("spool_entry_id").is_null())
    batch.spool_entry_id = json["spool_entry_id"].get<std::int64_t>();
}

void to_json(nlohmann::json& json, const AutoPrintRetry& retry) {
  json = nlohmann::json{{"printer", retry.printer},
                        {"attempts", retry.attempts},
                        {"last_error", retry.last_error},
                        {"next_attempt_at", format_timestamp(retry.next_attempt_ms)}};
}

void from_json(const nlohmann::json& json, AutoPrintRetry& retry) {
  retry.printer = json.at("printer").get<std::string>();
  retry.attempts = json.at("attempts").get<int>();
  retry.last_error = json.at("last_error").get<std::string>();
  retry.next_attempt_ms = parse_timestamp(json.at("next_attempt_at").get<std::string>());
}

void from_json(const nlohmann::json& json, Job& job) {
  job.id = json.at("id").get<std::string>();
  const auto state = job_state_from_string(json.at("state").get<std::string>());
  if (!state) throw std::invalid_argument("unknown job state");
  job.state = *state;
  job.stage = json.at("stage").get<std::string>();
  job.progress = json.at("progress").get<double>();
  job.queue_position = get_optional<std::int64_t>(json, "queue_position");
  job.filename = json.at("filename").get<std::string>();
  job.format = json.at("format").get<std::string>();
  job.size_bytes = json.at("size_bytes").get<std::uint64_t>();
  job.vertex_count = get_optional<std::uint64_t>(json, "vertex_count");
  job.face_count = get_optional<std::uint64_t>(json, "face_count");
  job.sha256 = json.at("sha256").get<std::string>();
  job.params = json.at("params");
  job.report = json.at("report");
  job.error.reset();
  if (!json.at("error").is_null()) {
    job.error = JobError{json.at("error").at("code").get<std::string>(),
                         json.at("error").at("message").get<std::string>()};
  }
  job.cancel_requested = json.at("cancel_requested").get<bool>();
  job.attempts = json.at("attempts").get<int>();
  job.created_at_ms = parse_timestamp(json.at("created_at").get<std::string>());
  job.started_at_ms = get_timestamp(json, "started_at");
  job.finished_at_ms = get_timestamp(json, "finished_at");
  job.spool_entry.reset();
  if (json.contains("spool_entry") && !json.at("spool_entry").is_null()) {
    const auto& entry = json.at("spool_entry");
    const auto spool_state = spool_state_from_string(entry.at("state").get<std::string>());
    if (!spool_state) throw std::invalid_argument("unknown spool state");
    job.spool_entry = JobSpoolEntry{entry.at("id").get<std::int64_t>(),
                                    entry.at("printer").get<std::string>(), *spool_state};
  }
  job.auto_print_retry = get_optional<AutoPrintRetry>(json, "auto_print_retry");
  job.auto_batch = get_optional<AutoBatch>(json, "auto_batch");
  job.results.clear();
  if (json.contains("results")) job.results = json.at("results").get<std::vector<std::string>>();
}

}  // namespace countershade::api
