#include "printer/backends/device_id.h"

#include <algorithm>
#include <cctype>

namespace countershade::printer {
namespace {

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\0';
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

std::string canonical_key(std::string_view key) {
  std::string upper;
  upper.reserve(key.size());
  for (char c : key)
    upper.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  if (upper == "MANUFACTURER") return "MFG";
  if (upper == "MODEL") return "MDL";
  if (upper == "COMMAND SET" || upper == "COMMANDSET") return "CMD";
  if (upper == "SERIALNUMBER" || upper == "SERIAL NUMBER" || upper == "SERN") return "SN";
  if (upper == "CLASS") return "CLS";
  if (upper == "DESCRIPTION") return "DES";
  return upper;
}

}  // namespace

std::string DeviceId::value(const std::string& key) const {
  const auto it = fields.find(key);
  return it == fields.end() ? std::string() : it->second;
}

DeviceId parse_device_id(std::string_view text) {
  DeviceId id;
  if (text.size() > kMaxDeviceIdBytes) text = text.substr(0, kMaxDeviceIdBytes);
  // Pairs end at ';'; the key ends at the first ':' (values may contain further colons).
  while (!text.empty()) {
    const std::size_t end = std::min(text.find(';'), text.size());
    const std::string_view pair = text.substr(0, end);
    text.remove_prefix(std::min(end + 1, text.size()));
    const std::size_t colon = pair.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view key = trim(pair.substr(0, colon));
    if (key.empty()) continue;
    id.fields.emplace(canonical_key(key), std::string(trim(pair.substr(colon + 1))));
  }
  return id;
}

std::optional<std::string> device_id_from_reply(std::span<const unsigned char> reply) {
  if (reply.size() < 2) return std::nullopt;
  const std::size_t big = (std::size_t{reply[0]} << 8) | reply[1];
  const std::size_t little = (std::size_t{reply[1]} << 8) | reply[0];
  std::size_t length = 0;
  if (big >= 2 && big <= reply.size()) {
    length = big;
  } else if (little >= 2 && little <= reply.size()) {
    length = little;
  } else {
    return std::nullopt;
  }
  return std::string(reinterpret_cast<const char*>(reply.data()) + 2, length - 2);
}

}  // namespace countershade::printer
