// Which printer profile a job's params name once the server has resolved them (issue 16): the
// job's own, its printer's, the first printer's, the default; a user's profile in full; a
// contradiction refused naming printer_model.
#include "server/jobs/printer_profiles.h"

#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "engine/printers/builtin_profiles.h"

namespace countershade::server {
namespace {

using nlohmann::json;

printer::PrinterConfig printer_with(const std::string& name, const PrinterProfile& model) {
  printer::PrinterConfig p;
  p.name = name;
  p.model = model;
  return p;
}

PrinterProfile own_profile() {
  PrinterProfile p = *find_builtin_profile("projet-cjp-660pro");
  p.name = "lab-cjp";
  p.speed = {PrintSpeed::Unit::mm_per_hour, 14, 14, 14};
  return p;
}

const PrinterProfile& hp() {
  return *find_builtin_profile("hp-jet-fusion-580");
}

TEST(PrinterProfiles, AJobTakesItsPrintersProfileElseTheFirstPrintersElseTheDefault) {
  const std::vector printers{printer_with("z", default_profile()), printer_with("hp", hp())};
  EXPECT_EQ(with_printer_profile(json{{"rays", 16}}, printers, {}, "hp"),
            (json{{"rays", 16}, {"printer_model", "hp-jet-fusion-580"}}));
  EXPECT_EQ(with_printer_profile(json::object(), printers, {}, std::nullopt),
            (json{{"printer_model", "z450"}}));
  EXPECT_EQ(with_printer_profile(json::object(), {}, {}, std::nullopt), json::object());
  EXPECT_EQ(&profile_for_printer({}, "hp"), &default_profile());
  EXPECT_EQ(profile_for_printer(printers, "hp"), hp());
}

TEST(PrinterProfiles, AUsersProfileIsWrittenInFull) {
  const std::vector printers{printer_with("mine", own_profile())};
  const json expected{{"printer_model", profile_to_json(own_profile())}};
  EXPECT_EQ(with_printer_profile(json::object(), printers, {}, "mine"), expected);
  // By name: a config's own profile, or a printer's inline one.
  EXPECT_EQ(
      with_printer_profile(json{{"printer_model", "lab-cjp"}}, {}, {own_profile()}, std::nullopt),
      expected);
  EXPECT_EQ(with_printer_profile(json{{"printer_model", "lab-cjp"}}, printers, {}, std::nullopt),
            expected);
  // What it cannot resolve is left for the engine to refuse.
  const json unknown{{"printer_model", "z650"}};
  EXPECT_EQ(with_printer_profile(unknown, printers, {}, std::nullopt), unknown);
}

TEST(PrinterProfiles, APrinterModelOtherThanThePrintersIsRefused) {
  const std::vector printers{printer_with("hp", hp())};
  EXPECT_EQ(with_printer_profile(json{{"printer_model", "hp-jet-fusion-580"}}, printers, {}, "hp"),
            (json{{"printer_model", "hp-jet-fusion-580"}}));
  try {
    with_printer_profile(json{{"printer_model", "z450"}}, printers, {}, "hp");
    FAIL() << "a Z450 job for the HP was accepted";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "printer_model");
    EXPECT_NE(std::string(e.what()).find("hp-jet-fusion-580"), std::string::npos) << e.what();
  }
}

TEST(PrinterProfiles, KnownProfilesListEachNameOnce) {
  const std::vector printers{printer_with("a", own_profile()), printer_with("b", own_profile()),
                             printer_with("z", default_profile())};
  const auto known = known_profiles({own_profile()}, printers);
  ASSERT_EQ(known.size(), builtin_profiles().size() + 1);
  EXPECT_EQ(known.back().name, "lab-cjp");
}

}  // namespace
}  // namespace countershade::server
