#pragma once
// api/openapi.yaml, embedded at build time: what GET /api/v1/openapi.yaml serves.

#include <string_view>

namespace countershade::api {

std::string_view openapi_yaml();

}  // namespace countershade::api
