#include "printer/printer_config.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/printers/builtin_profiles.h"

namespace cp = countershade::printer;
using countershade::ParamError;

namespace {

std::string field_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.key();
  }
  return "<no error>";
}

TEST(PrinterConfig, HotFolderUri) {
  const auto device = cp::parse_device_uri("hotfolder:/srv/zprint/in");
  const auto& folder = std::get<cp::HotFolderUri>(device);
  EXPECT_EQ(folder.folder, "/srv/zprint/in");
  EXPECT_EQ(folder.pickup_timeout.count(), 0);
  const auto waiting = std::get<cp::HotFolderUri>(
      cp::parse_device_uri("hotfolder:///srv/z%20print/?pickup_timeout_s=90"));
  EXPECT_EQ(waiting.folder, "/srv/z print/");
  EXPECT_EQ(waiting.pickup_timeout.count(), 90);
  EXPECT_THROW(cp::parse_device_uri("hotfolder:relative/path"), ParamError);
  EXPECT_THROW(cp::parse_device_uri("hotfolder:/x?wait=3"), ParamError);
  EXPECT_THROW(cp::parse_device_uri("hotfolder:/x?pickup_timeout_s=-1"), ParamError);
}

TEST(PrinterConfig, UsbUri) {
  const auto by_id = std::get<cp::UsbUri>(cp::parse_device_uri("usb://1A2b:0450?serial=Z450-0001"));
  EXPECT_EQ(by_id.vendor_id, 0x1a2b);
  EXPECT_EQ(by_id.product_id, 0x0450);
  EXPECT_EQ(by_id.serial, "Z450-0001");
  const auto by_name = std::get<cp::UsbUri>(
      cp::parse_device_uri("usb://Z%20Corporation/ZPrinter%20450?interface=1"));
  EXPECT_EQ(by_name.manufacturer, "Z Corporation");
  EXPECT_EQ(by_name.model, "ZPrinter 450");
  EXPECT_EQ(by_name.interface_number, 1);
  EXPECT_FALSE(by_name.vendor_id);
  for (const char* bad : {"usb:1a2b:0450", "usb://1a2b", "usb://xyz:0450", "usb://12345:1",
                          "usb://1a2b:0450?colour=red", "usb://A/", "usb://%zz/M", "usb://A%2"}) {
    EXPECT_THROW(cp::parse_device_uri(bad), ParamError) << bad;
  }
  EXPECT_EQ(field_of([] { cp::parse_device_uri("ipp://host/printer", "printers[0].uri"); }),
            "printers[0].uri");
}

TEST(PrinterConfig, CommandLineArgument) {
  const auto p = cp::parse_printer_argument("lab-z450=hotfolder:/srv/zprint/in");
  EXPECT_EQ(p.name, "lab-z450");
  EXPECT_EQ(p.uri, "hotfolder:/srv/zprint/in");
  EXPECT_EQ(p.model.name, "z450");
  EXPECT_GT(p.model.volume.z_mm, 0);
  EXPECT_EQ(field_of([] { cp::parse_printer_argument("no-equals-sign"); }), "--printer");
  EXPECT_EQ(field_of([] { cp::parse_printer_argument("bad name=hotfolder:/x"); }), "--printer");
  EXPECT_EQ(field_of([] { cp::parse_printer_argument("=hotfolder:/x"); }), "--printer");
}

