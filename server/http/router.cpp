#include "server/http/router.h"

#include "api/job_list.h"
#include "api/openapi_document.h"
#include "server/http/build_routes.h"
#include "server/http/error_mapping.h"
#include "server/http/page_files.h"
#include "server/http/preview_route.h"
#include "server/http/printer_routes.h"
#include "server/jobs/client_paths.h"
#include "server/jobs/job_id.h"
#include "server/log.h"

namespace countershade::server {
namespace {

const std::string kJobs = "/api/v1/jobs";

StringResponse text_response(http::status status, std::string_view content_type, std::string body,
                             unsigned version, bool keep_alive) {
  StringResponse response{status, version};
  response.set(http::field::content_type, content_type);
  response.set(http::field::cache_control, "no-store");
  response.keep_alive(keep_alive);
  response.body() = std::move(body);
  response.prepare_payload();
  return response;
}

StringResponse json_response(http::status status, const nlohmann::json& body, unsigned version,
                             bool keep_alive) {
  // Sources are made valid UTF-8 where client bytes enter (server/utf8.h); replacing here too
  // means a miss still gives a valid document, never a throw that would become a 500.
  return text_response(status, "application/json",
                       body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), version,
                       keep_alive);
}

std::string content_type_of(const std::string& name) {
  if (name.ends_with(".wrl")) return "model/vrml";
  if (name.ends_with(".ply")) return "application/octet-stream";
  if (name.ends_with(".3mf")) return "model/3mf";
  if (name.ends_with(".obj")) return "model/obj";
  if (name.ends_with(".zip")) return "application/zip";
  if (name.ends_with(".png")) return "image/png";
  return "application/json";
}

ApiError no_job(const std::string& id) {
  return ApiError(http::status::not_found, "not_found", "no job " + id);
}

// ---- The handlers: one per route, each a plain function of the request -------------------

/// What a handler gets: the request, its parsed target, the route's pattern and the path's
/// {id}, and the parts of the server it may use.
struct Call {
  const http::request<http::string_body>& request;
  const Target& target;
  std::string_view pattern;
  const std::string& id;  // as matched, unchecked ("" for a route without {id})
  const ServerConfig& config;
  JobService& jobs;
  BuildService& builds;
  Metrics& metrics;
  PreviewService& previews;
  const Router& router;

