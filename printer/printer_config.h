#pragma once
// Printers by name: a CUPS-style device URI and a printer profile. Two kinds of URI:
//   hotfolder:/srv/zprint/in[?pickup_timeout_s=120]      a folder a printer's software watches
//   usb://1a2b:0450[?serial=S][&interface=N]               a USB printer-class device by VID:PID
//   usb://Z%20Corporation/ZPrinter%20450[?serial=S]       ... or by the 1284 device ID's MFG/MDL
// From JSON: {"printers": [{"name": "lab-z450", "uri": "hotfolder:/srv/zprint/in",
// "model": "z450"}]} and from "NAME=URI" command-line strings (the default profile, z450).
// "model" names a built-in profile (engine/printers/builtin_profiles.h) or one of the config's
// own, given beside the printers or inline (engine/printers/printer_profile.h has the fields):
//   {"profiles": [{"name": "lab-cjp", "volume_mm": [254, 381, 203], ...}],
//    "printers": [{"name": "a", "uri": "...", "model": "lab-cjp"},
//                 {"name": "b", "uri": "...", "model": {"name": "big", "volume_mm": ...}}]}
// Errors are ParamError naming the field ("printers[1].uri", "profiles[0].speed") or the
// argument.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/printers/printer_profile.h"

namespace countershade::printer {

struct HotFolderUri {
  std::filesystem::path folder;  // absolute
  /// Wait this long for the consumer to take the file; zero: done once it is in the folder.
  std::chrono::seconds pickup_timeout{0};
};

struct UsbUri {
  std::optional<std::uint16_t> vendor_id, product_id;  // both or neither
  std::string manufacturer, model;                     // 1284 MFG/MDL, when matched by name
  std::string serial;                                  // empty: any
  std::optional<int> interface_number;                 // empty: the first printer interface
};

using DeviceUri = std::variant<HotFolderUri, UsbUri>;

/// Throws ParamError(field, ...) for anything it cannot use.
DeviceUri parse_device_uri(std::string_view uri, const std::string& field = "uri");

struct PrinterConfig {
  std::string name;
  std::string uri;  // as configured
  DeviceUri device;
  PrinterProfile model;  // what its jobs are sized, checked and estimated for
  /// The material's scattering radius as `countershade calibrate fit` measured it (the engine's
  /// Gaussian radius, scattering.radius_mm), 0 < r <= 50 mm; unset: not calibrated. Jobs for
  /// this printer that set no scattering.radius_mm of their own use it.
  std::optional<double> scattering_radius_mm;
  /// Auto-batching (issue 14): a print of one job to this printer waits up to this long for
  /// others, and the waiting jobs are packed into builds and printed together. 0: off (each
  /// print is spooled at once). A fraction is allowed (0.02 is 1.2 s); at most 1440 (a day).
  double auto_batch_minutes = 0;
};

/// A profile by name: one of `profiles` (a config's own), else a built-in one. Throws
/// ParamError(field) naming the known ones.
PrinterProfile printer_model(std::string_view name, std::span<const PrinterProfile> profiles,
                             const std::string& field = "model");

/// The "profiles" array of a config object (absent: none). A name used twice, or one of a
/// built-in profile, is an error: a name means one printer.
std::vector<PrinterProfile> parse_profiles(const nlohmann::json& config);

/// Names are 1..64 characters of [A-Za-z0-9._-], so they are safe in URLs and file names.
void check_printer_name(std::string_view name, const std::string& field = "name");

/// "NAME=URI" as given to --printer.
PrinterConfig parse_printer_argument(std::string_view argument);

/// The "printers" array of a config object (absent: none), or that array itself. Duplicate names
/// are an error. Their models may name `profiles` and, in a config object, its own "profiles".
std::vector<PrinterConfig> parse_printers(const nlohmann::json& config,
                                          std::span<const PrinterProfile> profiles = {});

/// Reads a JSON config file and parses its "printers". Throws IoError / ParamError.
std::vector<PrinterConfig> load_printers_file(const std::filesystem::path& file);

/// Adds or replaces (by name) printers from the command line over those of a config file.
void merge_printers(std::vector<PrinterConfig>& into, std::vector<PrinterConfig> more);

}  // namespace countershade::printer
