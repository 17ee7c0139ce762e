#include "server/http/printer_routes.h"

#include "api/error_body.h"
#include "engine/base/errors.h"
#include "printer/printer_config.h"
#include "server/http/api_error.h"
#include "server/http/client_json.h"
#include "server/jobs/job_id.h"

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

JsonReply print_job(JobService& jobs, const std::string& id, const std::string& body) {
  if (!is_valid_job_id(id)) throw ApiError(http::status::not_found, "not_found", "no job " + id);
  const auto printer = printer_from_body(body);
  auto outcome = jobs.print(id, printer);
  if (!outcome.already_spooled) return {http::status::created, printer::to_json(outcome.entry)};
  // Not a second print: the client may be retrying; it gets the entry it already has.
  nlohmann::json reply =
      api::ErrorBody{"already_spooled",
                     "job " + id + " is already spooled to " + printer + " as entry " +
                         std::to_string(outcome.entry.id) + " (" +
                         std::string(printer::state_name(outcome.entry.state)) + ")",
                     "printer"};
  reply["spool_entry"] = printer::to_json(outcome.entry);
  return {http::status::conflict, std::move(reply)};
}

JsonReply list_spool(JobService& jobs, const Target& target) {
  std::optional<std::string> printer_name = target.get("printer");
  if (printer_name) {
    try {
      printer::check_printer_name(*printer_name, "printer");
    } catch (const ParamError& e) {
      throw ApiError(http::status::bad_request, "bad_params", e.what(), "printer");
    }
  }
  std::optional<printer::SpoolState> state;
  if (const auto text = target.get("state")) {
    state = printer::state_from_name(*text);
    if (!state) {
      throw ApiError(http::status::bad_request, "bad_state",
                     "state must be pending, sending, completed, failed or canceled", "state");
    }
  }
  const auto job_id = target.get("job_id");
  if (job_id && !is_valid_job_id(*job_id)) {
    throw ApiError(http::status::bad_request, "bad_params",
                   "job_id must be 32 lower-case hex digits", "job_id");
  }
  std::size_t limit = kDefaultSpoolLimit;
  if (const auto text = target.get("limit")) {
    const auto parsed = parse_spool_id(*text);  // the same shape: 1, 2, ... without zeros
    if (!parsed || *parsed > static_cast<std::int64_t>(kMaxSpoolLimit)) {
      throw ApiError(http::status::bad_request, "bad_limit",
                     "limit must be 1 .. " + std::to_string(kMaxSpoolLimit), "limit");
    }
    limit = static_cast<std::size_t>(*parsed);
  }
  nlohmann::json entries = nlohmann::json::array();
  for (const auto& entry : jobs.printing().spooler().list(printer_name, job_id, limit, state)) {
    entries.push_back(printer::to_json(entry));
  }
  return {http::status::ok, {{"entries", std::move(entries)}}};
}

JsonReply spool_entry(JobService& jobs, http::verb method, const std::string& id) {
  const auto entry_id = parse_spool_id(id);
  if (!entry_id) throw no_spool_entry(id);
  auto& spooler = jobs.printing().spooler();
  if (method == http::verb::delete_) {
    try {
      const auto entry = spooler.cancel(*entry_id);
      // A pending entry ends at once; a sending one stops at the backend's next safe point.
      const auto status =
          entry.state == printer::SpoolState::canceled ? http::status::ok : http::status::accepted;
      return {status, printer::to_json(entry)};
    } catch (...) {
      throw_as_spool_api_error(std::current_exception());
    }
  }
  const auto entry = spooler.get(*entry_id);
  if (!entry) throw no_spool_entry(id);
  return {http::status::ok, printer::to_json(*entry)};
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

std::optional<JsonReply> handle_printer_route(JobService& jobs,
                                              const http::request<http::string_body>& request,
                                              const Target& target, std::string_view pattern,
                                              const std::string& id) {
  if (pattern == "/api/v1/printers") {
    nlohmann::json printers = nlohmann::json::array();
    for (const auto& status : jobs.printing().spooler().printers()) {
      printers.push_back(printer::to_json(status));
    }
    return JsonReply{http::status::ok, {{"printers", std::move(printers)}}};
  }
  if (pattern == "/api/v1/jobs/{id}/print") return print_job(jobs, id, request.body());
  if (pattern == "/api/v1/spool") return list_spool(jobs, target);
  if (pattern == "/api/v1/spool/{id}") return spool_entry(jobs, request.method(), id);
  return std::nullopt;
}

}  // namespace countershade::server
