#include "server/jobs/service_error.h"

#include "engine/base/errors.h"
#include "printer/spool/spooler.h"
#include "server/jobs/job_engine.h"

namespace countershade::server {

void throw_as_service_error(std::exception_ptr error) {
  using Code = ServiceErrorCode;
  try {
    std::rethrow_exception(std::move(error));
  } catch (const ParamError& e) {
    throw ServiceError(Code::bad_params, e.what(), e.key());
  } catch (const UnsupportedFormat& e) {
    throw ServiceError(Code::unsupported_format, e.what(), "file");
  } catch (const MeshFormatError& e) {
    throw ServiceError(Code::unreadable_mesh, e.what(), "file");
  } catch (const InvalidMeshError& e) {
    throw ServiceError(Code::invalid_mesh, e.what(), "file");
  } catch (const PartTooLarge& e) {
    throw ServiceError(Code::part_too_large, e.what(), "jobs");
  } catch (const printer::SpoolNotFound& e) {
    throw ServiceError(Code::not_found, e.what());
  } catch (const printer::SpoolConflict& e) {
    throw ServiceError(Code::wrong_state, e.what());
  } catch (const printer::SpoolRefused& e) {
    throw ServiceError(Code::spool_unavailable, e.what());
  }
}

}  // namespace countershade::server
