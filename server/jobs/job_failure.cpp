#include "server/jobs/job_failure.h"

#include <new>

#include "engine/base/errors.h"
#include "server/jobs/job_engine.h"
#include "server/utf8.h"

namespace countershade::server {
namespace {

JobFailure describe(std::exception_ptr error) noexcept {
  using Code = FailureCode;
  try {
    std::rethrow_exception(std::move(error));
  } catch (const MeshFormatError& e) {
    return {Code::unreadable_mesh, e.what()};
  } catch (const InvalidMeshError& e) {
    return {Code::invalid_mesh, e.what()};
  } catch (const ParamError& e) {
    return {Code::bad_params, e.what()};
  } catch (const DoesNotFitError& e) {
    return {Code::does_not_fit, e.what()};
  } catch (const PartTooLarge& e) {
    return {Code::does_not_fit, e.what()};
  } catch (const IoError& e) {
    return {Code::io_error, e.what()};
  } catch (const SolverError& e) {
    return {Code::solver_failed, e.what()};
  } catch (const Canceled& e) {
    return {Code::canceled, e.what()};
  } catch (const std::bad_alloc&) {
    return {Code::out_of_memory, "the server ran out of memory for this job"};
  } catch (const std::exception& e) {
    return {Code::internal, e.what()};
  } catch (...) {
    return {Code::internal, "unknown error"};
  }
}

}  // namespace

std::string_view failure_code_name(FailureCode code) {
  switch (code) {
    case FailureCode::unreadable_mesh:
      return "unreadable_mesh";
    case FailureCode::invalid_mesh:
      return "invalid_mesh";
    case FailureCode::bad_params:
      return "bad_params";
    case FailureCode::does_not_fit:
      return "does_not_fit";
    case FailureCode::io_error:
      return "io_error";
    case FailureCode::solver_failed:
      return "solver_failed";
    case FailureCode::canceled:
      return "canceled";
    case FailureCode::out_of_memory:
      return "out_of_memory";
    case FailureCode::internal:
      return "internal";
  }
  return "internal";
}

JobFailure job_failure_from(std::exception_ptr error) noexcept {
  auto failure = describe(std::move(error));
  try {
    failure.message = valid_utf8(failure.message);
  } catch (...) {
    failure.message = "(the error message could not be kept)";
  }
  return failure;
}

api::JobError to_api(const JobFailure& failure) {
  return {std::string(failure_code_name(failure.code)), failure.message};
}

}  // namespace countershade::server
