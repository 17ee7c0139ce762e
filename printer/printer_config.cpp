#include "printer/printer_config.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/printers/builtin_profiles.h"

namespace countershade::printer {
namespace {

std::string percent_decode(std::string_view text, const std::string& field) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out.push_back(text[i]);
      continue;
    }
    unsigned value = 0;
    if (i + 2 >= text.size()) {
      throw ParamError(field, "truncated %-escape in URI");
    }
    const auto [ptr, ec] = std::from_chars(text.data() + i + 1, text.data() + i + 3, value, 16);
    if (ec != std::errc() || ptr != text.data() + i + 3) {
      throw ParamError(field, "bad %-escape in URI");
    }
    out.push_back(static_cast<char>(value));
    i += 2;
  }
  return out;
}

std::optional<std::uint16_t> parse_hex16(std::string_view text) {
  if (text.empty() || text.size() > 4) return std::nullopt;
  unsigned value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (ec != std::errc() || ptr != text.data() + text.size()) return std::nullopt;
  return static_cast<std::uint16_t>(value);
}

std::optional<long> parse_integer(std::string_view text) {
  long value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

// Splits "a=1&b=2" into pairs; every key must be one the caller knows.
template <typename Handler>
void for_each_query_pair(std::string_view query, const std::string& field, Handler&& handle) {
  while (!query.empty()) {
    const std::size_t end = std::min(query.find('&'), query.size());
    const std::string_view pair = query.substr(0, end);
    query.remove_prefix(std::min(end + 1, query.size()));
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    if (eq == std::string_view::npos)
      throw ParamError(field, "URI option without '=': " + std::string(pair));
    handle(std::string(pair.substr(0, eq)), percent_decode(pair.substr(eq + 1), field));
  }
}

HotFolderUri parse_hotfolder(std::string_view rest, const std::string& field) {
  // hotfolder:/path and hotfolder:///path are the same folder.
  if (rest.starts_with("//")) rest.remove_prefix(2);
  const std::size_t q = rest.find('?');
  const std::string_view path = rest.substr(0, q);
  HotFolderUri uri;
  uri.folder = percent_decode(path, field);
  if (uri.folder.empty() || !uri.folder.is_absolute()) {
    throw ParamError(field, "hot folder must be an absolute path, as in hotfolder:/srv/zprint/in");
  }
  uri.folder = uri.folder.lexically_normal();
  if (q != std::string_view::npos) {
    for_each_query_pair(rest.substr(q + 1), field,
                        [&](const std::string& key, const std::string& value) {
                          if (key != "pickup_timeout_s")
                            throw ParamError(field, "unknown hot-folder option '" + key + "'");
                          const auto seconds = parse_integer(value);
                          if (!seconds || *seconds < 0 || *seconds > 7 * 24 * 3600) {
                            throw ParamError(field, "pickup_timeout_s must be 0..604800 seconds");
                          }
                          uri.pickup_timeout = std::chrono::seconds(*seconds);
                        });
  }
  return uri;
}

UsbUri parse_usb(std::string_view rest, const std::string& field) {
  if (!rest.starts_with("//")) throw ParamError(field, "USB URI must start with usb://");
  rest.remove_prefix(2);
  const std::size_t q = rest.find('?');
  const std::string_view where = rest.substr(0, q);
  UsbUri uri;
  const std::size_t colon = where.find(':');
  const std::size_t slash = where.find('/');
  if (colon != std::string_view::npos && slash == std::string_view::npos) {
    uri.vendor_id = parse_hex16(where.substr(0, colon));
    uri.product_id = parse_hex16(where.substr(colon + 1));
    if (!uri.vendor_id || !uri.product_id) {
      throw ParamError(field, "USB URI needs VID:PID in hex, as in usb://1a2b:0450");
    }
  } else if (slash != std::string_view::npos && slash > 0 && slash + 1 < where.size()) {
    uri.manufacturer = percent_decode(where.substr(0, slash), field);
    uri.model = percent_decode(where.substr(slash + 1), field);
  } else {
    throw ParamError(field, "USB URI needs VID:PID or MFG/MDL, as in usb://1a2b:0450?serial=S");
  }
  if (q != std::string_view::npos) {
    for_each_query_pair(rest.substr(q + 1), field,
                        [&](const std::string& key, const std::string& value) {
                          if (key == "serial") {
                            uri.serial = value;
                          } else if (key == "interface") {
                            const auto number = parse_integer(value);
                            if (!number || *number < 0 || *number > 255)
                              throw ParamError(field, "interface must be 0..255");
                            uri.interface_number = static_cast<int>(*number);
                          } else {
                            throw ParamError(field, "unknown USB option '" + key + "'");
                          }
                        });
  }
  return uri;
}

PrinterConfig parse_printer_object(const nlohmann::json& object, const std::string& at,
                                   std::span<const PrinterProfile> profiles) {
  if (!object.is_object())
    throw ParamError(at,
                     "must be an object with name, uri, model, scattering_radius_mm and"
                     " auto_batch_minutes");
  const auto text = [&](const char* key, bool required) -> std::string {
    const auto it = object.find(key);
    if (it == object.end()) {
      if (required) throw ParamError(at + "." + key, "is required");
      return {};
    }
    if (!it->is_string()) throw ParamError(at + "." + key, "must be a string");
    return it->get<std::string>();
  };
  for (const auto& [key, value] : object.items()) {
    (void)value;
    if (key != "name" && key != "uri" && key != "model" && key != "scattering_radius_mm" &&
        key != "auto_batch_minutes") {
      std::string where = at;
      where += ".";
      where += key;
      throw ParamError(where, "unknown printer setting");
    }
  }
  PrinterConfig config;
  config.name = text("name", true);
  check_printer_name(config.name, at + ".name");
  config.uri = text("uri", true);
  config.device = parse_device_uri(config.uri, at + ".uri");
  // A profile of its own inline, or one by name.
  const auto model = object.find("model");
  if (model != object.end() && model->is_object()) {
    config.model = profile_from_json(*model, at + ".model");
    if (find_builtin_profile(config.model.name) != nullptr)
      throw ParamError(at + ".model.name",
                       "'" + config.model.name + "' is a built-in profile; name yours otherwise");
  } else {
    const std::string name = text("model", false);
    config.model = name.empty() ? default_profile() : printer_model(name, profiles, at + ".model");
  }
  if (const auto it = object.find("scattering_radius_mm"); it != object.end()) {
    // The same bound as a job's scattering.radius_mm (engine/pipeline/params.h), but a
    // calibrated material scatters: zero is refused.
    const std::string field = at + ".scattering_radius_mm";
    if (!it->is_number()) throw ParamError(field, "must be a number (mm)");
    const double radius = it->get<double>();
    if (!(radius > 0 && radius <= 50)) throw ParamError(field, "must be in (0, 50] mm");
    config.scattering_radius_mm = radius;
  }
  if (const auto it = object.find("auto_batch_minutes"); it != object.end()) {
    const std::string field = at + ".auto_batch_minutes";
    if (!it->is_number()) throw ParamError(field, "must be a number (minutes; 0 is off)");
    const double minutes = it->get<double>();
    if (!(minutes >= 0 && minutes <= 1440)) throw ParamError(field, "must be in [0, 1440] minutes");
    config.auto_batch_minutes = minutes;
  }
  return config;
}

}  // namespace

