#include "server/http/router.h"

#include "api/job_list.h"
#include "api/openapi_document.h"
#include "server/http/page_files.h"
#include "server/http/preview_route.h"
#include "server/http/printer_routes.h"
#include "server/jobs/job_id.h"
#include "server/log.h"

namespace countershade::server {
namespace {

const std::string kJobs = "/api/v1/jobs";

struct Match {
  const RouteInfo* route = nullptr;
  std::string id;
  bool path_known = false;  // some route has this path (for 405)
};

bool path_matches(std::string_view pattern, std::string_view path, std::string& id) {
  const auto brace = pattern.find("{id}");
  if (brace == std::string_view::npos) return pattern == path;
  const auto prefix = pattern.substr(0, brace);
  const auto suffix = pattern.substr(brace + 4);
  if (path.size() <= prefix.size() + suffix.size() || path.substr(0, prefix.size()) != prefix ||
      path.substr(path.size() - suffix.size()) != suffix) {
    return false;
  }
  const auto middle = path.substr(prefix.size(), path.size() - prefix.size() - suffix.size());
  if (middle.find('/') != std::string_view::npos) return false;
  id = std::string(middle);
  return true;
}

Match find_route(http::verb method, std::string_view path) {
  Match match;
  for (const auto& route : routes()) {
    std::string id;
    if (!path_matches(route.pattern, path, id)) continue;
    match.path_known = true;
    if (route.method == method) {
      match.route = &route;
      match.id = std::move(id);
      return match;
    }
  }
  return match;
}

StringResponse text_response(http::status status, std::string content_type, std::string body,
                             unsigned version, bool keep_alive) {
  StringResponse response{status, version};
  response.set(http::field::content_type, std::move(content_type));
  response.set(http::field::cache_control, "no-store");
  response.keep_alive(keep_alive);
  response.body() = std::move(body);
  response.prepare_payload();
  return response;
}

StringResponse json_response(http::status status, const nlohmann::json& body, unsigned version,
                             bool keep_alive) {
  // Sources are made valid UTF-8 where client bytes enter (server/http/utf8.h); replacing here
  // too means a miss still gives a valid document, never a throw that would become a 500.
  return text_response(status, "application/json",
                       body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), version,
                       keep_alive);
}

std::string content_type_of(const std::string& name) {
  if (name.ends_with(".wrl")) return "model/vrml";
  if (name.ends_with(".ply")) return "application/octet-stream";
  return "application/json";
}

}  // namespace

const std::vector<RouteInfo>& routes() {
  static const std::vector<RouteInfo> table = {
      {http::verb::get, "/", RouteKind::plain, false},
      {http::verb::get, "/app.js", RouteKind::plain, false},
      {http::verb::get, "/api.js", RouteKind::plain, false},
      {http::verb::get, "/results.js", RouteKind::plain, false},
      {http::verb::get, "/style.css", RouteKind::plain, false},
      {http::verb::get, "/healthz", RouteKind::plain, false},
      {http::verb::get, "/metrics", RouteKind::plain, true},
      {http::verb::get, "/api/v1/openapi.yaml", RouteKind::plain, false},
      {http::verb::post, "/api/v1/jobs", RouteKind::upload, true},
      {http::verb::get, "/api/v1/jobs", RouteKind::plain, true},
      {http::verb::get, "/api/v1/jobs/{id}", RouteKind::plain, true},
      {http::verb::delete_, "/api/v1/jobs/{id}", RouteKind::plain, true},
      {http::verb::get, "/api/v1/jobs/{id}/events", RouteKind::plain, true},
      {http::verb::get, "/api/v1/jobs/{id}/result.wrl", RouteKind::plain, true},
      {http::verb::get, "/api/v1/jobs/{id}/result.ply", RouteKind::plain, true},
      {http::verb::get, "/api/v1/jobs/{id}/report.json", RouteKind::plain, true},
      {http::verb::get, "/api/v1/jobs/{id}/preview.png", RouteKind::plain, true},
      {http::verb::post, "/api/v1/jobs/{id}/print", RouteKind::plain, true},
      {http::verb::get, "/api/v1/printers", RouteKind::plain, true},
      {http::verb::get, "/api/v1/spool", RouteKind::plain, true},
      {http::verb::get, "/api/v1/spool/{id}", RouteKind::plain, true},
      {http::verb::delete_, "/api/v1/spool/{id}", RouteKind::plain, true},
  };
  return table;
}

