#include "server/http/error_mapping.h"

#include "engine/base/errors.h"
#include "server/http/utf8.h"
#include "server/jobs/job_engine.h"

namespace countershade::server {

namespace http = boost::beast::http;

namespace {

// Engine messages quote the input file, whose bytes may be anything.
api::JobError describe(std::exception_ptr error) noexcept {
  try {
    std::rethrow_exception(error);
  } catch (const MeshFormatError& e) {
    return {"unreadable_mesh", e.what()};
  } catch (const ParamError& e) {
    return {"bad_params", e.what()};
  } catch (const DoesNotFitError& e) {
    return {"does_not_fit", e.what()};
  } catch (const IoError& e) {
    return {"io_error", e.what()};
  } catch (const SolverError& e) {
    return {"solver_failed", e.what()};
  } catch (const Cancelled& e) {
    return {"canceled", e.what()};
  } catch (const std::bad_alloc&) {
    return {"out_of_memory", "the server ran out of memory for this job"};
  } catch (const std::exception& e) {
    return {"internal", e.what()};
  } catch (...) {
    return {"internal", "unknown error"};
  }
}

}  // namespace

api::JobError job_error_from(std::exception_ptr error) noexcept {
  auto described = describe(error);
  try {
    described.message = valid_utf8(described.message);
  } catch (...) {
    described.message = "(the error message could not be kept)";
  }
  return described;
}

void throw_as_api_error(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const ParamError& e) {
    throw ApiError(http::status::bad_request, "bad_params", e.what(), e.key());
  } catch (const UnsupportedFormat& e) {
    throw ApiError(http::status::unsupported_media_type, "unsupported_format", e.what(), "file");
  } catch (const MeshFormatError& e) {
    throw ApiError(http::status::unprocessable_entity, "unreadable_mesh", e.what(), "file");
  }
}

}  // namespace countershade::server
