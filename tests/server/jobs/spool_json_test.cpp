// The spool as the API shows it: the spooler's entries and printer states become api/ types in
// the server (print_service.h) and JSON in api/spool_entry.h. The documents are the contract
// of GET /api/v1/spool and /api/v1/printers: every key, each value's shape.

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "api/job.h"
#include "api/spool_entry.h"
#include "engine/printers/builtin_profiles.h"
#include "printer/spool/spooler.h"
#include "server/jobs/print_service.h"

namespace countershade::testing {
namespace {

constexpr std::int64_t kAt = 1'797'156'000'123;  // 2026-12-13T10:00:00.123Z

std::set<std::string> keys_of(const nlohmann::json& json) {
  std::set<std::string> keys;
  for (const auto& [key, value] : json.items()) keys.insert(key);
  return keys;
}

printer::SpoolEntry completed_entry() {
  printer::SpoolEntry entry;
  entry.id = 7;
  entry.job_id = std::string(32, 'a');
  entry.printer = "lab";
  entry.print_file = "/data/jobs/x/result.wrl";
  entry.ticket = {{"part_name", "a"}};
  entry.state = printer::SpoolState::completed;
  entry.attempts = 1;
  entry.created_ms = kAt;
  entry.updated_ms = kAt + 3000;
  entry.started_ms = kAt + 1000;
  entry.finished_ms = kAt + 3000;
  return entry;
}

TEST(SpoolJson, AnEntryShowsEveryKeyWithItsTimesAndDurations) {
  const nlohmann::json json = server::to_api(completed_entry());
  EXPECT_EQ(keys_of(json),
            (std::set<std::string>{"id", "job_id", "printer", "state", "attempts", "last_error",
                                   "created_at", "updated_at", "started_at", "finished_at",
                                   "next_attempt_at", "cancel_requested", "queue_ms", "run_ms",
                                   "ticket"}));
  EXPECT_EQ(json["id"], 7);
  EXPECT_EQ(json["state"], "completed");
  EXPECT_EQ(json["attempts"], 1);
  EXPECT_EQ(json["last_error"], "");
  EXPECT_EQ(json["created_at"], "2026-12-13T10:00:00.123Z");
  EXPECT_EQ(json["created_at"].get<std::string>().size(), 24u);
  EXPECT_EQ(json["started_at"], "2026-12-13T10:00:01.123Z");
  EXPECT_EQ(json["finished_at"], "2026-12-13T10:00:03.123Z");
  EXPECT_TRUE(json["next_attempt_at"].is_null());
  EXPECT_EQ(json["cancel_requested"], false);
  EXPECT_TRUE(json["run_ms"].is_number());
  EXPECT_EQ(json["queue_ms"], 1000);
  EXPECT_EQ(json["run_ms"], 2000);
  EXPECT_EQ(json["ticket"]["part_name"], "a");
  EXPECT_FALSE(json.contains("print_file"));  // where the server keeps it is its own affair
}

TEST(SpoolJson, AnEntryNotYetSentHasNoDurations) {
  auto entry = completed_entry();
  entry.state = printer::SpoolState::pending;
  entry.started_ms.reset();
  entry.finished_ms.reset();
  entry.next_attempt_ms = kAt + 2000;
  const nlohmann::json json = server::to_api(entry);
  EXPECT_EQ(json["state"], "pending");
  EXPECT_TRUE(json["started_at"].is_null());
  EXPECT_TRUE(json["queue_ms"].is_null());
  EXPECT_TRUE(json["run_ms"].is_null());
  EXPECT_EQ(json["next_attempt_at"], "2026-12-13T10:00:02.123Z");
}

TEST(SpoolJson, EveryStateHasTheSpoolersNameAndMapsBack) {
  for (const auto state :
       {printer::SpoolState::pending, printer::SpoolState::sending, printer::SpoolState::completed,
        printer::SpoolState::failed, printer::SpoolState::canceled}) {
    const auto shown = server::to_api(state);
    EXPECT_EQ(api::to_string(shown), printer::state_name(state));
    EXPECT_EQ(api::spool_state_from_string(api::to_string(shown)), shown);
    EXPECT_EQ(server::from_api(shown), state);
  }
  EXPECT_FALSE(api::spool_state_from_string("sent").has_value());
}

TEST(SpoolJson, APrinterShowsItsStatus) {
  printer::PrinterStatus status;
  status.name = "lab";
  status.uri = "hotfolder:/x";
  status.model = *find_builtin_profile("hp-jet-fusion-580");
  status.state = printer::PrinterState::offline;
  status.last_error = "hot folder missing";
  status.queue_length = 2;
  const nlohmann::json json = server::to_api(status);
  EXPECT_EQ(keys_of(json), (std::set<std::string>{"name", "uri", "model", "profile", "state",
                                                  "last_error", "queue_length"}));
  EXPECT_EQ(json["model"], "hp-jet-fusion-580");
  // IPP 3D's printer-volume-supported: hundredths of a millimetre, 332 x 190 x 248 mm.
  EXPECT_EQ(
      json["profile"]["printer-volume-supported"],
      nlohmann::json({{"x-dimension", 33200}, {"y-dimension", 19000}, {"z-dimension", 24800}}));
  EXPECT_EQ(json["profile"]["formats"], nlohmann::json({"3mf", "obj", "vrml"}));
  EXPECT_EQ(json["state"], "offline");
  EXPECT_EQ(json["queue_length"], 2);
  status.state = printer::PrinterState::idle;
  EXPECT_EQ(nlohmann::json(server::to_api(status))["state"], "idle");
  status.state = printer::PrinterState::busy;
  EXPECT_EQ(nlohmann::json(server::to_api(status))["state"], "busy");
}

TEST(SpoolJson, AJobsSpoolEntryRoundTrips) {
  api::Job job;
  job.id = std::string(32, 'b');
  job.spool_entry = api::JobSpoolEntry{3, "lab", api::SpoolState::sending};
  const nlohmann::json json = job;
  EXPECT_EQ(json["spool_entry"],
            (nlohmann::json{{"id", 3}, {"printer", "lab"}, {"state", "sending"}}));
  const auto back = json.get<api::Job>();
  ASSERT_TRUE(back.spool_entry.has_value());
  EXPECT_EQ(back.spool_entry->state, api::SpoolState::sending);
  auto bad = json;
  bad["spool_entry"]["state"] = "sent";
  EXPECT_THROW(bad.get<api::Job>(), std::invalid_argument);
}

}  // namespace
}  // namespace countershade::testing
