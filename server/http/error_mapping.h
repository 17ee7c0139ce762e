#pragma once
// The one place where the job service's refusals get their HTTP meaning: each ServiceErrorCode
// has its status and its code in the API's error document.

#include "server/http/api_error.h"
#include "server/jobs/service_error.h"

namespace countershade::server {

/// not_found 404, wrong_state 409, bad_params / unknown_printer / bad_cursor 400,
/// checksum_mismatch / unreadable_mesh 422, unsupported_format 415, spool_unavailable /
/// stopping 503 (with Retry-After), no_preview 404, internal 500; message and field unchanged.
ApiError to_api_error(const ServiceError& error);

}  // namespace countershade::server
