#include "server/http/build_routes.h"

#include <set>

#include "api/error_body.h"
#include "server/http/api_error.h"
#include "server/http/client_json.h"
#include "server/jobs/job_id.h"
#include "server/jobs/print_service.h"

namespace countershade::server {
namespace {

namespace http = boost::beast::http;

constexpr int kDefaultListLimit = 50;
constexpr int kMaxListLimit = 200;

ApiError bad_request(const std::string& field, const std::string& message) {
  return ApiError(http::status::bad_request, "bad_params", message, field);
}

ApiError no_build(const std::string& id) {
  return ApiError(http::status::not_found, "not_found", "no build " + id);
}

const std::string& checked_id(const std::string& id) {
  if (!is_valid_job_id(id)) throw no_build(id);
  return id;
}

std::vector<std::string> jobs_of(const nlohmann::json& json) {
  const auto it = json.find("jobs");
  if (it == json.end() || !it->is_array() || it->empty()) {
    throw bad_request("jobs", "jobs must be a non-empty array of job ids");
  }
  std::vector<std::string> jobs;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < it->size(); ++i) {
    const std::string field = "jobs[" + std::to_string(i) + "]";
    const nlohmann::json& id = (*it)[i];
    if (!id.is_string()) throw bad_request(field, field + " must be a job id (a string)");
    if (!seen.insert(id.get<std::string>()).second) {
      throw bad_request(field, "job " + id.get<std::string>() + " is listed twice");
    }
    jobs.push_back(id.get<std::string>());
  }
  return jobs;
}

}  // namespace

api::BuildRequest parse_build_request(const std::string& body) {
  const auto json = parse_client_json(body, "body", "bad_params");
  for (const auto& [key, value] : json.items()) {
    if (key != "jobs" && key != "printer" && key != "gap_mm" && key != "rotate") {
      throw ApiError(http::status::bad_request, "unknown_field",
                     "unknown field '" + key + "' (expected jobs, printer, gap_mm, rotate)", key);
    }
  }
  api::BuildRequest request;
  request.jobs = jobs_of(json);
  if (const auto it = json.find("printer"); it != json.end() && !it->is_null()) {
    if (!it->is_string()) throw bad_request("printer", "printer must be a printer's name");
    request.printer = it->get<std::string>();
  }
  if (const auto it = json.find("gap_mm"); it != json.end()) {
    if (!it->is_number() || !(it->get<double>() >= 0 && it->get<double>() <= 20)) {
      throw bad_request("gap_mm", "gap_mm must be a number of mm from 0 to 20");
    }
    request.gap_mm = it->get<double>();
  }
  if (const auto it = json.find("rotate"); it != json.end()) {
    const auto rotate =
        it->is_string() ? api::build_rotation_from_string(it->get<std::string>()) : std::nullopt;
    if (!rotate) throw bad_request("rotate", "rotate must be \"quarter\", \"none\" or \"free\"");
    request.rotate = *rotate;
  }
  return request;
}

JsonReply create_build(BuildService& builds, const std::string& body) {
  return {http::status::created, builds.create(parse_build_request(body))};
}

JsonReply list_builds(BuildService& builds, const Target& target) {
  int limit = kDefaultListLimit;
  if (const auto text = target.get("limit")) {
    const auto parsed = parse_spool_id(*text);  // the same shape: 1, 2, ... without zeros
    if (!parsed || *parsed > kMaxListLimit) {
      throw ApiError(http::status::bad_request, "bad_limit",
                     "limit must be 1 .. " + std::to_string(kMaxListLimit), "limit");
    }
    limit = static_cast<int>(*parsed);
  }
  return {http::status::ok, {{"builds", builds.list(limit)}}};
}

JsonReply get_build(BuildService& builds, const std::string& id) {
  return {http::status::ok, builds.require(checked_id(id))};
}

std::optional<JsonReply> delete_build(BuildService& builds, const std::string& id) {
  const auto build = builds.cancel_or_remove(checked_id(id));
  if (!build) return std::nullopt;
  return JsonReply{
      build->state == api::JobState::canceled ? http::status::ok : http::status::accepted, *build};
}

JsonReply print_build(BuildService& builds, const std::string& id, const std::string& body) {
  checked_id(id);
  std::optional<std::string> printer;
  if (!body.empty()) {
    const auto json = parse_client_json(body, "body", "bad_params");
    for (const auto& [key, value] : json.items()) {
      if (key != "printer") {
        throw ApiError(http::status::bad_request, "unknown_field",
                       "unknown field '" + key + "' (expected printer)", key);
      }
    }
    if (json.contains("printer")) {
      if (!json["printer"].is_string()) throw bad_request("printer", "printer must be a name");
      printer = json["printer"].get<std::string>();
    }
  }
  auto outcome = builds.print(id, printer);
  const auto entry = to_api(outcome.entry);
  if (!outcome.already_spooled) return {http::status::created, entry};
  // Not a second print: the client may be retrying; it gets the entry it already has.
  nlohmann::json reply =
      api::ErrorBody{"already_spooled",
                     "build " + id + " is already spooled to " + outcome.entry.printer +
                         " as entry " + std::to_string(entry.id),
                     "printer"};
  reply["spool_entry"] = entry;
  return {http::status::conflict, std::move(reply)};
}

BuildFile build_file(BuildService& builds, const std::string& id, const std::string& name,
                     const Target& target) {
  checked_id(id);
  std::string file = name;
  std::string type = name.ends_with(".wrl") ? "model/vrml" : "application/json";
  if (name == "preview.png") {
    const auto view = target.get("view").value_or("top");
    if (view != "top" && view != "front") {
      throw ApiError(http::status::bad_request, "bad_view", "view must be top or front", "view");
    }
    file = view + ".png";
    type = "image/png";
  }
  return {builds.result_file(id, file), type, id.substr(0, 8) + "-" + file};
}

}  // namespace countershade::server