Router::Router(const ServerConfig& config, JobService& service, Metrics& metrics)
    : config_(config), service_(service), metrics_(metrics), auth_(config.tokens) {}

std::optional<RouteKind> Router::match(const http::request_header<>& header) const {
  try {
    const auto match = find_route(header.method(), parse_target(header.target()).path);
    if (match.route) return match.route->kind;
  } catch (const std::invalid_argument&) {
  }
  return std::nullopt;
}

void Router::require_auth(const http::request_header<>& header) const {
  if (!auth_.allows(header[http::field::authorization], header["X-Api-Key"])) {
    throw ApiError(http::status::unauthorized, "unauthorized",
                   "send a valid token as 'Authorization: Bearer TOKEN' or 'X-Api-Key: TOKEN'");
  }
}

StringResponse Router::error_response(const ApiError& error, unsigned version,
                                      bool keep_alive) const {
  auto response = json_response(error.status(), error.body(), version, keep_alive);
  if (error.status() == http::status::service_unavailable) {
    response.set(http::field::retry_after, std::to_string(config_.retry_after.count()));
  } else if (error.status() == http::status::unauthorized) {
    response.set(http::field::www_authenticate, "Bearer realm=\"countershade\"");
  }
  return response;
}

RouteResult Router::handle(const http::request<http::string_body>& request) {
  try {
    Target target;
    try {
      target = parse_target(request.target());
    } catch (const std::invalid_argument& e) {
      throw ApiError(http::status::bad_request, "bad_target", e.what());
    }
    return dispatch(request, target);
  } catch (const ApiError& error) {
    return error_response(error, request.version(), request.keep_alive());
  } catch (const std::exception& e) {
    log_line("error", std::string(request.method_string()) + " " + std::string(request.target()) +
                          ": " + e.what());
    return error_response(ApiError(http::status::internal_server_error, "internal", e.what()),
                          request.version(), request.keep_alive());
  }
}

