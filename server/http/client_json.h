#pragma once
// JSON that a client sends (job params, request bodies), parsed with bounds: its size is
// capped by whoever read it (a header, a small multipart part, a small body), and its nesting
// depth here, before any document is built. nlohmann's parser itself is iterative, but
// copying, dumping and walking a document recurse, so 100000 '[' must never become one.

#include <cstddef>
#include <string_view>

#include <nlohmann/json.hpp>

namespace countershade::server {

/// Deeper than any document the API defines (params nest two levels). Depth as nlohmann's
/// parser callback counts it: the top-level value is 0, each enclosing container adds 1.
inline constexpr int kClientJsonMaxDepth = 32;

/// Parses `text`; throws ApiError 400 with code `code` naming `field` when it is not JSON,
/// nests deeper than `max_depth`, or (object_required) is not an object. The message says
/// where (nlohmann's byte offset) and never contains the client's bytes unsanitised.
nlohmann::json parse_client_json(std::string_view text, std::string_view field,
                                 std::string_view code, bool object_required = true,
                                 int max_depth = kClientJsonMaxDepth);

}  // namespace countershade::server
