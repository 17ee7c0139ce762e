#pragma once
// HTTP policy, outside the I/O classes: the route table and request handling as plain
// functions from a request to a response. Sessions call match() on a request's header to
// learn how to read its body (an upload streams; everything else is read whole, small), then
// handle() or the upload pair begin_upload()/finish_upload().

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <boost/beast/http.hpp>

#include "server/config.h"
#include "server/http/api_error.h"
#include "server/http/auth.h"
#include "server/http/upload_receiver.h"
#include "server/http/url.h"
#include "server/jobs/build_service.h"
#include "server/jobs/job_queue.h"
#include "server/jobs/job_service.h"
#include "server/jobs/preview_service.h"
#include "server/jobs/task_pool.h"

namespace countershade::server {

namespace http = boost::beast::http;

using StringResponse = http::response<http::string_body>;
using FileResponse = http::response<http::file_body>;
/// The session hands its stream to an EventStream for this job or build.
struct EventStreamStart {
  std::string job_id;  // or build id
  std::uint64_t after_state_event = 0;
  EventSource* source = nullptr;  // the job service or the build service
};
/// A response made later, off the I/O thread (a preview being rendered). The session calls
/// start once; start's reply may be called from any thread, once (never, if the server stops).
struct DeferredResponse {
  using Ready = std::variant<StringResponse, FileResponse>;
  using Reply = std::function<void(Ready)>;
  std::function<void(Reply)> start;
};
using RouteResult = std::variant<StringResponse, FileResponse, EventStreamStart, DeferredResponse>;

enum class RouteKind { plain, upload };

struct RouteInfo {
  http::verb method;
  std::string_view pattern;  // "/api/v1/jobs/{id}" as in openapi.yaml
  RouteKind kind;
  bool needs_auth;
};

/// Every route served (the route table without its handlers), for the OpenAPI cross-check and
/// the auth tests.
const std::vector<RouteInfo>& routes();

/// An upload whose headers passed: reserved queue slot, receiver for the body.
struct UploadStart {
  std::string job_id;
  JobQueue::Reservation reservation;
  std::unique_ptr<UploadReceiver> receiver;
};

class Router {
 public:
  Router(const ServerConfig& config, JobService& service, BuildService& builds, Metrics& metrics);

  /// The route a request's method and target name, if any.
  std::optional<RouteKind> match(const http::request_header<>& header) const;
  RouteResult handle(const http::request<http::string_body>& request);

  /// Auth, headers and a queue slot, before any body byte. Throws ApiError.
  UploadStart begin_upload(const http::request<http::empty_body>& header);
  /// The body has been fed to start.receiver; stores and queues the job (201 or an error) on
  /// a commit thread: the fsyncs and the store's commit never hold up an I/O thread, so one
  /// slow disk does not stall every client.
  DeferredResponse finish_upload(UploadStart start, const http::request<http::buffer_body>& header);

  /// The response for an error, in the API's format.
  StringResponse error_response(const ApiError& error, unsigned version, bool keep_alive) const;

  /// Stops work that answers later (preview renders, upload commits, which finish first);
  /// before the I/O threads stop.
  void stop() {
    previews_.stop();
    commits_.join();
  }

 private:
  RouteResult dispatch(const http::request<http::string_body>& request, const Target& target);
  void require_auth(const http::request_header<>& header) const;
  StringResponse commit_upload(UploadStart& start, unsigned version, bool keep_alive);

  const ServerConfig& config_;
  JobService& service_;
  BuildService& builds_;
  Metrics& metrics_;
  Authenticator auth_;
  PreviewService previews_{config_, service_};
  TaskPool commits_{2};  // two at once: a slow commit does not hold up the next upload
};

}  // namespace countershade::server
