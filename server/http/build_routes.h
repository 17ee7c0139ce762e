#pragma once
// The build routes, beside the router (router.cpp keeps only their table lines): POST and GET
// /api/v1/builds, GET and DELETE /api/v1/builds/{id}, its files (result.wrl, report.json,
// preview.png?view=top|front), POST /api/v1/builds/{id}/print. Plain functions from a request
// to an answer; errors are thrown (ApiError, or the service's ServiceError) and answered by the
// router like every other. A request's every refusal names its field.

#include <filesystem>
#include <optional>
#include <string>

#include "api/build.h"
#include "server/http/printer_routes.h"
#include "server/http/url.h"
#include "server/jobs/build_service.h"

namespace countershade::server {

/// The body of POST /api/v1/builds: {"jobs": [ids], "printer": NAME?, "gap_mm": 2,
/// "rotate": "quarter"|"none"}. Throws ApiError 400 naming the field: "body" (not JSON, not an
/// object), an unknown key, "jobs" (missing, not an array, empty), "jobs[i]" (not a string, or
/// a repeat), "gap_mm" (not a number in 0 .. 20), "rotate", "printer" (not a string).
api::BuildRequest parse_build_request(const std::string& body);

/// POST /api/v1/builds: 201 with the build.
JsonReply create_build(BuildService& builds, const std::string& body);
/// GET /api/v1/builds?limit=: newest first.
JsonReply list_builds(BuildService& builds, const Target& target);
/// GET /api/v1/builds/{id}; `id` as matched, not yet checked.
JsonReply get_build(BuildService& builds, const std::string& id);
/// DELETE /api/v1/builds/{id}: the canceled build's answer (200 queued, 202 running), or
/// nullopt when a finished build was removed (204).
std::optional<JsonReply> delete_build(BuildService& builds, const std::string& id);
/// POST /api/v1/builds/{id}/print with {"printer": NAME} or an empty body (the build's own).
JsonReply print_build(BuildService& builds, const std::string& id, const std::string& body);

/// A file of a succeeded build, to serve as it is.
struct BuildFile {
  std::filesystem::path path;
  std::string content_type;
  std::string download_name;  // "<first 8 of the id>-result.wrl"
};
/// result.wrl and report.json (`name`), preview.png?view=top|front (ApiError 400 "view").
BuildFile build_file(BuildService& builds, const std::string& id, const std::string& name,
                     const Target& target);

}  // namespace countershade::server
