// Which printer's calibrated radius a job's params take, and when they keep their own.
#include "server/jobs/printer_radius.h"

#include <gtest/gtest.h>

namespace countershade::server {
namespace {

using nlohmann::json;

printer::PrinterConfig printer_with(const std::string& name, std::optional<double> radius) {
  printer::PrinterConfig p;
  p.name = name;
  p.scattering_radius_mm = radius;
  return p;
}

TEST(PrinterRadius, FillsTheTargetPrintersRadius) {
  const std::vector printers{printer_with("a", 0.2), printer_with("b", 0.4)};
  EXPECT_EQ(with_printer_radius(json{{"rays", 16}}, printers, "b"),
            (json{{"rays", 16}, {"scattering", {{"radius_mm", 0.4}}}}));
  EXPECT_EQ(with_printer_radius(json::object(), printers, std::nullopt),
            (json{{"scattering", {{"radius_mm", 0.2}}}}));
  // Beside other scattering settings.
  EXPECT_EQ(with_printer_radius(json{{"scattering", {{"model", "heat"}}}}, printers, "a"),
            (json{{"scattering", {{"model", "heat"}, {"radius_mm", 0.2}}}}));
}

TEST(PrinterRadius, KeepsTheJobsOwnRadiusAndWhatItCannotRead) {
  const std::vector printers{printer_with("a", 0.2)};
  const json own{{"scattering", {{"radius_mm", 0.9}}}};
  EXPECT_EQ(with_printer_radius(own, printers, "a"), own);
  const json odd{{"scattering", 3}};
  EXPECT_EQ(with_printer_radius(odd, printers, "a"), odd);
}

TEST(PrinterRadius, NoRadiusWithoutACalibratedPrinter) {
  const json params{{"rays", 16}};
  EXPECT_EQ(with_printer_radius(params, {}, std::nullopt), params);
  EXPECT_EQ(with_printer_radius(params, {printer_with("a", std::nullopt)}, std::nullopt), params);
  // A job for an uncalibrated printer does not take another printer's material.
  EXPECT_EQ(
      with_printer_radius(params, {printer_with("a", 0.2), printer_with("b", std::nullopt)}, "b"),
      params);
}

}  // namespace
}  // namespace countershade::server