RouteResult Router::dispatch(const http::request<http::string_body>& request,
                             const Target& target) {
  const auto version = request.version();
  const bool keep_alive = request.keep_alive();
  const auto match = find_route(request.method(), target.path);
  if (!match.route) {
    if (match.path_known) {
      throw ApiError(http::status::method_not_allowed, "method_not_allowed",
                     std::string(request.method_string()) + " is not allowed on " + target.path);
    }
    throw ApiError(http::status::not_found, "not_found", "no route " + target.path);
  }
  if (match.route->needs_auth) require_auth(request);
  const std::string_view pattern = match.route->pattern;
  const std::string& id = match.id;
  // Before the job-id check: spool entry ids are numbers (printer_routes.h checks its ids).
  if (auto reply = handle_printer_route(service_, request, target, pattern, id)) {
    return json_response(reply->status, reply->body, version, keep_alive);
  }
  if (!id.empty() && !is_valid_job_id(id)) {
    throw ApiError(http::status::not_found, "not_found", "no job " + id);
  }

  if (is_page_route(pattern)) return serve_page_file(config_.www_dir, pattern, request);
  if (pattern == "/healthz") {
    return json_response(http::status::ok, {{"status", "ok"}}, version, keep_alive);
  }
  if (pattern == "/metrics") {
    return text_response(http::status::ok, "text/plain; version=0.0.4",
                         metrics_.render(service_.gauges()), version, keep_alive);
  }
  if (pattern == "/api/v1/openapi.yaml") {
    return text_response(http::status::ok, "application/yaml", std::string(api::openapi_yaml()),
                         version, keep_alive);
  }
  if (pattern == kJobs) {
    std::optional<api::JobState> state;
    if (const auto text = target.get("state")) {
      state = api::job_state_from_string(*text);
      if (!state) {
        throw ApiError(http::status::bad_request, "bad_state",
                       "state must be queued, running, succeeded, failed or canceled", "state");
      }
    }
    int limit = 50;
    if (const auto text = target.get("limit")) {
      try {
        limit = std::stoi(*text);
      } catch (const std::exception&) {
        limit = 0;
      }
      if (limit < 1 || limit > 200) {
        throw ApiError(http::status::bad_request, "bad_limit", "limit must be 1 .. 200", "limit");
      }
    }
    const auto page = service_.list(state, target.get("cursor"), limit);
    return json_response(http::status::ok, page, version, keep_alive);
  }
  if (pattern == "/api/v1/jobs/{id}") {
    if (request.method() == http::verb::delete_) {
      const auto job = service_.cancel(id);
      const auto status =
          job.state == api::JobState::canceled ? http::status::ok : http::status::accepted;
      return json_response(status, job, version, keep_alive);
    }
    auto document = service_.job_document(id);
    if (!document) throw ApiError(http::status::not_found, "not_found", "no job " + id);
    return text_response(http::status::ok, "application/json", std::move(*document), version,
                         keep_alive);
  }
  if (pattern == "/api/v1/jobs/{id}/events") {
    if (!service_.get(id)) throw ApiError(http::status::not_found, "not_found", "no job " + id);
    std::uint64_t after = 0;
    if (const auto last = request["Last-Event-ID"]; !last.empty()) {
      const auto parsed = api::state_id_of(last);
      if (!parsed) {
        throw ApiError(http::status::bad_request, "bad_last_event_id",
                       "Last-Event-ID must be an id this server sent", "Last-Event-ID");
      }
      after = *parsed;
    }
    return EventStreamStart{id, after};
  }
  if (pattern == "/api/v1/jobs/{id}/preview.png")
    return preview_route(previews_, *this, id, target, version, keep_alive);
  // The result files.
  const std::string name(pattern.substr(pattern.rfind('/') + 1));
  const auto path = service_.result_file(id, name);
  FileResponse response{http::status::ok, version};
  boost::beast::error_code ec;
  response.body().open(path.c_str(), boost::beast::file_mode::scan, ec);
  if (ec) {
    throw ApiError(http::status::not_found, "not_found", name + " of job " + id + " is missing");
  }
  response.set(http::field::content_type, content_type_of(name));
  response.set(http::field::content_disposition,
               "attachment; filename=\"" + id.substr(0, 8) + "-" + name + "\"");
  response.keep_alive(keep_alive);
  response.prepare_payload();
  return response;
}

UploadStart Router::begin_upload(const http::request<http::empty_body>& header) {
  require_auth(header);
  Target target;
  try {
    target = parse_target(header.target());
  } catch (const std::invalid_argument& e) {
    throw ApiError(http::status::bad_request, "bad_target", e.what());
  }
  auto plan = plan_upload(header, target, config_.upload_limit_bytes);
  if (plan.params) service_.check_params(*plan.params);
  auto reservation = service_.reserve();
  if (!reservation) {
    throw ApiError(http::status::service_unavailable, "queue_full",
                   "the job queue is full; retry later");
  }
  auto id = new_job_id();
  auto receiver = std::make_unique<UploadReceiver>(std::move(plan), service_.upload_path(id),
                                                   config_.request_body_limit_bytes);
  return UploadStart{std::move(id), std::move(*reservation), std::move(receiver)};
}

StringResponse Router::finish_upload(UploadStart start,
                                     const http::request<http::buffer_body>& header) {
  try {
    auto uploaded = start.receiver->finish(start.job_id);
    metrics_.count_upload_bytes(uploaded.size_bytes);
    const auto job =
        service_.create(uploaded, start.receiver->params(), start.receiver->expected_sha256(),
                        std::move(start.reservation));
    auto response =
        json_response(http::status::created, job, header.version(), header.keep_alive());
    response.set(http::field::location, kJobs + "/" + job.id);
    return response;
  } catch (const ApiError& error) {
    return error_response(error, header.version(), header.keep_alive());
  }
}

}  // namespace countershade::server
