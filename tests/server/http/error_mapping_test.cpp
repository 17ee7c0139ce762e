// The one table from the job service's refusals to HTTP answers (server/http/error_mapping.h):
// each code has its status and its code string, and message and field pass unchanged.

#include "server/http/error_mapping.h"

#include <gtest/gtest.h>

#include <boost/beast/http/status.hpp>

#include "engine/base/errors.h"
#include "printer/spool/spooler.h"
#include "server/jobs/job_engine.h"
#include "server/jobs/job_failure.h"

namespace countershade::testing {
namespace {

namespace http = boost::beast::http;
using server::ServiceError;
using Code = server::ServiceErrorCode;

TEST(ErrorMapping, EveryServiceErrorHasItsStatusAndCode) {
  const struct {
    Code code;
    http::status status;
    const char* name;
  } table[] = {
      {Code::not_found, http::status::not_found, "not_found"},
      {Code::gone, http::status::gone, "gone"},
      {Code::wrong_state, http::status::conflict, "wrong_state"},
      {Code::already_finished, http::status::conflict, "already_finished"},
      {Code::bad_params, http::status::bad_request, "bad_params"},
      {Code::unknown_printer, http::status::bad_request, "unknown_printer"},
      {Code::bad_cursor, http::status::bad_request, "bad_cursor"},
      {Code::checksum_mismatch, http::status::unprocessable_entity, "checksum_mismatch"},
      {Code::unsupported_format, http::status::unsupported_media_type, "unsupported_format"},
      {Code::unreadable_mesh, http::status::unprocessable_entity, "unreadable_mesh"},
      {Code::invalid_mesh, http::status::unprocessable_entity, "invalid_mesh"},
      {Code::spool_unavailable, http::status::service_unavailable, "spool_unavailable"},
      {Code::no_preview, http::status::not_found, "no_preview"},
      {Code::stopping, http::status::service_unavailable, "stopping"},
      {Code::insufficient_space, http::status::insufficient_storage, "insufficient_storage"},
      {Code::part_too_large, http::status::unprocessable_entity, "part_too_large"},
      {Code::queue_full, http::status::service_unavailable, "queue_full"},
      {Code::bad_upload, http::status::bad_request, "bad_upload"},
      {Code::upload_too_large, http::status::payload_too_large, "upload_too_large"},
      {Code::unusable_upload, http::status::unprocessable_entity, "unusable_upload"},
      {Code::internal, http::status::internal_server_error, "internal"},
  };
  for (const auto& row : table) {
    SCOPED_TRACE(row.name);
    const auto answer = server::to_api_error(ServiceError(row.code, "why", "field"));
    EXPECT_EQ(answer.status(), row.status);
    EXPECT_EQ(answer.body().code, row.name);
    EXPECT_EQ(answer.body().message, "why");
    EXPECT_EQ(answer.body().field, "field");
  }
  EXPECT_FALSE(server::to_api_error(ServiceError(Code::not_found, "no job x")).body().field);
  // A finer reason names the error; the status stays the code's.
  const auto zip = server::to_api_error(
      ServiceError(Code::bad_upload, "ZIP entry '../x' climbs out", "file", "zip_path_traversal"));
  EXPECT_EQ(zip.status(), http::status::bad_request);
  EXPECT_EQ(zip.body().code, "zip_path_traversal");
}

ServiceError rethrown(std::exception_ptr error) {
  try {
    server::throw_as_service_error(std::move(error));
  } catch (const ServiceError& e) {
    return e;
  }
  ADD_FAILURE() << "not rethrown as a ServiceError";
  return ServiceError(Code::internal, "");
}

TEST(ErrorMapping, EngineAndSpoolerErrorsBecomeServiceErrors) {
  const auto params = rethrown(std::make_exception_ptr(ParamError("rays", "too many")));
  EXPECT_EQ(params.code(), Code::bad_params);
  EXPECT_EQ(params.field(), "rays");
  const auto format = rethrown(std::make_exception_ptr(server::UnsupportedFormat("no mesh")));
  EXPECT_EQ(format.code(), Code::unsupported_format);
  EXPECT_EQ(format.field(), "file");
  const auto invalid = rethrown(std::make_exception_ptr(InvalidMeshError("no face left")));
  EXPECT_EQ(invalid.code(), Code::invalid_mesh);
  EXPECT_EQ(invalid.field(), "file");
  EXPECT_EQ(rethrown(std::make_exception_ptr(printer::SpoolNotFound("x"))).code(), Code::not_found);
  EXPECT_EQ(rethrown(std::make_exception_ptr(printer::SpoolConflict("x"))).code(),
            Code::wrong_state);
  EXPECT_EQ(rethrown(std::make_exception_ptr(printer::SpoolRefused("x"))).code(),
            Code::spool_unavailable);
  EXPECT_EQ(rethrown(std::make_exception_ptr(ServiceError(Code::bad_cursor, "x"))).code(),
            Code::bad_cursor);
  // Anything else passes unchanged (the router answers it 500 and logs it).
  EXPECT_THROW(server::throw_as_service_error(std::make_exception_ptr(std::logic_error("x"))),
               std::logic_error);
}

// A failed job's error code: bad input has a code of its own, "internal" is left for our bugs.
TEST(ErrorMapping, EveryEngineErrorGivesAFailedJobItsCode) {
  using server::FailureCode;
  const struct {
    std::exception_ptr error;
    FailureCode code;
    const char* name;
  } table[] = {
      {std::make_exception_ptr(MeshFormatError({"scan.ply", 3, {}}, "bad")),
       FailureCode::unreadable_mesh, "unreadable_mesh"},
      {std::make_exception_ptr(InvalidMeshError("prepare: no valid face left")),
       FailureCode::invalid_mesh, "invalid_mesh"},
      {std::make_exception_ptr(ParamError("rays", "too many")), FailureCode::bad_params,
       "bad_params"},
      {std::make_exception_ptr(DoesNotFitError('z', 300, 200)), FailureCode::does_not_fit,
       "does_not_fit"},
      {std::make_exception_ptr(IoError("disk full")), FailureCode::io_error, "io_error"},
      {std::make_exception_ptr(SolverError("no convergence")), FailureCode::solver_failed,
       "solver_failed"},
      {std::make_exception_ptr(Canceled()), FailureCode::canceled, "canceled"},
      {std::make_exception_ptr(std::bad_alloc()), FailureCode::out_of_memory, "out_of_memory"},
      // Our own report read back, a broken precondition: bugs.
      {std::make_exception_ptr(ReportError("estimate", "missing")), FailureCode::internal,
       "internal"},
      {std::make_exception_ptr(Error("counter_shade: 3 AO values but 4 vertices")),
       FailureCode::internal, "internal"},
      {std::make_exception_ptr(std::logic_error("x")), FailureCode::internal, "internal"},
  };
  for (const auto& row : table) {
    SCOPED_TRACE(row.name);
    const auto failure = server::job_failure_from(row.error);
    EXPECT_EQ(failure.code, row.code);
    EXPECT_EQ(server::failure_code_name(failure.code), row.name);
  }
}

}  // namespace
}  // namespace countershade::testing