DeviceUri parse_device_uri(std::string_view uri, const std::string& field) {
  if (uri.starts_with("hotfolder:")) return parse_hotfolder(uri.substr(10), field);
  if (uri.starts_with("usb:")) return parse_usb(uri.substr(4), field);
  throw ParamError(field, "unsupported device URI '" + std::string(uri) +
                              "' (use hotfolder:/path or usb://VID:PID?serial=S)");
}

PrinterProfile printer_model(std::string_view name, std::span<const PrinterProfile> profiles,
                             const std::string& field) {
  for (const PrinterProfile& p : profiles)
    if (p.name == name) return p;
  if (const PrinterProfile* builtin = find_builtin_profile(name)) return *builtin;
  std::string known;
  for (const PrinterProfile& p : profiles) known += p.name + ", ";
  throw ParamError(field, "unknown printer model '" + std::string(name) + "' (known: " + known +
                              builtin_profile_names() + ")");
}

std::vector<PrinterProfile> parse_profiles(const nlohmann::json& config) {
  std::vector<PrinterProfile> profiles;
  if (!config.is_object()) return profiles;
  const auto it = config.find("profiles");
  if (it == config.end()) return profiles;
  if (!it->is_array()) throw ParamError("profiles", "must be an array of printer profiles");
  for (std::size_t i = 0; i < it->size(); ++i) {
    const std::string at = "profiles[" + std::to_string(i) + "]";
    PrinterProfile profile = profile_from_json((*it)[i], at);
    const bool taken = find_builtin_profile(profile.name) != nullptr ||
                       std::any_of(profiles.begin(), profiles.end(),
                                   [&](const PrinterProfile& p) { return p.name == profile.name; });
    if (taken)
      throw ParamError(at + ".name", "profile name '" + profile.name + "' is already taken");
    profiles.push_back(std::move(profile));
  }
  return profiles;
}

