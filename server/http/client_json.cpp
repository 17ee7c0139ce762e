#include "server/http/client_json.h"

#include <string>

#include "server/http/api_error.h"

namespace countershade::server {
namespace {

namespace http = boost::beast::http;

struct TooDeep {};

}  // namespace

nlohmann::json parse_client_json(std::string_view text, std::string_view field,
                                 std::string_view code, bool object_required, int max_depth) {
  const std::string name(field);
  const auto fail = [&](const std::string& message) {
    return ApiError(http::status::bad_request, std::string(code), name + ": " + message, name);
  };
  // The callback sees every event with its depth before the value is stored, so a document
  // too deep is refused at the first level past the limit.
  const nlohmann::json::parser_callback_t check_depth =
      [max_depth](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
        if (depth > max_depth) throw TooDeep{};
        return true;
      };
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text, check_depth);
  } catch (const TooDeep&) {
    throw fail("nested deeper than " + std::to_string(max_depth) + " levels");
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("not valid JSON: ") + e.what());
  }
  if (object_required && !json.is_object()) throw fail("must be a JSON object");
  return json;
}

}  // namespace countershade::server
