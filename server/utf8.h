#pragma once
// Client bytes that end up in a JSON document (error messages that quote a request, mesh
// errors that quote a file) must be valid UTF-8: nlohmann::json::dump throws on anything else,
// which would turn an answer into a 500. Invalid sequences become U+FFFD.

#include <string>
#include <string_view>

namespace countershade::server {

/// True when `text` is well-formed UTF-8 (no overlongs, surrogates or code points > U+10FFFF).
bool is_valid_utf8(std::string_view text);
/// `text` with every ill-formed sequence replaced by U+FFFD; valid text is returned unchanged.
std::string valid_utf8(std::string_view text);

}  // namespace countershade::server