  unsigned version() const { return request.version(); }
  bool keep_alive() const { return request.keep_alive(); }
  StringResponse json(http::status status, const nlohmann::json& body) const {
    return json_response(status, body, version(), keep_alive());
  }
  StringResponse json(const JsonReply& reply) const { return json(reply.status, reply.body); }
  /// The {id} of a job route: one that cannot be a job's is as unknown as a job that is not.
  const std::string& job_id() const {
    if (!is_valid_job_id(id)) throw no_job(id);
    return id;
  }
};

using Handler = RouteResult (*)(const Call&);

RouteResult page_file(const Call& call) {
  return serve_page_file(call.config.www_dir, call.pattern, call.request);
}

RouteResult healthz(const Call& call) {
  // The store is part of being healthy: a node that cannot reach it can neither take a job
  // nor say how one is doing.
  if (const auto reason = call.jobs.store_unreachable_reason()) {
    return call.json(http::status::service_unavailable,
                     {{"status", "unavailable"},
                      {"store", "unreachable"},
                      {"reason", hide_server_paths(*reason, {call.config.data_dir, "", ""})}});
  }
  return call.json(http::status::ok, {{"status", "ok"}});
}

RouteResult metrics(const Call& call) {
  return text_response(http::status::ok, "text/plain; version=0.0.4",
                       call.metrics.render(call.jobs.gauges()), call.version(), call.keep_alive());
}

RouteResult openapi(const Call& call) {
  return text_response(http::status::ok, "application/yaml", std::string(api::openapi_yaml()),
                       call.version(), call.keep_alive());
}

std::optional<api::JobState> state_query(const Target& target) {
  const auto text = target.get("state");
  if (!text) return std::nullopt;
  const auto state = api::job_state_from_string(*text);
  if (!state) {
    throw ApiError(http::status::bad_request, "bad_state",
                   "state must be queued, running, succeeded, failed or canceled", "state");
  }
  return state;
}

int limit_query(const Target& target) {
  const auto text = target.get("limit");
  if (!text) return 50;
  int limit = 0;
  try {
    limit = std::stoi(*text);
  } catch (const std::exception&) {
    limit = 0;
  }
  if (limit < 1 || limit > 200) {
    throw ApiError(http::status::bad_request, "bad_limit", "limit must be 1 .. 200", "limit");
  }
  return limit;
}

RouteResult list_jobs(const Call& call) {
  const auto state = state_query(call.target);
  const auto limit = limit_query(call.target);
  return call.json(http::status::ok, call.jobs.list(state, call.target.get("cursor"), limit));
}

RouteResult get_job(const Call& call) {
  const auto& id = call.job_id();
  auto document = call.jobs.job_document(id);
  if (!document) throw call.jobs.missing(id);
  return text_response(http::status::ok, "application/json", std::move(*document), call.version(),
                       call.keep_alive());
}

/// A canceled job's answer. Queued: canceled at once (200). Running: the engine stops at its
/// next checkpoint (202).
RouteResult canceled(const Call& call, const api::Job& job) {
  return call.json(job.state == api::JobState::canceled ? http::status::ok : http::status::accepted,
                   job);
}

RouteResult delete_job(const Call& call) {
  const auto job = call.jobs.cancel_or_remove(call.job_id());
  if (!job) {
    // Finished, and now removed: GET answers 410 from here on.
    StringResponse response{http::status::no_content, call.version()};
    response.keep_alive(call.keep_alive());
    response.prepare_payload();
    return response;
  }
  return canceled(call, *job);
}

/// Cancel only: a job that finished meanwhile is 409 already_finished, never removed, so a
/// click that races the job's end cannot delete the result (the page's Cancel uses this).
RouteResult cancel_job(const Call& call) {
  return canceled(call, call.jobs.cancel(call.job_id()));
}

/// The state event a reconnecting stream resumes after (0: from the start).
std::uint64_t last_event_id(const Call& call) {
  const auto last = call.request["Last-Event-ID"];
  if (last.empty()) return 0;
  const auto parsed = api::state_id_of(last);
  if (!parsed) {
    throw ApiError(http::status::bad_request, "bad_last_event_id",
                   "Last-Event-ID must be an id this server sent", "Last-Event-ID");
  }
  return *parsed;
}

RouteResult job_events(const Call& call) {
  const auto& id = call.job_id();
  if (!call.jobs.get(id)) throw call.jobs.missing(id);
  return EventStreamStart{id, last_event_id(call), &call.jobs};
}

RouteResult job_preview(const Call& call) {
  return preview_route(call.previews, call.router, call.job_id(), call.target, call.version(),
                       call.keep_alive());
}

RouteResult file_response(const Call& call, const std::filesystem::path& path,
                          std::string_view content_type, const std::string& download_name,
                          const std::string& missing) {
  FileResponse response{http::status::ok, call.version()};
  boost::beast::error_code ec;
  response.body().open(path.c_str(), boost::beast::file_mode::scan, ec);
  if (ec) throw ApiError(http::status::not_found, "not_found", missing);
  response.set(http::field::content_type, content_type);
  response.set(http::field::content_disposition, "attachment; filename=\"" + download_name + "\"");
  response.keep_alive(call.keep_alive());
  response.prepare_payload();
  return response;
}

/// result.wrl, .ply, .3mf, .obj and report.json: the last part of the pattern names the file.
RouteResult job_result(const Call& call) {
  const auto& id = call.job_id();
  const std::string name(call.pattern.substr(call.pattern.rfind('/') + 1));
  const auto path = call.jobs.result_file(id, name);
  // Made for textured results only: an untextured job says so rather than "missing".
  if (name == "result.png" && !std::filesystem::exists(path) &&
      std::filesystem::exists(path.parent_path() / "result.zip")) {
    throw ApiError(http::status::not_found, "several_textures",
                   "job " + id +
                       "'s texture is several images (result_1.png, ...): download "
                       "result.zip, which holds them with result.wrl");
  }
  if ((name == "result.zip" || name == "result.png") && !std::filesystem::exists(path)) {
    throw ApiError(http::status::not_found, "no_texture",
                   "job " + id + " has no textured result, so no " + name +
                       " (a mesh with vertex colours, or a flat base_color): download "
                       "result.wrl");
  }
  return file_response(call, path, content_type_of(name), id.substr(0, 8) + "-" + name,
                       name + " of job " + id + " is missing");
}

// Spool entry ids are numbers: printer_routes.h checks its own ids.
RouteResult printers(const Call& call) {
  return call.json(list_printers(call.jobs));
}
RouteResult printer_models(const Call& call) {
  return call.json(list_printer_models(call.jobs));
}
RouteResult print(const Call& call) {
  return call.json(print_job(call.jobs, call.id, call.request.body()));
}
RouteResult spool(const Call& call) {
  return call.json(list_spool(call.jobs, call.target));
}
RouteResult spool_entry(const Call& call) {
  return call.json(get_spool_entry(call.jobs, call.id));
}
RouteResult cancel_spool(const Call& call) {
  return call.json(cancel_spool_entry(call.jobs, call.id));
}

// The build routes (build_routes.h).
RouteResult create_build(const Call& call) {
  auto reply = countershade::server::create_build(call.builds, call.request.body());
  auto response = call.json(reply);
  response.set(http::field::location, "/api/v1/builds/" + reply.body["id"].get<std::string>());
  return response;
}
RouteResult list_builds(const Call& call) {
  return call.json(countershade::server::list_builds(call.builds, call.target));
}
RouteResult get_build(const Call& call) {
  return call.json(countershade::server::get_build(call.builds, call.id));
}
RouteResult delete_build(const Call& call) {
  if (auto reply = countershade::server::delete_build(call.builds, call.id)) {
    return call.json(*reply);
  }
  StringResponse response{http::status::no_content, call.version()};
  response.keep_alive(call.keep_alive());
  response.prepare_payload();
  return response;
}
RouteResult print_build(const Call& call) {
  return call.json(countershade::server::print_build(call.builds, call.id, call.request.body()));
}
RouteResult build_events(const Call& call) {
  if (!countershade::server::is_valid_job_id(call.id)) {
    throw ApiError(http::status::not_found, "not_found", "no build " + call.id);
  }
  (void)call.builds.require(call.id);  // 404, or 410 for a removed build
  return EventStreamStart{call.id, last_event_id(call), &call.builds};
}
/// result.wrl, report.json, preview.png: the last part of the pattern names the file.
RouteResult build_result(const Call& call) {
  const std::string name(call.pattern.substr(call.pattern.rfind('/') + 1));
  const auto file = build_file(call.builds, call.id, name, call.target);
  return file_response(call, file.path, file.content_type, file.download_name,
                       name + " of build " + call.id + " is missing");
}

// ---- The route table ------------------------------------------------------------------------

struct Route {
  RouteInfo info;
  Handler handler;
};

const std::vector<Route>& table() {
  using enum http::verb;
  constexpr auto plain = RouteKind::plain;
  static const std::vector<Route> routes = {
      {{get, "/", plain, false}, page_file},
      {{get, "/app.js", plain, false}, page_file},
      {{get, "/api.js", plain, false}, page_file},
      {{get, "/results.js", plain, false}, page_file},
      {{get, "/builds.js", plain, false}, page_file},
      {{get, "/style.css", plain, false}, page_file},
      {{get, "/healthz", plain, false}, healthz},
      {{get, "/metrics", plain, true}, metrics},
      {{get, "/api/v1/openapi.yaml", plain, false}, openapi},
      // The body streams to a file: begin_upload() and finish_upload(), never a handler.
      {{post, "/api/v1/jobs", RouteKind::upload, true}, nullptr},
      {{get, "/api/v1/jobs", plain, true}, list_jobs},
      {{get, "/api/v1/jobs/{id}", plain, true}, get_job},
      {{delete_, "/api/v1/jobs/{id}", plain, true}, delete_job},
      {{post, "/api/v1/jobs/{id}/cancel", plain, true}, cancel_job},
      {{get, "/api/v1/jobs/{id}/events", plain, true}, job_events},
      {{get, "/api/v1/jobs/{id}/result.wrl", plain, true}, job_result},
      {{get, "/api/v1/jobs/{id}/result.ply", plain, true}, job_result},
      {{get, "/api/v1/jobs/{id}/result.3mf", plain, true}, job_result},
      {{get, "/api/v1/jobs/{id}/result.obj", plain, true}, job_result},
      {{get, "/api/v1/jobs/{id}/result.zip", plain, true}, job_result},
      {{get, "/api/v1/jobs/{id}/result.png", plain, true}, job_result},
      {{get, "/api/v1/jobs/{id}/report.json", plain, true}, job_result},
      {{get, "/api/v1/jobs/{id}/preview.png", plain, true}, job_preview},
      {{post, "/api/v1/jobs/{id}/print", plain, true}, print},
      {{post, "/api/v1/builds", plain, true}, create_build},
      {{get, "/api/v1/builds", plain, true}, list_builds},
      {{get, "/api/v1/builds/{id}", plain, true}, get_build},
      {{delete_, "/api/v1/builds/{id}", plain, true}, delete_build},
      {{get, "/api/v1/builds/{id}/events", plain, true}, build_events},
      {{get, "/api/v1/builds/{id}/result.wrl", plain, true}, build_result},
      {{get, "/api/v1/builds/{id}/report.json", plain, true}, build_result},
      {{get, "/api/v1/builds/{id}/preview.png", plain, true}, build_result},
      {{post, "/api/v1/builds/{id}/print", plain, true}, print_build},
      {{get, "/api/v1/printers", plain, true}, printers},
      {{get, "/api/v1/printer-models", plain, true}, printer_models},
      {{get, "/api/v1/spool", plain, true}, spool},
      {{get, "/api/v1/spool/{id}", plain, true}, spool_entry},
      {{delete_, "/api/v1/spool/{id}", plain, true}, cancel_spool},
  };
  return routes;
}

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

struct Match {
  const Route* route = nullptr;
  std::string id;
  bool path_known = false;  // some route has this path (for 405)
};

Match find_route(http::verb method, std::string_view path) {
  Match match;
  for (const auto& route : table()) {
    std::string id;
    if (!path_matches(route.info.pattern, path, id)) continue;
    match.path_known = true;
    if (route.info.method == method) {
      match.route = &route;
      match.id = std::move(id);
      return match;
    }
  }
  return match;
}

/// A worker node runs jobs only: of the routes it answers just those that monitor it.
bool serves(const ServerConfig& config, const RouteInfo& route) {
  return config.role != ServerRole::worker || route.pattern == "/healthz" ||
         route.pattern == "/metrics";
}

Target parse_target_or_400(std::string_view target) {
  try {
    return parse_target(target);
  } catch (const std::invalid_argument& e) {
    throw ApiError(http::status::bad_request, "bad_target", e.what());
  }
}

}  // namespace

