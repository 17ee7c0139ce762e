#pragma once
// What every fuzzer shares: a failed invariant is a finding, reported on stderr and turned into
// a crash so that libFuzzer saves the input; and the properties an error message must have to
// travel unchanged to the CLI and into the API's JSON (valid UTF-8, short).

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace countershade::fuzz {

[[noreturn]] inline void finding(std::string_view what, std::string_view detail = {}) {
  std::fprintf(stderr, "\nFUZZ FINDING: %.*s\n  %.*s\n", static_cast<int>(what.size()), what.data(),
               static_cast<int>(detail.size()), detail.data());
  std::abort();
}

inline void check(bool holds, std::string_view what, std::string_view detail = {}) {
  if (!holds) finding(what, detail);
}

/// Whether text is well-formed UTF-8 (no overlongs, surrogates or code points past U+10FFFF),
/// which is what nlohmann::json::dump() demands of every string it writes.
inline bool is_valid_utf8(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t length = 0;
    unsigned min = 0, code = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      length = 2, min = 0x80, code = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      length = 3, min = 0x800, code = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      length = 4, min = 0x10000, code = c & 0x07;
    } else {
      return false;
    }
    if (i + length > text.size()) return false;
    for (std::size_t k = 1; k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      if ((next & 0xC0) != 0x80) return false;
      code = (code << 6) | (next & 0x3F);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    i += length;
  }
  return true;
}

/// An error message fit to show a user and to put into a JSON reply.
inline void check_message(std::string_view message, std::size_t max_bytes) {
  check(!message.empty(), "empty error message");
  check(message.size() <= max_bytes, "error message too long", message.substr(0, 300));
  check(is_valid_utf8(message), "error message is not valid UTF-8 (breaks JSON replies)",
        message.substr(0, 300));
}

}  // namespace countershade::fuzz
