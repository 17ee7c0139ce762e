// libFuzzer target: the IEEE-1284 device ID parser (printer/backends/device_id.h) on the bytes of a
// GET_DEVICE_ID reply. The reply decoder must return exactly the bytes after the length it
// chose, and never more than were received; the ID parser must keep its promises: upper-case
// keys without ':' or ';', trimmed values without ';', the first of duplicate keys kept, and
// every key traceable to a pair in the text.

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>

#include "fuzz_check.h"
#include "printer/backends/device_id.h"

namespace {

bool is_trim_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\0';
}

std::string upper(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

void check_parsed(std::string_view text) {
  using countershade::fuzz::check;
  const countershade::printer::DeviceId id = countershade::printer::parse_device_id(text);
  const std::string upper_text = upper(text.substr(0, countershade::printer::kMaxDeviceIdBytes));
  for (const auto& [key, value] : id.fields) {
    check(!key.empty(), "empty key");
    check(key.find_first_of(":;") == std::string::npos, "key holds ':' or ';'", key);
    check(key == upper(key), "key is not upper case", key);
    check(value.find(';') == std::string::npos, "value holds ';'", value);
    check(value.empty() || (!is_trim_space(value.front()) && !is_trim_space(value.back())),
          "value is not trimmed", value);
    static constexpr std::string_view kAliased[] = {"MFG", "MDL", "CMD", "SN", "CLS", "DES"};
    const bool aliased =
        std::find(std::begin(kAliased), std::end(kAliased), key) != std::end(kAliased);
    check(aliased || upper_text.find(key) != std::string::npos, "key not found in the text", key);
    check(upper_text.find(upper(value)) != std::string::npos, "value not found in the text", value);
  }
  check(id.fields.size() <= text.size() / 2 + 1, "more pairs than the text can hold");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using countershade::fuzz::check;
  const std::span<const unsigned char> reply(data, size);
  if (const auto text = countershade::printer::device_id_from_reply(reply)) {
    check(size >= 2 && text->size() <= size - 2, "decoded more bytes than the reply holds");
    check(std::memcmp(text->data(), data + 2, text->size()) == 0,
          "decoded bytes differ from the reply");
    const std::size_t big = (std::size_t{data[0]} << 8) | data[1];
    const std::size_t little = (std::size_t{data[1]} << 8) | data[0];
    check(text->size() + 2 == big || text->size() + 2 == little,
          "decoded length matches neither byte order");
    check_parsed(*text);
  }
  check_parsed(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