const std::vector<RouteInfo>& routes() {
  static const std::vector<RouteInfo> infos = [] {
    std::vector<RouteInfo> out;
    for (const auto& route : table()) out.push_back(route.info);
    return out;
  }();
  return infos;
}

Router::Router(const ServerConfig& config, JobService& service, BuildService& builds,
               Metrics& metrics)
    : config_(config),
      service_(service),
      builds_(builds),
      metrics_(metrics),
      auth_(config.tokens) {}

std::optional<RouteKind> Router::match(const http::request_header<>& header) const {
  try {
    const auto match = find_route(header.method(), parse_target(header.target()).path);
    // An upload to a worker node is read as a small body and refused by handle().
    if (match.route)
      return serves(config_, match.route->info) ? match.route->info.kind : RouteKind::plain;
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
    return dispatch(request, parse_target_or_400(request.target()));
  } catch (const ApiError& error) {
    return error_response(error, request.version(), request.keep_alive());
  } catch (const ServiceError& error) {
    return error_response(to_api_error(error), request.version(), request.keep_alive());
  } catch (const std::exception& e) {
    log_line("error", std::string(request.method_string()) + " " + std::string(request.target()) +
                          ": " + e.what());
    return error_response(ApiError(http::status::internal_server_error, "internal",
                                   hide_server_paths(e.what(), {config_.data_dir, "", ""})),
                          request.version(), request.keep_alive());
  }
}

