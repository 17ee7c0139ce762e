// The job ticket made from the engine's report: every figure the operator needs, taken from
// the typed report; a broken report is refused before any ticket is made.
#include "printer/spool/job_ticket.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>

#include "engine/base/errors.h"
#include "engine/pipeline/enhance.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

EnhanceReport real_report() {
  Params p;
  p.rays = 16;
  p.height_mm = 30;
  return enhance(testing::make_icosphere(1.0, 2), p).report;
}

TEST(JobTicket, CarriesTheReportsEstimateAndParams) {
  const EnhanceReport report = real_report();
  const nlohmann::json t =
      printer::make_ticket(printer::ticket_info_from_report(report, "job/1", "ball"));
  const PrintSummary& print = report.estimate;
  EXPECT_EQ(t["job_id"], "job/1");
  EXPECT_EQ(t["part_name"], "ball");
  EXPECT_EQ(t["size_mm"], nlohmann::json({print.size_mm.x, print.size_mm.y, print.size_mm.z}));
  EXPECT_EQ(t["layers"], 295);  // ceil(30 / 0.102)
  EXPECT_DOUBLE_EQ(t["layer_mm"].get<double>(), 0.102);
  EXPECT_DOUBLE_EQ(t["estimated_minutes"].get<double>(), print.estimate.minutes_nominal);
  EXPECT_DOUBLE_EQ(t["drying_minutes"].get<double>(), default_profile().post_print_minutes);
  EXPECT_EQ(t["params"], params_to_json(report.params));
  EXPECT_EQ(t["printer_model"], "z450");
}

// Every built-in profile: a 30 mm ball prepared for it gets a ticket with that printer's layers,
// minutes and drying or cooling (issue 16).
TEST(JobTicket, FollowsEachPrinterProfile) {
  for (const PrinterProfile& profile : builtin_profiles()) {
    Params p;
    p.rays = 16;
    p.height_mm = 30;
    p.printer = profile;
    p.layer_mm = profile.layer_choices_mm.front();
    const EnhanceReport report = enhance(testing::make_icosphere(1.0, 2), p).report;
    const nlohmann::json t =
        printer::make_ticket(printer::ticket_info_from_report(report, "job/3", "ball"), profile);
    const double layer = profile.layer_choices_mm.front();
    const long layers = std::lround(std::ceil(30 / layer * (1 - 1e-12)));
    EXPECT_EQ(t["printer_model"], profile.name);
    EXPECT_EQ(t["layers"], layers) << profile.name;
    EXPECT_DOUBLE_EQ(t["layer_mm"].get<double>(), layer) << profile.name;
    EXPECT_NEAR(t["size_mm"][2].get<double>(), 30.0, 1e-4) << profile.name;
    EXPECT_NEAR(t["estimated_minutes"].get<double>(),
                estimate_print(30.0, layer, profile).minutes_nominal, 1e-9)
        << profile.name;
    EXPECT_DOUBLE_EQ(t["drying_minutes"].get<double>(), profile.post_print_minutes) << profile.name;
    EXPECT_EQ(t["params"]["printer_model"], profile.name);
  }
}

TEST(JobTicket, SameFromTheSavedReport) {
  const EnhanceReport report = real_report();
  const auto saved = nlohmann::json::parse(to_json(report).dump(2));
  EXPECT_EQ(printer::make_ticket(
                printer::ticket_info_from_report(report_from_json(saved), "job/1", "ball")),
            printer::make_ticket(printer::ticket_info_from_report(report, "job/1", "ball")));
}

TEST(JobTicket, WithoutAReportHasNamesOnly) {
  const nlohmann::json t = printer::make_ticket(printer::ticket_info("job/2", "part"));
  EXPECT_EQ(t, nlohmann::json({{"job_id", "job/2"},
                               {"part_name", "part"},
                               {"params", nlohmann::json::object()},
                               {"printer_model", "z450"}}));
}

TEST(JobTicket, ABrokenReportIsRefusedNamingTheMember) {
  auto saved = to_json(real_report());
  saved["estimate"]["size_mm"].erase("y");
  try {
    report_from_json(saved);
    FAIL() << "a report without estimate.size_mm.y was accepted";
  } catch (const ReportError& e) {
    EXPECT_EQ(e.key(), "estimate.size_mm.y");
    EXPECT_STREQ(e.what(), "report: estimate.size_mm.y: missing");
  }
}

}  // namespace
}  // namespace countershade