TEST(PrinterConfig, JsonNamesTheFailingField) {
  const auto ok = cp::parse_printers(nlohmann::json::parse(R"({"printers": [
      {"name": "lab-z450", "uri": "hotfolder:/srv/zprint/in", "model": "z450"},
      {"name": "usb-z450", "uri": "usb://1a2b:0450"}]})"));
  ASSERT_EQ(ok.size(), 2u);
  EXPECT_EQ(ok[1].model.name, "z450");
  EXPECT_TRUE(cp::parse_printers(nlohmann::json::object()).empty());
  // The array alone, as the server's config keeps it.
  EXPECT_EQ(cp::parse_printers(nlohmann::json::parse(R"([{"name": "a", "uri": "hotfolder:/x"}])"))
                .at(0)
                .name,
            "a");
  const auto field = [](const char* text) {
    return field_of([&] { cp::parse_printers(nlohmann::json::parse(text)); });
  };
  EXPECT_EQ(field(R"({"printers": {}})"), "printers");
  EXPECT_EQ(field(R"({"printers": [7]})"), "printers[0]");
  EXPECT_EQ(field(R"({"printers": [{"uri": "hotfolder:/x"}]})"), "printers[0].name");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": 3}]})"), "printers[0].uri");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": "lpd://x"}]})"), "printers[0].uri");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": "hotfolder:/x", "model": "z650"}]})"),
            "printers[0].model");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": "hotfolder:/x", "colour": 1}]})"),
            "printers[0].colour");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": "hotfolder:/x"},
                                   {"name": "a", "uri": "hotfolder:/y"}]})"),
            "printers[1].name");
}

TEST(PrinterConfig, ScatteringRadiusIsOptionalPositiveAndNamedWhenBad) {
  const auto printers = cp::parse_printers(nlohmann::json::parse(R"({"printers": [
      {"name": "a", "uri": "hotfolder:/x", "scattering_radius_mm": 0.25},
      {"name": "b", "uri": "hotfolder:/y"}]})"));
  ASSERT_EQ(printers.size(), 2u);
  EXPECT_EQ(printers[0].scattering_radius_mm, 0.25);
  EXPECT_FALSE(printers[1].scattering_radius_mm);
  EXPECT_FALSE(cp::parse_printer_argument("c=hotfolder:/z").scattering_radius_mm);
  const auto field = [](const char* radius) {
    const std::string text = std::string(R"({"printers": [{"name": "a", "uri": "hotfolder:/x",
        "scattering_radius_mm": )") +
                             radius + "}]}";
    return field_of([&] { cp::parse_printers(nlohmann::json::parse(text)); });
  };
  for (const char* bad : {"0", "-0.1", "51", "\"0.3\"", "null"})
    EXPECT_EQ(field(bad), "printers[0].scattering_radius_mm") << bad;
}

TEST(PrinterConfig, AutoBatchMinutesIsOffByDefaultAllowsFractionsAndIsNamedWhenBad) {
  const auto printers = cp::parse_printers(nlohmann::json::parse(R"({"printers": [
      {"name": "a", "uri": "hotfolder:/x", "auto_batch_minutes": 0.02},
      {"name": "b", "uri": "hotfolder:/y", "auto_batch_minutes": 30},
      {"name": "c", "uri": "hotfolder:/z"}]})"));
  ASSERT_EQ(printers.size(), 3u);
  EXPECT_EQ(printers[0].auto_batch_minutes, 0.02);
  EXPECT_EQ(printers[1].auto_batch_minutes, 30);
  EXPECT_EQ(printers[2].auto_batch_minutes, 0);
  EXPECT_EQ(cp::parse_printer_argument("d=hotfolder:/w").auto_batch_minutes, 0);
  const auto field = [](const char* minutes) {
    const std::string text =
        std::string(
            R"({"printers": [{"name": "a", "uri": "hotfolder:/x", "auto_batch_minutes": )") +
        minutes + "}]}";
    return field_of([&] { cp::parse_printers(nlohmann::json::parse(text)); });
  };
  for (const char* bad : {"-1", "-0.01", "1441", "\"5\"", "null", "true"})
    EXPECT_EQ(field(bad), "printers[0].auto_batch_minutes") << bad;
}

TEST(PrinterConfig, CommandLineReplacesConfigByName) {
  std::vector<cp::PrinterConfig> printers = {cp::parse_printer_argument("a=hotfolder:/one"),
                                             cp::parse_printer_argument("b=hotfolder:/two")};
  cp::merge_printers(printers, {cp::parse_printer_argument("a=usb://1a2b:0450"),
                                cp::parse_printer_argument("c=hotfolder:/three")});
  ASSERT_EQ(printers.size(), 3u);
  EXPECT_EQ(printers[0].uri, "usb://1a2b:0450");
  EXPECT_EQ(printers[2].name, "c");
}

}  // namespace