RouteResult Router::dispatch(const http::request<http::string_body>& request,
                             const Target& target) {
  const auto match = find_route(request.method(), target.path);
  if (!match.route) {
    if (match.path_known) {
      throw ApiError(http::status::method_not_allowed, "method_not_allowed",
                     std::string(request.method_string()) + " is not allowed on " + target.path);
    }
    throw ApiError(http::status::not_found, "not_found", "no route " + target.path);
  }
  const auto& route = *match.route;
  if (!serves(config_, route.info)) {
    throw ApiError(http::status::not_found, "not_served",
                   "this node's role is worker: it answers /healthz and /metrics only; send "
                   "API requests to an api node");
  }
  if (route.info.needs_auth) require_auth(request);
  if (!route.handler) {
    // An upload route reached with its body read whole: the session streams these instead.
    throw ApiError(http::status::internal_server_error, "internal",
                   "no handler for " + std::string(route.info.pattern));
  }
  return route.handler(Call{request, target, route.info.pattern, match.id, config_, service_,
                            builds_, metrics_, previews_, *this});
}

UploadStart Router::begin_upload(const http::request<http::empty_body>& header) {
  require_auth(header);
  const Target target = parse_target_or_400(header.target());
  auto plan = plan_upload(header, target, config_.upload_limit_bytes);
  try {
    // A chunked upload has no length to check: its size counts once it is written.
    service_.require_space(plan.content_length.value_or(0));
    if (plan.params) service_.check_params(*plan.params);
  } catch (const ServiceError& error) {
    throw to_api_error(error);
  }
  auto reservation = service_.reserve();
  if (!reservation) {
    throw ApiError(http::status::service_unavailable, "queue_full",
                   "the job queue is full; retry later");
  }
  auto id = new_job_id();
  auto receiver = std::make_unique<UploadReceiver>(
      std::move(plan), service_.upload_path(id),
      UploadLimits{config_.request_body_limit_bytes, config_.upload_file_limit});
  return UploadStart{std::move(id), std::move(*reservation), std::move(receiver)};
}

