#include "api/error_body.h"

namespace countershade::api {

void to_json(nlohmann::json& json, const ErrorBody& error) {
  nlohmann::json inner{{"code", error.code}, {"message", error.message}};
  if (error.field) inner["field"] = *error.field;
  json = nlohmann::json{{"error", std::move(inner)}};
}

void from_json(const nlohmann::json& json, ErrorBody& error) {
  const auto& inner = json.at("error");
  error.code = inner.at("code").get<std::string>();
  error.message = inner.at("message").get<std::string>();
  error.field.reset();
  if (inner.contains("field") && !inner.at("field").is_null()) {
    error.field = inner.at("field").get<std::string>();
  }
}

}  // namespace countershade::api
