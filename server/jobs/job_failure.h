#pragma once
// Why a run ended without a result, as the job service branches on it (a stop is not a
// failure), and the error a failed job shows: each engine error has one stable code.

#include <exception>
#include <string>
#include <string_view>

#include "api/job.h"

namespace countershade::server {

enum class FailureCode {
  unreadable_mesh,
  invalid_mesh,  // read, but nothing to work on (every face degenerate, no vertex)
  bad_params,
  does_not_fit,
  io_error,
  solver_failed,
  canceled,  // the run was stopped: by its user, or by a server shutdown
  out_of_memory,
  internal,
};

/// The code as the job's "error" shows it ("unreadable_mesh", "canceled", ...).
std::string_view failure_code_name(FailureCode code);

struct JobFailure {
  FailureCode code = FailureCode::internal;
  std::string message;  // valid UTF-8 (engine messages quote the input file)
};

/// What a run that ended with this exception failed of. Never throws.
JobFailure job_failure_from(std::exception_ptr error) noexcept;

/// The failure as the job's document and events show it.
api::JobError to_api(const JobFailure& failure);

}  // namespace countershade::server
