#include "server/http/error_mapping.h"

#include <string_view>

namespace countershade::server {
namespace {

namespace http = boost::beast::http;

struct Answer {
  http::status status;
  std::string_view code;
};

Answer answer_for(ServiceErrorCode code) {
  using Code = ServiceErrorCode;
  switch (code) {
    case Code::not_found:
      return {http::status::not_found, "not_found"};
    case Code::gone:
      return {http::status::gone, "gone"};
    case Code::wrong_state:
      return {http::status::conflict, "wrong_state"};
    case Code::already_finished:
      return {http::status::conflict, "already_finished"};
    case Code::bad_params:
      return {http::status::bad_request, "bad_params"};
    case Code::unknown_printer:
      return {http::status::bad_request, "unknown_printer"};
    case Code::bad_cursor:
      return {http::status::bad_request, "bad_cursor"};
    case Code::checksum_mismatch:
      return {http::status::unprocessable_entity, "checksum_mismatch"};
    case Code::unsupported_format:
      return {http::status::unsupported_media_type, "unsupported_format"};
    case Code::unreadable_mesh:
      return {http::status::unprocessable_entity, "unreadable_mesh"};
    case Code::invalid_mesh:
      return {http::status::unprocessable_entity, "invalid_mesh"};
    case Code::spool_unavailable:
      return {http::status::service_unavailable, "spool_unavailable"};
    case Code::no_preview:
      return {http::status::not_found, "no_preview"};
    case Code::stopping:
      return {http::status::service_unavailable, "stopping"};
    case Code::insufficient_space:
      return {http::status::insufficient_storage, "insufficient_storage"};
    case Code::queue_full:
      return {http::status::service_unavailable, "queue_full"};
    case Code::part_too_large:
      return {http::status::unprocessable_entity, "part_too_large"};
    case Code::bad_upload:
      return {http::status::bad_request, "bad_upload"};
    case Code::upload_too_large:
      return {http::status::payload_too_large, "upload_too_large"};
    case Code::unusable_upload:
      return {http::status::unprocessable_entity, "unusable_upload"};
    case Code::internal:
      return {http::status::internal_server_error, "internal"};
  }
  return {http::status::internal_server_error, "internal"};
}

}  // namespace

ApiError to_api_error(const ServiceError& error) {
  const auto answer = answer_for(error.code());
  return ApiError(answer.status, error.reason().value_or(std::string(answer.code)), error.what(),
                  error.field());
}

}  // namespace countershade::server
