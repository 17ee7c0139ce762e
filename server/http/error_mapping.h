#pragma once
// The one place where engine errors get their meaning for the service: the error code and
// message a failed job shows, and the HTTP answer to an upload the engine refuses.

#include <exception>

#include "api/job.h"
#include "server/http/api_error.h"

namespace countershade::server {

/// What a job that ended with this exception shows in "error". Never throws.
api::JobError job_error_from(std::exception_ptr error) noexcept;

/// Rethrows an engine error met while accepting an upload as the ApiError to answer:
/// ParamError 400 naming the key, UnsupportedFormat 415, MeshFormatError 422, else rethrows.
[[noreturn]] void throw_as_api_error(std::exception_ptr error);

}  // namespace countershade::server
