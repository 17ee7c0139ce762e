#pragma once
// The one error document of the API: {"error": {"code", "message", "field"?}}.

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace countershade::api {

struct ErrorBody {
  std::string code;                  // stable, e.g. "bad_params", "queue_full"
  std::string message;               // for people
  std::optional<std::string> field;  // the parameter or form field at fault, if any
};

void to_json(nlohmann::json& json, const ErrorBody& error);
void from_json(const nlohmann::json& json, ErrorBody& error);

}  // namespace countershade::api
