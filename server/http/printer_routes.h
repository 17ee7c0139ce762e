#pragma once
// The printer and spool routes, beside the router (router.cpp keeps only their table lines):
// GET /api/v1/printers, GET /api/v1/printer-models, POST /api/v1/jobs/{id}/print, GET
// /api/v1/spool, GET and DELETE /api/v1/spool/{id}. Plain functions from a request to a JSON
// answer; errors are thrown (as ApiError or the service's ServiceError) and answered by the router
// like every other.

#include <cstdint>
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

/// GET /api/v1/printers.
JsonReply list_printers(JobService& jobs);
/// GET /api/v1/printer-models: every profile the server knows, and the default one's name.
JsonReply list_printer_models(const JobService& jobs);
/// POST /api/v1/jobs/{id}/print; `id` is the path's {id} as matched, not yet checked.
JsonReply print_job(JobService& jobs, const std::string& id, const std::string& body);
/// GET /api/v1/spool?printer=&job_id=&state=&limit=.
JsonReply list_spool(JobService& jobs, const Target& target);
/// GET and DELETE /api/v1/spool/{id}; `id` as matched, not yet checked.
JsonReply get_spool_entry(JobService& jobs, const std::string& id);
JsonReply cancel_spool_entry(JobService& jobs, const std::string& id);

/// A spool entry id as the API writes it: a decimal integer from 1, without sign or leading
/// zeros; nullopt for anything else.
std::optional<std::int64_t> parse_spool_id(std::string_view text);

}  // namespace countershade::server
