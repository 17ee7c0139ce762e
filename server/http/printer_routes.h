#pragma once
// The printer and spool routes, beside the router (router.cpp keeps only their table lines
// and one call): GET /api/v1/printers, POST /api/v1/jobs/{id}/print, GET /api/v1/spool,
// GET and DELETE /api/v1/spool/{id}. Plain functions from a request to a JSON answer; errors
// are thrown as ApiError and answered by the router like every other.

#include <optional>
#include <string>
#include <string_view>

#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

#include "server/http/url.h"
#include "server/jobs/job_service.h"

namespace countershade::server {

struct JsonReply {
  boost::beast::http::status status;
  nlohmann::json body;
};

/// The answer when `pattern` is one of the printer routes, else nullopt. `id` is the path's
/// {id} as matched (a job id for /print, a spool entry id for /spool/{id}), not yet checked.
std::optional<JsonReply> handle_printer_route(
    JobService& jobs, const boost::beast::http::request<boost::beast::http::string_body>& request,
    const Target& target, std::string_view pattern, const std::string& id);

/// A spool entry id as the API writes it: a decimal integer from 1, without sign or leading
/// zeros; nullopt for anything else.
std::optional<std::int64_t> parse_spool_id(std::string_view text);

}  // namespace countershade::server
