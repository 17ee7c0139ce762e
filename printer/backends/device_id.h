#pragma once
// The IEEE-1284 device ID a printer reports (USB printer class GET_DEVICE_ID): "KEY:value;"
// pairs such as "MFG:Z Corporation;MDL:ZPrinter 450;CMD:ZPL;SN:Z450-0001;". Keys are matched
// case-insensitively and the long spellings (MANUFACTURER, MODEL, COMMAND SET, SERIALNUMBER) map
// to the short ones. The parser accepts any bytes (it is fuzzed): values are trimmed, a missing
// final ';' is tolerated, pairs without ':' and empty keys are skipped, the first of duplicate
// keys wins, and nothing beyond kMaxDeviceIdBytes is read.

#include <cstddef>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace countershade::printer {

/// USB's length prefix is 16 bits; no real device ID comes near it.
inline constexpr std::size_t kMaxDeviceIdBytes = 65535;

struct DeviceId {
  /// Every pair, keyed by the upper-case short key ("MFG", "MDL", "CMD", "SN", "CLS", "DES").
  std::map<std::string, std::string> fields;

  std::string manufacturer() const { return value("MFG"); }
  std::string model() const { return value("MDL"); }
  std::string command_set() const { return value("CMD"); }
  std::string serial() const { return value("SN"); }
  std::string value(const std::string& key) const;
};

DeviceId parse_device_id(std::string_view text);

/// Decodes a GET_DEVICE_ID reply: a 2-byte big-endian length that counts itself, then the text.
/// Returns nullopt when the length is shorter than 2 or longer than the bytes received; some
/// devices send a little-endian length, which is accepted when only that reading fits.
std::optional<std::string> device_id_from_reply(std::span<const unsigned char> reply);

}  // namespace countershade::printer