DeferredResponse Router::finish_upload(UploadStart start,
                                       const http::request<http::buffer_body>& header) {
  auto upload = std::make_shared<UploadStart>(std::move(start));
  const unsigned version = header.version();
  const bool keep_alive = header.keep_alive();
  return DeferredResponse{[this, upload, version, keep_alive](DeferredResponse::Reply reply) {
    commits_.post([this, upload, version, keep_alive, reply = std::move(reply)] {
      reply(commit_upload(*upload, version, keep_alive));
    });
  }};
}

StringResponse Router::commit_upload(UploadStart& start, unsigned version, bool keep_alive) {
  try {
    auto uploaded = start.receiver->finish(start.job_id);
    metrics_.count_upload_bytes(uploaded.size_bytes);
    const auto job =
        service_.create(uploaded, start.receiver->params(), start.receiver->expected_sha256(),
                        std::move(start.reservation));
    auto response = json_response(http::status::created, job, version, keep_alive);
    response.set(http::field::location, kJobs + "/" + job.id);
    return response;
  } catch (const ApiError& error) {
    return error_response(error, version, keep_alive);
  } catch (const ServiceError& error) {
    return error_response(to_api_error(error), version, keep_alive);
  } catch (const std::exception& e) {
    // Off the I/O thread nothing else would answer: the client would wait for its timeout.
    log_line("error", "upload " + start.job_id + ": " + e.what());
    return error_response(ApiError(http::status::internal_server_error, "internal",
                                   hide_server_paths(e.what(), {config_.data_dir, "", ""})),
                          version, keep_alive);
  }
}

}  // namespace countershade::server
