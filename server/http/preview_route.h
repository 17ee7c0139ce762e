#pragma once
// GET /api/v1/jobs/{id}/preview.png?kind=plain|enhanced|opaque|color&view=front|back|left|
// right|top&size=64..2048 (defaults enhanced, front, 512). The query is checked first (400
// naming the field), then the job (404 unknown, 409 not succeeded). A cached picture is
// answered at once; any other is rendered by the PreviewService off the I/O thread and
// answered when it is done.

#include <string>

#include "server/http/router.h"
#include "server/http/url.h"
#include "server/jobs/job_engine.h"
#include "server/jobs/preview_service.h"

namespace countershade::server {

/// The picture a query asks for; throws ApiError 400 naming the bad field.
PreviewRequest preview_request_from(const Target& target);

RouteResult preview_route(PreviewService& previews, const Router& router, const std::string& id,
                          const Target& target, unsigned version, bool keep_alive);

}  // namespace countershade::server
