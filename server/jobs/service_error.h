#pragma once
// Why the job service refuses a request, in its own terms: a code, a message for people and the
// request field at fault. The service knows nothing of HTTP; server/http/error_mapping.h gives
// each code its status and its name in the API, in one place.

#include <exception>
#include <optional>
#include <stdexcept>
#include <string>

namespace countershade::server {

enum class ServiceErrorCode {
  not_found,           // no such job, spool entry or preview file
  gone,                // the job existed and was removed (deleted, or by retention)
  wrong_state,         // the job or entry is not in a state that allows it
  already_finished,    // a cancel of a job that has finished (succeeded, failed, canceled)
  bad_params,          // a parameter (the engine's or the print request's) is refused
  unknown_printer,     // no configured printer has the name asked for
  bad_cursor,          // a list cursor this server did not give
  checksum_mismatch,   // the upload is not what its expected SHA-256 says
  unsupported_format,  // the upload is no mesh format the engine reads
  unreadable_mesh,     // the upload's header cannot be parsed
  invalid_mesh,        // the mesh parses but holds nothing to work on
  spool_unavailable,   // the spool refuses: full, stopping, or run by another process
  no_preview,          // the job keeps nothing to render previews from
  stopping,            // the server is stopping; retry later
  insufficient_space,  // the upload would leave less free space than the reserve
  part_too_large,      // a build's part fits the printer's volume in no allowed turn
  queue_full,          // no room in the queue; retry later
  bad_upload,          // the upload is malformed: a ZIP that is not one, an unsafe entry name
  upload_too_large,    // the upload unpacks to more than the limit
  unusable_upload,     // well formed but no job can come of it: no mesh, two, a zip bomb
  internal,            // anything else
};

class ServiceError : public std::runtime_error {
 public:
  ServiceError(ServiceErrorCode code, const std::string& message,
               std::optional<std::string> field = std::nullopt,
               std::optional<std::string> reason = std::nullopt)
      : std::runtime_error(message),
        code_(code),
        field_(std::move(field)),
        reason_(std::move(reason)) {}

  ServiceErrorCode code() const { return code_; }
  /// The parameter or form field at fault, if any ("print.printer", "file", "cursor").
  const std::optional<std::string>& field() const { return field_; }
  /// A finer reason than the code, which the API then names instead ("zip_path_traversal" for
  /// bad_upload): the status stays the code's, the client learns what to fix.
  const std::optional<std::string>& reason() const { return reason_; }

 private:
  ServiceErrorCode code_;
  std::optional<std::string> field_;
  std::optional<std::string> reason_;
};

/// Rethrows an engine or spooler error met while serving a request as the ServiceError it means:
/// ParamError bad_params naming its key, UnsupportedFormat, MeshFormatError and InvalidMeshError
/// naming "file", SpoolNotFound not_found, SpoolConflict wrong_state, SpoolRefused
/// spool_unavailable. A ServiceError and anything else are rethrown unchanged.
[[noreturn]] void throw_as_service_error(std::exception_ptr error);

}  // namespace countershade::server