// Printer profiles (issue 16): a built-in one by name, one of the config's own "profiles" by
// name, or one inline; every mistake names its field path.
constexpr const char* kLabProfile = R"({"name": "lab-cjp", "volume_mm": [250, 380, 200],
    "layer_mm": [0.1], "speed": {"mm_per_hour": [28, 28, 28]}, "formats": ["vrml"]})";

TEST(PrinterConfig, ModelsNameBuiltInOwnOrInlineProfiles) {
  const std::string text = std::string(R"({"profiles": [)") + kLabProfile + R"(],
      "printers": [
        {"name": "hp", "uri": "hotfolder:/hp", "model": "hp-jet-fusion-580"},
        {"name": "cjp", "uri": "hotfolder:/cjp", "model": "lab-cjp"},
        {"name": "big", "uri": "hotfolder:/big", "model": {"name": "big-bed",
          "volume_mm": [500, 400, 300], "layer_mm": [0.1, 0.2],
          "speed": {"layers_per_minute": [1, 2, 3]}, "formats": ["3mf", "obj"]}},
        {"name": "z", "uri": "hotfolder:/z"}]})";
  const auto config = nlohmann::json::parse(text);
  const auto printers = cp::parse_printers(config);
  ASSERT_EQ(printers.size(), 4u);
  EXPECT_EQ(printers[0].model, *countershade::find_builtin_profile("hp-jet-fusion-580"));
  EXPECT_EQ(printers[1].model.name, "lab-cjp");
  EXPECT_EQ(printers[1].model.volume, (countershade::BuildVolume{250, 380, 200}));
  EXPECT_EQ(printers[2].model.name, "big-bed");
  EXPECT_EQ(printers[2].model.layer_choices_mm, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(printers[3].model, countershade::default_profile());
  // The server's config keeps its profiles beside the printers' array.
  const auto profiles = cp::parse_profiles(config);
  ASSERT_EQ(profiles.size(), 1u);
  EXPECT_EQ(cp::parse_printers(config["printers"], profiles)[1].model, printers[1].model);
  EXPECT_EQ(cp::printer_model("lab-cjp", profiles).name, "lab-cjp");
  EXPECT_EQ(cp::printer_model("z450", profiles), countershade::default_profile());
}

TEST(PrinterConfig, ProfileMistakesNameTheirField) {
  const auto field = [](const std::string& text) {
    return field_of([&] { cp::parse_printers(nlohmann::json::parse(text)); });
  };
  const std::string lab = kLabProfile;
  EXPECT_EQ(field(R"({"profiles": {}})"), "profiles");
  EXPECT_EQ(field(R"({"profiles": [7]})"), "profiles[0]");
  EXPECT_EQ(field(R"({"profiles": [)" + lab + "," + lab + "]}"), "profiles[1].name");
  // A built-in name means the built-in printer: one's own needs another.
  std::string z450 = lab;
  z450.replace(z450.find("lab-cjp"), 7, "z450");
  EXPECT_EQ(field(R"({"profiles": [)" + z450 + "]}"), "profiles[0].name");
  std::string slow = lab;
  slow.replace(slow.find("[28, 28, 28]"), 12, "[28, 20, 28]");
  EXPECT_EQ(field(R"({"profiles": [)" + slow + "]}"), "profiles[0].speed.mm_per_hour");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": "hotfolder:/x", "model": "lab-cjp"}]})"),
            "printers[0].model");
  EXPECT_EQ(
      field(R"({"printers": [{"name": "a", "uri": "hotfolder:/x", "model": {"name": "m"}}]})"),
      "printers[0].model.volume_mm");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": "hotfolder:/x", "model": )" + z450 + "}]}"),
            "printers[0].model.name");
  EXPECT_EQ(field(R"({"printers": [{"name": "a", "uri": "hotfolder:/x", "model": 450}]})"),
            "printers[0].model");
}