void check_printer_name(std::string_view name, const std::string& field) {
  if (!is_plain_name(name))
    throw ParamError(field, "printer name must be 1..64 characters of A-Z a-z 0-9 . _ -");
}

PrinterConfig parse_printer_argument(std::string_view argument) {
  const std::size_t eq = argument.find('=');
  if (eq == std::string_view::npos) {
    throw ParamError("--printer", "expected NAME=URI, as in lab-z450=hotfolder:/srv/zprint/in");
  }
  PrinterConfig config;
  config.name = std::string(argument.substr(0, eq));
  check_printer_name(config.name, "--printer");
  config.uri = std::string(argument.substr(eq + 1));
  config.device = parse_device_uri(config.uri, "--printer");
  config.model = default_profile();
  return config;
}

std::vector<PrinterConfig> parse_printers(const nlohmann::json& config,
                                          std::span<const PrinterProfile> given_profiles) {
  std::vector<PrinterConfig> printers;
  std::vector<PrinterProfile> profiles(given_profiles.begin(), given_profiles.end());
  const nlohmann::json* list = &config;
  if (config.is_object()) {
    for (PrinterProfile& own : parse_profiles(config)) profiles.push_back(std::move(own));
    const auto it = config.find("printers");
    if (it == config.end()) return printers;
    list = &*it;
  } else if (!config.is_array()) {
    throw ParamError("config", "must be a JSON object with \"printers\", or their array");
  }
  if (!list->is_array()) throw ParamError("printers", "must be an array");
  for (std::size_t i = 0; i < list->size(); ++i) {
    const std::string at = "printers[" + std::to_string(i) + "]";
    PrinterConfig printer = parse_printer_object((*list)[i], at, profiles);
    for (const auto& other : printers) {
      if (other.name == printer.name)
        throw ParamError(at + ".name", "duplicate printer name '" + printer.name + "'");
    }
    printers.push_back(std::move(printer));
  }
  return printers;
}

std::vector<PrinterConfig> load_printers_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw IoError("cannot open config " + file.string());
  nlohmann::json config;
  try {
    config = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw ParamError("config", file.string() + ": " + e.what());
  }
  return parse_printers(config);
}

void merge_printers(std::vector<PrinterConfig>& into, std::vector<PrinterConfig> more) {
  for (auto& printer : more) {
    const auto same = std::find_if(into.begin(), into.end(),
                                   [&](const PrinterConfig& p) { return p.name == printer.name; });
    if (same != into.end()) {
      *same = std::move(printer);
    } else {
      into.push_back(std::move(printer));
    }
  }
}

}  // namespace countershade::printer
