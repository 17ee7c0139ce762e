#include "server/http/printer_routes.h"

#include "api/error_body.h"
#include "api/spool_entry.h"
#include "engine/base/errors.h"
#include "printer/printer_config.h"
#include "server/http/api_error.h"
#include "server/http/client_json.h"
#include "server/jobs/job_id.h"
#include "server/jobs/print_service.h"
#include "server/jobs/service_error.h"

namespace countershade::server {
namespace {

namespace http = boost::beast::http;

constexpr std::size_t kDefaultSpoolLimit = 100;
constexpr std::size_t kMaxSpoolLimit = 1000;

ApiError no_spool_entry(std::string_view id) {
  return ApiError(http::status::not_found, "not_found", "no spool entry " + std::string(id));
}

/// The body of POST /api/v1/jobs/{id}/print: {"printer": NAME}.
std::string printer_from_body(const std::string& body) {
  const auto json = parse_client_json(body, "printer", "bad_params");
  for (const auto& [key, value] : json.items()) {
    if (key != "printer") {
      throw ApiError(http::status::bad_request, "unknown_field",
                     "unknown field '" + key + "' (expected printer)", key);
    }
  }
  if (!json.contains("printer") || !json["printer"].is_string()) {
    throw ApiError(http::status::bad_request, "bad_params",
                   "printer must be the name of a configured printer (a string)", "printer");
  }
  return json["printer"].get<std::string>();
}

/// The ?printer= of GET /api/v1/spool, checked like a configured name.
std::optional<std::string> printer_query(const Target& target) {
  std::optional<std::string> printer_name = target.get("printer");
  if (printer_name) {
    try {
      printer::check_printer_name(*printer_name, "printer");
    } catch (const ParamError& e) {
      throw ApiError(http::status::bad_request, "bad_params", e.what(), "printer");
    }
  }
  return printer_name;
}

std::optional<printer::SpoolState> state_query(const Target& target) {
  const auto text = target.get("state");
  if (!text) return std::nullopt;
  const auto state = api::spool_state_from_string(*text);
  if (!state) {
    throw ApiError(http::status::bad_request, "bad_state",
                   "state must be pending, sending, completed, failed or canceled", "state");
  }
  return from_api(*state);
}

std::size_t limit_query(const Target& target) {
  const auto text = target.get("limit");
  if (!text) return kDefaultSpoolLimit;
  const auto parsed = parse_spool_id(*text);  // the same shape: 1, 2, ... without zeros
  if (!parsed || *parsed > static_cast<std::int64_t>(kMaxSpoolLimit)) {
    throw ApiError(http::status::bad_request, "bad_limit",
                   "limit must be 1 .. " + std::to_string(kMaxSpoolLimit), "limit");
  }
  return static_cast<std::size_t>(*parsed);
}

}  // namespace

std::optional<std::int64_t> parse_spool_id(std::string_view text) {
  // Up to 18 digits, so the value always fits an int64.
  if (text.empty() || text.size() > 18 || text.front() == '0') return std::nullopt;
  std::int64_t value = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  return value;
}

JsonReply list_printers(JobService& jobs) {
  nlohmann::json printers = nlohmann::json::array();
  for (const auto& status : jobs.printing().spooler().printers()) {
    printers.push_back(to_api(status));
  }
  return {http::status::ok, {{"printers", std::move(printers)}}};
}

JsonReply list_printer_models(const JobService& jobs) {
  nlohmann::json models = nlohmann::json::array();
  for (const auto& profile : jobs.printer_profiles()) models.push_back(to_api(profile));
  return {
      http::status::ok,
      {{"printer_models", std::move(models)}, {"default", jobs.default_printer_profile().name}}};
}

JsonReply print_job(JobService& jobs, const std::string& id, const std::string& body) {
  if (!is_valid_job_id(id)) throw ApiError(http::status::not_found, "not_found", "no job " + id);
  const auto printer = printer_from_body(body);
  auto outcome = jobs.print(id, printer);
  if (outcome.batch) {
    // Accepted, not spooled yet: it goes out with the printer's batch (auto_batcher.h).
    return {http::status::accepted, {{"job_id", id}, {"auto_batch", *outcome.batch}}};
  }
  const auto entry = to_api(outcome.entry);
  if (!outcome.already_spooled) return {http::status::created, entry};
  // Not a second print: the client may be retrying; it gets the entry it already has.
  nlohmann::json reply = api::ErrorBody{"already_spooled",
                                        "job " + id + " is already spooled to " + printer +
                                            " as entry " + std::to_string(entry.id) + " (" +
                                            std::string(api::to_string(entry.state)) + ")",
                                        "printer"};
  reply["spool_entry"] = entry;
  return {http::status::conflict, std::move(reply)};
}

JsonReply list_spool(JobService& jobs, const Target& target) {
  const auto printer_name = printer_query(target);
  const auto state = state_query(target);
  const auto job_id = target.get("job_id");
  if (job_id && !is_valid_job_id(*job_id)) {
    throw ApiError(http::status::bad_request, "bad_params",
                   "job_id must be 32 lower-case hex digits", "job_id");
  }
  const auto limit = limit_query(target);
  nlohmann::json entries = nlohmann::json::array();
  for (const auto& entry : jobs.printing().spooler().list(printer_name, job_id, limit, state)) {
    entries.push_back(to_api(entry));
  }
  return {http::status::ok, {{"entries", std::move(entries)}}};
}

JsonReply get_spool_entry(JobService& jobs, const std::string& id) {
  const auto entry_id = parse_spool_id(id);
  if (!entry_id) throw no_spool_entry(id);
  const auto entry = jobs.printing().spooler().get(*entry_id);
  if (!entry) throw no_spool_entry(id);
  return {http::status::ok, to_api(*entry)};
}

JsonReply cancel_spool_entry(JobService& jobs, const std::string& id) {
  const auto entry_id = parse_spool_id(id);
  if (!entry_id) throw no_spool_entry(id);
  try {
    const auto entry = jobs.printing().spooler().cancel(*entry_id);
    // A pending entry ends at once; a sending one stops at the backend's next safe point.
    const auto status =
        entry.state == printer::SpoolState::canceled ? http::status::ok : http::status::accepted;
    return {status, to_api(entry)};
  } catch (...) {
    throw_as_service_error(std::current_exception());
  }
}

}  // namespace countershade::server
