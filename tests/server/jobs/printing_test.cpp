// Printing through the HTTP API with the real server, the real engine and real hot folders:
// the printers list, an explicit print taken by a consumer thread (file and ticket checked),
// auto-print from the job's "print" param (exactly one file, also across restarts and the two
// states a kill -9 can leave between "succeeded" and the recorded spool entry), the errors,
// cancel of a pending entry, the spool surviving a restart, and an auto-print the spool cannot
// take waiting on the job (document and event stream) and retried with backoff while the server
// runs. The part is a small icosphere.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <atomic>
#include <fstream>
#include <future>
#include <set>
#include <thread>

#include "api/job.h"
#include "engine/base/sqlite_database.h"
#include "engine/printers/builtin_profiles.h"
#include "printer/printer_config.h"
#include "server/jobs/job_service.h"
#include "server/jobs/job_store.h"
#include "server/storage/pg_connection.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// 162 vertices at 16 rays and 20 mm: a job of a fraction of a second.
const json kParams = {{"rays", 16}, {"height_mm", 20}};

printer::PrinterConfig hot_folder_printer(const std::string& name, const fs::path& folder,
                                          const std::string& query = "") {
  return printer::parse_printer_argument(name + "=hotfolder:" + folder.string() + query);
}

HttpResponse upload_part(std::uint16_t port, const json& params) {
  return upload_raw(port, sphere_ply(2), "?filename=part.ply",
                    {{"X-Countershade-Params", params.dump()}});
}

HttpResponse post_print(std::uint16_t port, const std::string& job_id, const std::string& body) {
  return http_request(
      port,
      {"POST", "/api/v1/jobs/" + job_id + "/print", {{"Content-Type", "application/json"}}, body});
}

HttpResponse print_to(std::uint16_t port, const std::string& job_id, const std::string& printer) {
  return post_print(port, job_id, json{{"printer", printer}}.dump());
}

/// Polls GET /api/v1/spool/{id} until `done` holds for the entry; fails the test on timeout.
template <typename Done>
json wait_for_entry(std::uint16_t port, std::int64_t id, Done done,
                    std::chrono::seconds timeout = std::chrono::seconds(60)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  json entry;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto response = http_get(port, "/api/v1/spool/" + std::to_string(id));
    if (response.status != 200u) {
      ADD_FAILURE() << "GET spool entry answered " << response.status << ": " << response.body;
      return entry;
    }
    entry = response.json();
    if (done(entry)) return entry;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "spool entry " << id << " did not get there in time; last: " << entry.dump();
  return entry;
}

json wait_for_entry_state(std::uint16_t port, std::int64_t id, const std::string& state) {
  return wait_for_entry(port, id, [&](const json& e) { return e["state"] == state; });
}

/// The names of the visible (non-hidden) regular files in a folder.
std::set<std::string> visible_files(const fs::path& folder) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(folder, ec)) {
    const auto name = item.path().filename().string();
    if (item.is_regular_file() && name.front() != '.') names.insert(name);
  }
  return names;
}

/// A printer's software: takes every print (ticket first, as the backend places it) out of the
/// hot folder into `taken`.
class Consumer {
 public:
  Consumer(fs::path folder, fs::path taken)
      : folder_(std::move(folder)), taken_(std::move(taken)), thread_([this] { run(); }) {}
  ~Consumer() {
    stop_ = true;
    thread_.join();
  }

 private:
  void run() {
    while (!stop_) {
      for (const auto& name : visible_files(folder_)) {
        if (!name.ends_with(".wrl")) continue;
        const auto ticket = name.substr(0, name.size() - 4) + ".json";
        std::error_code ec;
        fs::rename(folder_ / ticket, taken_ / ticket, ec);
        fs::rename(folder_ / name, taken_ / name, ec);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  fs::path folder_, taken_;
  std::atomic<bool> stop_ = false;
  std::thread thread_;
};

class Printing : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("printing");
    hot_ = dir_ / "hot";
    missing_ = dir_ / "not-mounted";
    fs::create_directories(hot_);
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(dir_);
  }
  void start(std::vector<printer::PrinterConfig> printers,
             std::unique_ptr<server::JobEngine> engine = nullptr) {
    auto config = test_config(dir_ / "data");
    config.printers = std::move(printers);
    start(config, std::move(engine));
  }
  void start(const server::ServerConfig& config,
             std::unique_ptr<server::JobEngine> engine = nullptr) {
    server_ = std::make_unique<TestServer>(config, std::move(engine));
  }
  std::uint16_t port() const { return server_->port(); }

  /// Uploads the part and waits for it to succeed; returns the job document.
  json succeeded_job(const json& params = kParams) {
    const auto created = upload_part(port(), params);
    EXPECT_EQ(created.status, 201u) << created.body;
    if (created.status != 201u) return {};
    return wait_for_state(port(), created.json()["id"], {"succeeded", "failed"});
  }

  /// A succeeded job sent to `printer`: its id and the spool entry's (0 when refused).
  std::pair<std::string, std::int64_t> printed_job(const std::string& printer) {
    const std::string id = succeeded_job().value("id", "");
    const auto created = print_to(port(), id, printer);
    EXPECT_EQ(created.status, 201u) << created.body;
    if (created.status != 201u) return {id, 0};
    return {id, created.json()["id"].get<std::int64_t>()};
  }

  fs::path dir_, hot_, missing_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(Printing, ListsThePrintersWithStateAndQueue) {
  start({hot_folder_printer("lab-z450", hot_), hot_folder_printer("annex", missing_)});
  const auto response = http_get(port(), "/api/v1/printers");
  ASSERT_EQ(response.status, 200u) << response.body;
  const auto printers = response.json()["printers"];
  ASSERT_EQ(printers.size(), 2u);
  EXPECT_EQ(printers[0]["name"], "lab-z450");
  EXPECT_EQ(printers[0]["uri"], "hotfolder:" + hot_.string());
  EXPECT_EQ(printers[0]["model"], "z450");
  EXPECT_EQ(printers[0]["state"], "idle");
  EXPECT_EQ(printers[0]["queue_length"], 0);
  EXPECT_EQ(printers[0]["last_error"], "");
  EXPECT_EQ(printers[1]["name"], "annex");
}

// Printer profiles (issue 16): each printer reports its profile, IPP 3D's
// printer-volume-supported in hundredths of a millimetre among it.
TEST_F(Printing, EachPrinterReportsItsProfile) {
  auto hp = hot_folder_printer("lab-hp", hot_);
  hp.model = *find_builtin_profile("hp-jet-fusion-580");
  start({hot_folder_printer("lab-z450", hot_), hp});
  const auto printers = http_get(port(), "/api/v1/printers").json()["printers"];
  ASSERT_EQ(printers.size(), 2u);
  const json& z450 = printers[0]["profile"];
  EXPECT_EQ(z450["name"], "z450");
  EXPECT_EQ(z450["volume_mm"], (json{{"x", 203.0}, {"y", 254.0}, {"z", 204.0}}));
  EXPECT_EQ(z450["printer-volume-supported"],
            (json{{"x-dimension", 20300}, {"y-dimension", 25400}, {"z-dimension", 20400}}));
  EXPECT_EQ(z450["layer_mm"], (json{0.102, 0.089}));
  EXPECT_EQ(z450["formats"], (json{"vrml", "ply"}));
  EXPECT_EQ(z450["speed"]["unit"], "layers_per_minute");
  EXPECT_EQ(z450["post_print_minutes"], 90.0);
  EXPECT_EQ(printers[1]["model"], "hp-jet-fusion-580");
  EXPECT_EQ(printers[1]["profile"]["printer-volume-supported"],
            (json{{"x-dimension", 33200}, {"y-dimension", 19000}, {"z-dimension", 24800}}));
  EXPECT_EQ(printers[1]["profile"]["formats"], (json{"3mf", "obj", "vrml"}));
}

TEST_F(Printing, PrinterModelsListsTheBuiltInAndTheConfigsOwn) {
  auto config = test_config(dir_ / "data");
  config.printer_profiles = {profile_from_json(
      json::parse(R"({"name": "lab-cjp", "volume_mm": [250, 380, 200], "layer_mm": [0.1],
                      "speed": {"mm_per_hour": [28, 28, 28]}, "formats": ["ply"]})"),
      "profiles[0]")};
  config.printers = {hot_folder_printer("lab", hot_)};
  config.printers[0].model = config.printer_profiles[0];
  start(config);
  const auto response = http_get(port(), "/api/v1/printer-models");
  ASSERT_EQ(response.status, 200u) << response.body;
  const json body = response.json();
  EXPECT_EQ(body["default"], "lab-cjp");  // the first printer's
  std::vector<std::string> names;
  for (const auto& m : body["printer_models"]) names.push_back(m["name"]);
  std::vector<std::string> expected;
  for (const auto& p : builtin_profiles()) expected.push_back(p.name);
  expected.push_back("lab-cjp");
  EXPECT_EQ(names, expected);
  EXPECT_EQ(body["printer_models"].back()["printer-volume-supported"],
            (json{{"x-dimension", 25000}, {"y-dimension", 38000}, {"z-dimension", 20000}}));
}

// A job is prepared for the printer it will print on, a user's profile written in whole; a
// printer_model naming another printer's profile is refused before the upload is kept.
TEST_F(Printing, AJobIsPreparedForItsPrintersProfile) {
  auto hp = hot_folder_printer("lab-hp", hot_);
  hp.model = *find_builtin_profile("hp-jet-fusion-580");
  auto own = hot_folder_printer("lab-own", hot_);
  own.model = *find_builtin_profile("projet-cjp-660pro");
  own.model.name = "slow-cjp";
  own.model.speed = {PrintSpeed::Unit::mm_per_hour, 14, 14, 14};
  start({hot_folder_printer("lab-z450", hot_), hp, own});

  json params = kParams;
  params["print"] = {{"printer", "lab-hp"}};
  const auto created = upload_part(port(), params);
  ASSERT_EQ(created.status, 201u) << created.body;
  EXPECT_EQ(created.json()["params"]["printer_model"], "hp-jet-fusion-580");
  EXPECT_EQ(created.json()["params"]["layer_mm"], 0.08);
  const json done = wait_for_state(port(), created.json()["id"], {"succeeded", "failed"});
  ASSERT_EQ(done["state"], "succeeded") << done.dump();
  // 20 mm at 0.08 mm: 250 layers, 20 mm at 28.8 mm an hour.
  EXPECT_EQ(done["report"]["estimate"]["layers"], 250);
  EXPECT_NEAR(done["report"]["estimate"]["print_minutes"]["nominal"].get<double>(),
              20.0 / 28.8 * 60, 1e-9);

  params["print"] = {{"printer", "lab-own"}};
  const auto mine = upload_part(port(), params);
  ASSERT_EQ(mine.status, 201u) << mine.body;
  EXPECT_EQ(mine.json()["params"]["printer_model"], profile_to_json(own.model));

  params["printer_model"] = "z450";
  const auto refused = upload_part(port(), params);
  EXPECT_EQ(refused.status, 400u) << refused.body;
  EXPECT_EQ(refused.json()["error"]["field"], "printer_model") << refused.body;

  // No print request: the first printer's profile, the Z450.
  const auto plain = upload_part(port(), kParams);
  ASSERT_EQ(plain.status, 201u) << plain.body;
  EXPECT_EQ(plain.json()["params"]["printer_model"], "z450");
}

TEST_F(Printing, PrintRoutesNeedTheToken) {
  auto config = test_config(dir_ / "data");
  config.printers = {hot_folder_printer("lab", hot_)};
  config.tokens = {"0123456789abcdef0123"};
  server_ = std::make_unique<TestServer>(config);
  EXPECT_EQ(http_get(port(), "/api/v1/printers").status, 401u);
  EXPECT_EQ(http_get(port(), "/api/v1/spool").status, 401u);
  EXPECT_EQ(http_get(port(), "/api/v1/spool/1").status, 401u);
  EXPECT_EQ(print_to(port(), std::string(32, 'a'), "lab").status, 401u);
  const auto allowed =
      http_get(port(), "/api/v1/printers", {{"Authorization", "Bearer 0123456789abcdef0123"}});
  EXPECT_EQ(allowed.status, 200u);
}

TEST_F(Printing, ExplicitPrintIsTakenByTheConsumerWithItsTicket) {
  start({hot_folder_printer("lab", hot_, "?pickup_timeout_s=60")});
  const fs::path taken = dir_ / "taken";
  fs::create_directories(taken);
  Consumer consumer(hot_, taken);

  const auto job = succeeded_job();
  ASSERT_EQ(job["state"], "succeeded") << job.dump();
  const std::string id = job["id"];
  EXPECT_TRUE(job["spool_entry"].is_null());

  const auto created = print_to(port(), id, "lab");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto entry_id = created.json()["id"].get<std::int64_t>();
  EXPECT_EQ(created.json()["job_id"], id);
  EXPECT_EQ(created.json()["printer"], "lab");
  const auto done = wait_for_entry_state(port(), entry_id, "completed");
  EXPECT_EQ(done["attempts"], 1);
  EXPECT_FALSE(done["finished_at"].is_null());

  // The consumer has exactly this print and its ticket; nothing is left in the hot folder.
  const std::string base = id + "." + std::to_string(entry_id);
  EXPECT_EQ(visible_files(taken), (std::set<std::string>{base + ".json", base + ".wrl"}));
  EXPECT_TRUE(visible_files(hot_).empty());
  const auto wrl = http_get(port(), "/api/v1/jobs/" + id + "/result.wrl");
  ASSERT_EQ(wrl.status, 200u);
  EXPECT_EQ(read_file(taken / (base + ".wrl")), wrl.body);

  // Ticket: 20 mm tall at 0.102 mm layers is ceil(196.08) = 197 layers, at 3.3 layers/min.
  const auto ticket = json::parse(read_file(taken / (base + ".json")));
  EXPECT_EQ(ticket["job_id"], id);
  EXPECT_EQ(ticket["part_name"], "part.ply");
  EXPECT_EQ(ticket["spool_entry"], entry_id);
  EXPECT_EQ(ticket["printer_model"], "z450");
  ASSERT_EQ(ticket["size_mm"].size(), 3u);
  const auto& size = job["report"]["estimate"]["size_mm"];
  EXPECT_DOUBLE_EQ(ticket["size_mm"][0].get<double>(), size["x"].get<double>());
  EXPECT_DOUBLE_EQ(ticket["size_mm"][1].get<double>(), size["y"].get<double>());
  EXPECT_NEAR(ticket["size_mm"][2].get<double>(), 20.0, 1e-9);
  EXPECT_EQ(ticket["layers"], 197);
  EXPECT_NEAR(ticket["layer_mm"].get<double>(), 0.102, 1e-12);
  EXPECT_NEAR(ticket["estimated_minutes"].get<double>(), 197 / 3.3, 1e-9);
  EXPECT_EQ(ticket["params"]["rays"], 16);

  // The job shows its entry; the spool lists it by printer, state and job.
  const auto shown = http_get(port(), "/api/v1/jobs/" + id).json();
  EXPECT_EQ(shown["spool_entry"],
            (json{{"id", entry_id}, {"printer", "lab"}, {"state", "completed"}}));
  const auto listed = http_get(port(), "/api/v1/spool?printer=lab&state=completed&job_id=" + id);
  ASSERT_EQ(listed.status, 200u) << listed.body;
  ASSERT_EQ(listed.json()["entries"].size(), 1u);
  EXPECT_EQ(listed.json()["entries"][0]["id"], entry_id);
  EXPECT_TRUE(http_get(port(), "/api/v1/spool?state=pending").json()["entries"].empty());
  EXPECT_EQ(http_get(port(), "/api/v1/printers").json()["printers"][0]["state"], "idle");

  // A finished entry cannot be canceled.
  const auto cancel =
      http_request(port(), {"DELETE", "/api/v1/spool/" + std::to_string(entry_id), {}, ""});
  EXPECT_EQ(cancel.status, 409u) << cancel.body;
}

TEST_F(Printing, AutoPrintSendsTheSucceededJobExactlyOnce) {
  start({hot_folder_printer("lab", hot_)});
  auto params = kParams;
  params["print"] = {{"printer", "lab"}};
  const auto created = upload_part(port(), params);
  ASSERT_EQ(created.status, 201u) << created.body;
  EXPECT_EQ(created.json()["params"]["print"], (json{{"printer", "lab"}}));
  EXPECT_EQ(created.json()["params"]["rays"], 16);
  const std::string id = created.json()["id"];
  const auto job = wait_for_state(port(), id, {"succeeded", "failed"});
  ASSERT_EQ(job["state"], "succeeded") << job.dump();

  // Without a pickup timeout the entry completes once the file is in the folder.
  const auto entries = [&] {
    return http_get(port(), "/api/v1/spool?job_id=" + id).json()["entries"];
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline &&
         (entries().empty() || entries()[0]["state"] != "completed")) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(entries().size(), 1u);
  const auto entry_id = entries()[0]["id"].get<std::int64_t>();
  EXPECT_EQ(entries()[0]["state"], "completed");
  const std::string base = id + "." + std::to_string(entry_id);
  EXPECT_EQ(visible_files(hot_), (std::set<std::string>{base + ".json", base + ".wrl"}));
  EXPECT_EQ(read_file(hot_ / (base + ".wrl")),
            http_get(port(), "/api/v1/jobs/" + id + "/result.wrl").body);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + id).json()["spool_entry"]["id"], entry_id);

  // A restart finds the request done: no second entry, no second file.
  server_.reset();
  start({hot_folder_printer("lab", hot_)});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(entries().size(), 1u);
  EXPECT_EQ(visible_files(hot_), (std::set<std::string>{base + ".json", base + ".wrl"}));
}

/// The database as a kill -9 between "succeeded" and the spool can leave it (server stopped):
/// the data dir's SQLite file, or the suite's PostgreSQL schema of that data dir.
void edit_database(const fs::path& data_dir, const std::string& sql) {
  if (const auto store = test_config(data_dir).store; store != "sqlite") {
    pg::Connection(store).execute(sql);
    return;
  }
  sqlite::Database db(data_dir / "countershade.db");
  db.execute(sql);
}

TEST_F(Printing, AutoPrintIsExactlyOnceAcrossTheCrashWindows) {
  // The hot folder is not there yet, so nothing is written while the test shapes the states.
  start({hot_folder_printer("lab", missing_)});
  auto params = kParams;
  params["print"] = {{"printer", "lab"}};
  const auto first = succeeded_job(params);
  const auto second = succeeded_job(params);
  ASSERT_EQ(first["state"], "succeeded");
  ASSERT_EQ(second["state"], "succeeded");
  const std::string a = first["id"], b = second["id"];
  // The entry is spooled just after "succeeded" is committed, so a poll may come between.
  const auto entry_of = [&](const std::string& id) -> std::int64_t {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      const auto job = http_get(port(), "/api/v1/jobs/" + id).json();
      if (!job["spool_entry"].is_null()) return job["spool_entry"]["id"].get<std::int64_t>();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return 0;
  };
  const auto b_entry = entry_of(b);
  ASSERT_GT(entry_of(a), 0);
  ASSERT_GT(b_entry, 0);
  server_.reset();
  // a: killed after "succeeded" was committed, before the spool entry existed.
  edit_database(dir_ / "data", "DELETE FROM spool_entries WHERE job_id = '" + a +
                                   "'; UPDATE jobs SET print_entry_id = NULL WHERE id = '" + a +
                                   "'");
  // b: killed after the spool's commit, before the job recorded its entry.
  edit_database(dir_ / "data", "UPDATE jobs SET print_entry_id = NULL WHERE id = '" + b + "'");

  fs::create_directories(missing_);
  start({hot_folder_printer("lab", missing_)});
  const auto a_entries = http_get(port(), "/api/v1/spool?job_id=" + a).json()["entries"];
  const auto b_entries = http_get(port(), "/api/v1/spool?job_id=" + b).json()["entries"];
  ASSERT_EQ(a_entries.size(), 1u) << a_entries.dump();
  ASSERT_EQ(b_entries.size(), 1u) << b_entries.dump();
  EXPECT_EQ(b_entries[0]["id"], b_entry);
  const auto a_entry = a_entries[0]["id"].get<std::int64_t>();
  wait_for_entry_state(port(), a_entry, "completed");
  wait_for_entry_state(port(), b_entry, "completed");
  EXPECT_EQ(entry_of(a), a_entry);
  EXPECT_EQ(entry_of(b), b_entry);
  const auto name = [](const std::string& id, std::int64_t entry, const char* ext) {
    return id + "." + std::to_string(entry) + ext;
  };
  EXPECT_EQ(visible_files(missing_),
            (std::set<std::string>{name(a, a_entry, ".json"), name(a, a_entry, ".wrl"),
                                   name(b, b_entry, ".json"), name(b, b_entry, ".wrl")}));
}

TEST_F(Printing, UnknownPrintersAndJobsAreErrorsNamingTheField) {
  start({hot_folder_printer("lab", hot_)}, std::make_unique<HoldingEngine>());
  // At upload, before the body is stored.
  auto params = kParams;
  params["print"] = {{"printer", "nope"}};
  auto refused = upload_part(port(), params);
  ASSERT_EQ(refused.status, 400u) << refused.body;
  EXPECT_EQ(refused.json()["error"]["code"], "unknown_printer");
  EXPECT_EQ(refused.json()["error"]["field"], "print.printer");
  EXPECT_NE(refused.json()["error"]["message"].get<std::string>().find("lab"), std::string::npos);
  params["print"] = "lab";
  refused = upload_part(port(), params);
  EXPECT_EQ(refused.status, 400u);
  EXPECT_EQ(refused.json()["error"]["field"], "print");
  params["print"] = {{"printer", "lab"}, {"copies", 2}};
  refused = upload_part(port(), params);
  EXPECT_EQ(refused.status, 400u);
  EXPECT_EQ(refused.json()["error"]["field"], "print.copies");
  // In a multipart form too (its params arrive after the file).
  const std::string boundary = "b0undary";
  params["print"] = {{"printer", "nope"}};
  HttpRequest form{"POST",
                   "/api/v1/jobs",
                   {{"Content-Type", "multipart/form-data; boundary=" + boundary}},
                   multipart_body(boundary, {{"file", "part.ply", sphere_ply(1)},
                                             {"params", "", params.dump()}})};
  refused = http_request(port(), form);
  EXPECT_EQ(refused.status, 400u) << refused.body;
  EXPECT_EQ(refused.json()["error"]["field"], "print.printer");
  EXPECT_TRUE(http_get(port(), "/api/v1/jobs").json()["jobs"].empty());
  EXPECT_EQ(files_under(dir_ / "data" / "uploads"), 0u);

  // Explicit prints.
  const auto unknown_job = print_to(port(), std::string(32, 'a'), "lab");
  EXPECT_EQ(unknown_job.status, 404u) << unknown_job.body;
  EXPECT_EQ(print_to(port(), "not-a-job", "lab").status, 404u);
  const auto held = upload_part(port(), kParams);  // the holding engine keeps it running
  ASSERT_EQ(held.status, 201u) << held.body;
  const std::string held_id = held.json()["id"];
  wait_for_state(port(), held_id, {"running"});
  const auto not_done = print_to(port(), held_id, "lab");
  EXPECT_EQ(not_done.status, 409u) << not_done.body;
  EXPECT_EQ(not_done.json()["error"]["code"], "wrong_state");
  const auto bad_body = post_print(port(), held_id, "{\"printer\": 3}");
  EXPECT_EQ(bad_body.status, 400u);
  EXPECT_EQ(bad_body.json()["error"]["field"], "printer");
  EXPECT_EQ(post_print(port(), held_id, "not json").status, 400u);
  const auto deep =
      post_print(port(), held_id, std::string(100000, '[') + std::string(100000, ']'));
  EXPECT_EQ(deep.status, 400u) << deep.body;
  EXPECT_EQ(deep.json()["error"]["field"], "printer");
  EXPECT_EQ(post_print(port(), held_id, "{\"printer\":\"lab\",\"x\":1}").json()["error"]["field"],
            "x");

  // Spool ids are decimal numbers from 1; anything else is no entry.
  for (const char* bad : {"0", "abc", "01", "-1", "1e3", "99999999999999999999", "42"}) {
    EXPECT_EQ(http_get(port(), std::string("/api/v1/spool/") + bad).status, 404u) << bad;
  }
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/spool/42", {}, ""}).status, 404u);
  const auto bad_state = http_get(port(), "/api/v1/spool?state=printed");
  EXPECT_EQ(bad_state.status, 400u);
  EXPECT_EQ(bad_state.json()["error"]["field"], "state");
  EXPECT_EQ(http_get(port(), "/api/v1/spool?limit=0").status, 400u);
  EXPECT_EQ(http_get(port(), "/api/v1/spool?job_id=xyz").json()["error"]["field"], "job_id");
  EXPECT_EQ(http_get(port(), "/api/v1/spool?printer=a%2Fb").json()["error"]["field"], "printer");
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + held_id, {}, ""}).status, 202u);
}

TEST_F(Printing, UnknownPrinterOnAnExplicitPrint) {
  start({hot_folder_printer("lab", hot_)});
  const auto job = succeeded_job();
  const auto refused = print_to(port(), job["id"], "nope");
  ASSERT_EQ(refused.status, 400u) << refused.body;
  EXPECT_EQ(refused.json()["error"]["code"], "unknown_printer");
  EXPECT_EQ(refused.json()["error"]["field"], "printer");
}

TEST_F(Printing, PendingEntryOfAnOfflinePrinterIsRetriedAndCanceled) {
  start({hot_folder_printer("annex", missing_)});
  const auto [id, entry_id] = printed_job("annex");
  ASSERT_GT(entry_id, 0);
  // The folder is missing: the attempt is a retry, the entry stays pending with a next try.
  const auto retrying = wait_for_entry(port(), entry_id, [](const json& e) {
    return e["attempts"].get<int>() >= 1 && e["state"] == "pending";
  });
  EXPECT_FALSE(retrying["next_attempt_at"].is_null());
  EXPECT_NE(retrying["last_error"], "");
  const auto printer = http_get(port(), "/api/v1/printers").json()["printers"][0];
  EXPECT_EQ(printer["state"], "offline");
  EXPECT_EQ(printer["queue_length"], 1);
  EXPECT_NE(printer["last_error"], "");

  // Not doubled while it waits: the answer names the entry there is.
  const auto again = print_to(port(), id, "annex");
  ASSERT_EQ(again.status, 409u) << again.body;
  EXPECT_EQ(again.json()["error"]["code"], "already_spooled");
  EXPECT_EQ(again.json()["spool_entry"]["id"], entry_id);

  const auto path = "/api/v1/spool/" + std::to_string(entry_id);
  const auto canceled = http_request(port(), {"DELETE", path, {}, ""});
  ASSERT_EQ(canceled.status, 200u) << canceled.body;
  EXPECT_EQ(canceled.json()["state"], "canceled");
  EXPECT_TRUE(canceled.json()["cancel_requested"].get<bool>());
  EXPECT_EQ(http_request(port(), {"DELETE", path, {}, ""}).status, 409u);
  EXPECT_EQ(http_get(port(), "/api/v1/printers").json()["printers"][0]["queue_length"], 0);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + id).json()["spool_entry"]["state"], "canceled");
  // The folder comes back: nothing is printed.
  fs::create_directories(missing_);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  EXPECT_TRUE(visible_files(missing_).empty());
}

TEST_F(Printing, SpoolSurvivesARestart) {
  start({hot_folder_printer("annex", missing_)});
  const auto [id, entry_id] = printed_job("annex");
  ASSERT_GT(entry_id, 0);
  wait_for_entry(port(), entry_id, [](const json& e) { return e["attempts"].get<int>() >= 1; });
  server_.reset();

  fs::create_directories(missing_);
  start({hot_folder_printer("annex", missing_)});
  const auto done = wait_for_entry_state(port(), entry_id, "completed");
  EXPECT_EQ(done["job_id"], id);
  const std::string base = id + "." + std::to_string(entry_id);
  EXPECT_EQ(visible_files(missing_), (std::set<std::string>{base + ".json", base + ".wrl"}));
}

TEST_F(Printing, ASendCutByAStopIsResentAfterTheRestart) {
  // No consumer yet: the send waits for the pickup when the server stops.
  start({hot_folder_printer("lab", hot_, "?pickup_timeout_s=60")});
  const auto [id, entry_id] = printed_job("lab");
  ASSERT_GT(entry_id, 0);
  wait_for_entry_state(port(), entry_id, "sending");
  const std::string base = id + "." + std::to_string(entry_id);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!visible_files(hot_).contains(base + ".wrl") &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(visible_files(hot_).contains(base + ".wrl"));
  server_.reset();
  // The stop withdrew the print, so it is not printed behind the spool's back.
  EXPECT_TRUE(visible_files(hot_).empty());

  const fs::path taken = dir_ / "taken";
  fs::create_directories(taken);
  Consumer consumer(hot_, taken);
  start({hot_folder_printer("lab", hot_, "?pickup_timeout_s=60")});
  const auto done = wait_for_entry_state(port(), entry_id, "completed");
  EXPECT_EQ(done["attempts"], 2);
  EXPECT_EQ(visible_files(taken), (std::set<std::string>{base + ".json", base + ".wrl"}));
}

/// Polls the job until its auto-print has waited `attempts` times at least; returns the job.
json wait_for_auto_print_attempts(std::uint16_t port, const std::string& id, int attempts) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  json job;
  while (std::chrono::steady_clock::now() < deadline) {
    job = http_get(port, "/api/v1/jobs/" + id).json();
    const auto& retry = job["auto_print_retry"];
    if (retry.is_object() && retry["attempts"].get<int>() >= attempts) return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "the auto-print did not wait " << attempts << " times; last: " << job.dump();
  return job;
}

std::int64_t ms_of(const json& timestamp) {
  return api::parse_timestamp(timestamp.get<std::string>());
}

TEST_F(Printing, AnAutoPrintTheSpoolCannotTakeWaitsOnTheJobAndIsSpooledOnceThereIsRoom) {
  auto config = test_config(dir_ / "data");
  config.printers = {hot_folder_printer("annex", missing_)};  // offline: entries stay pending
  config.spool_capacity = 1;
  config.auto_print_retry_initial = std::chrono::seconds(1);
  config.auto_print_retry_max = std::chrono::seconds(2);
  config.retention_age = std::chrono::days(1);
  config.retention_interval = std::chrono::hours(1);  // the test applies retention itself
  start(config);
  const auto data_dir = fs::weakly_canonical(dir_ / "data").string();

  // An explicit print fills the one-entry spool, so the auto-print finds it full.
  const auto [first, blocking] = printed_job("annex");
  ASSERT_GT(blocking, 0);
  auto params = kParams;
  params["print"] = {{"printer", "annex"}};
  const auto job = succeeded_job(params);
  ASSERT_EQ(job["state"], "succeeded") << job.dump();
  const std::string id = job["id"];
  const auto finished_ms = ms_of(job["finished_at"]);

  // The job shows the wait: first retry 1 s after the failed attempt made at "succeeded".
  const auto once = wait_for_auto_print_attempts(port(), id, 1);
  const auto& retry = once["auto_print_retry"];
  ASSERT_TRUE(retry.is_object()) << once.dump();
  ASSERT_EQ(retry["attempts"], 1) << once.dump();
  EXPECT_EQ(retry["printer"], "annex");
  EXPECT_NE(retry["last_error"].get<std::string>().find("spool is full"), std::string::npos)
      << retry.dump();
  EXPECT_EQ(once.dump().find(data_dir), std::string::npos) << once.dump();
  const auto next1 = ms_of(retry["next_attempt_at"]);
  EXPECT_GE(next1 - finished_ms, 1000) << retry.dump();
  EXPECT_LT(next1 - finished_ms, 1500) << retry.dump();
  EXPECT_TRUE(once["spool_entry"].is_null());
  EXPECT_TRUE(http_get(port(), "/api/v1/spool?job_id=" + id).json()["entries"].empty());

  // A client following the job now gets its history, then the wait, and the stream stays
  // open until the print is spooled.
  auto stream = std::async(std::launch::async, [port = port(), id] {
    return read_events(port, "/api/v1/jobs/" + id + "/events", {}, std::chrono::seconds(60));
  });

  // The second attempt fails too and waits twice as long: 2 s (the cap).
  const auto twice = wait_for_auto_print_attempts(port(), id, 2);
  ASSERT_EQ(twice["auto_print_retry"]["attempts"], 2) << twice.dump();
  const auto next2 = ms_of(twice["auto_print_retry"]["next_attempt_at"]);
  EXPECT_GE(next2 - next1, 2000) << twice.dump();
  EXPECT_LT(next2 - next1, 2600) << twice.dump();

  // Waiting to print: retention keeps it, and so does DELETE.
  EXPECT_EQ(server_->service().apply_retention(server::now_ms() + 10LL * 24 * 3600 * 1000), 0u);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + id).status, 200u);
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""}).status, 409u);

  // Room in the spool: within the wait (at most the 2 s cap) the print is spooled, once.
  const auto freed = std::chrono::steady_clock::now();
  ASSERT_EQ(
      http_request(port(), {"DELETE", "/api/v1/spool/" + std::to_string(blocking), {}, ""}).status,
      200u);
  json entries;
  while (std::chrono::steady_clock::now() - freed < std::chrono::seconds(5)) {
    entries = http_get(port(), "/api/v1/spool?job_id=" + id).json()["entries"];
    if (!entries.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(entries.size(), 1u) << entries.dump();
  EXPECT_LT(std::chrono::steady_clock::now() - freed, std::chrono::milliseconds(2600));
  const auto entry_id = entries[0]["id"].get<std::int64_t>();
  // The job's wait clears with the entry (the retry thread records it just after the spool).
  json spooled;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  do {
    spooled = http_get(port(), "/api/v1/jobs/" + id).json();
  } while (!spooled["auto_print_retry"].is_null() && std::chrono::steady_clock::now() < deadline);
  EXPECT_TRUE(spooled["auto_print_retry"].is_null()) << spooled.dump();
  EXPECT_EQ(spooled["spool_entry"]["id"], entry_id);
  EXPECT_EQ(spooled["spool_entry"]["printer"], "annex");

  // The stream: succeeded, the waits, and last the auto_print that says it is spooled.
  ASSERT_EQ(stream.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  const auto events = stream.get();
  ASSERT_GE(events.size(), 3u);
  std::size_t succeeded_at = events.size(), waits = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (events[i].event == "state" && events[i].data["state"] == "succeeded") succeeded_at = i;
    if (events[i].event == "auto_print" && events[i].data["auto_print_retry"].is_object()) {
      EXPECT_GT(i, succeeded_at);
      EXPECT_GE(events[i].data["auto_print_retry"]["attempts"].get<int>(), 1);
      EXPECT_EQ(events[i].data.dump().find(data_dir), std::string::npos);
      ++waits;
    }
  }
  EXPECT_LT(succeeded_at, events.size());
  EXPECT_GE(waits, 1u);
  EXPECT_EQ(events.back().event, "auto_print");
  EXPECT_TRUE(events.back().data["auto_print_retry"].is_null()) << events.back().data.dump();

  // Longer than the cap later, still the one entry.
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  EXPECT_EQ(http_get(port(), "/api/v1/spool?job_id=" + id).json()["entries"].size(), 1u);
  EXPECT_TRUE(http_get(port(), "/api/v1/jobs/" + id).json()["auto_print_retry"].is_null());
}

TEST_F(Printing, AnAutoPrintToAPrinterNoLongerConfiguredWaitsAndSaysWhy) {
  start({hot_folder_printer("lab", missing_)});
  auto params = kParams;
  params["print"] = {{"printer", "lab"}};
  const std::string id = succeeded_job(params).value("id", "");
  ASSERT_FALSE(id.empty());
  server_.reset();
  // Killed before the spool's commit, then started with "lab" taken out of the config.
  edit_database(dir_ / "data", "DELETE FROM spool_entries; UPDATE jobs SET print_entry_id = NULL");
  start({hot_folder_printer("annex", missing_)});
  const auto job = wait_for_auto_print_attempts(port(), id, 1);
  const auto& retry = job["auto_print_retry"];
  ASSERT_TRUE(retry.is_object()) << job.dump();
  EXPECT_EQ(retry["printer"], "lab");
  EXPECT_NE(retry["last_error"].get<std::string>().find("no printer named 'lab'"),
            std::string::npos)
      << retry.dump();
  EXPECT_GT(ms_of(retry["next_attempt_at"]), server::now_ms());
  EXPECT_TRUE(http_get(port(), "/api/v1/spool?job_id=" + id).json()["entries"].empty());
  // The same in the job list.
  const auto listed = http_get(port(), "/api/v1/jobs").json()["jobs"];
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0]["auto_print_retry"]["printer"], "lab");
}

TEST(PrintingConfig, PrinterFlagsAddToAndReplaceTheConfigFilesPrinters) {
  const auto dir = make_temp_dir("printing-config");
  const auto file = dir / "config.json";
  std::ofstream(file) << R"({"printers": [{"name": "lab", "uri": "hotfolder:/srv/a"},
                                         {"name": "annex", "uri": "hotfolder:/srv/b"}]})";
  const std::string config_flag = file.string();
  const char* argv[] = {"countershade-server",
                        "--config",
                        config_flag.c_str(),
                        "--printer",
                        "annex=hotfolder:/srv/c?pickup_timeout_s=5",
                        "--printer",
                        "usbz=usb://1a2b:0450?serial=Z1"};
  const auto config = server::config_from_command_line(7, argv);
  ASSERT_EQ(config.printers.size(), 3u);
  EXPECT_EQ(config.printers[0].name, "lab");
  EXPECT_EQ(config.printers[1].name, "annex");
  EXPECT_EQ(config.printers[1].uri, "hotfolder:/srv/c?pickup_timeout_s=5");
  EXPECT_EQ(config.printers[2].name, "usbz");

  const char* bad_flag[] = {"countershade-server", "--printer", "lab"};
  EXPECT_THROW(server::config_from_command_line(3, bad_flag), server::ConfigError);
  const char* relative[] = {"countershade-server", "--printer", "lab=hotfolder:in"};
  EXPECT_THROW(server::config_from_command_line(3, relative), server::ConfigError);
  std::ofstream(file) << R"({"printers": [{"name": "lab", "uri": "ftp://x"}]})";
  const char* bad_file[] = {"countershade-server", "--config", config_flag.c_str()};
  try {
    server::config_from_command_line(3, bad_file);
    ADD_FAILURE() << "a bad printer URI in the config was accepted";
  } catch (const server::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("printers[0].uri"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(PrintingConfig, TheExampleConfigHasAPrinter) {
  server::ServerConfig config;
  server::apply_config_file(config, COUNTERSHADE_EXAMPLE_CONFIG);
  ASSERT_EQ(config.printers.size(), 1u);
  EXPECT_EQ(config.printers[0].name, "lab-z450");
}

TEST(PrintingProcess, PrinterFlagAndAutoPrintSurviveKill9) {
  const auto dir = make_temp_dir("printing-kill9");
  const auto hot = dir / "hot";
  fs::create_directories(hot);
  const std::vector<std::string> flags = {"--printer", "lab=hotfolder:" + hot.string()};
  std::string id;
  {
    ChildServer first(dir / "data", flags);
    const auto printers = http_get(first.port(), "/api/v1/printers").json()["printers"];
    ASSERT_EQ(printers.size(), 1u);
    EXPECT_EQ(printers[0]["name"], "lab");
    auto params = kParams;
    params["print"] = {{"printer", "lab"}};
    const auto created = upload_part(first.port(), params);
    ASSERT_EQ(created.status, 201u) << created.body;
    id = created.json()["id"];
    const auto job = wait_for_state(first.port(), id, {"succeeded", "failed"});
    ASSERT_EQ(job["state"], "succeeded");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (visible_files(hot).size() < 2 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    first.kill_now();
  }
  ASSERT_EQ(visible_files(hot).size(), 2u);
  const auto files = visible_files(hot);
  {
    ChildServer second(dir / "data", flags);
    // Killed right after the rename, the entry is sent again into the same names.
    json entries;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    do {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      entries = http_get(second.port(), "/api/v1/spool?job_id=" + id).json()["entries"];
    } while (!entries.empty() && entries[0]["state"] != "completed" &&
             std::chrono::steady_clock::now() < deadline);
    ASSERT_EQ(entries.size(), 1u) << entries.dump();
    EXPECT_EQ(entries[0]["state"], "completed");
    EXPECT_EQ(visible_files(hot), files);
    const int status = second.terminate();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace countershade::testing

namespace countershade::testing {
namespace {

TEST_F(Printing, AJobTakesItsPrintersCalibratedRadiusUnlessItSetsOne) {
  auto lab = hot_folder_printer("lab", hot_);
  lab.scattering_radius_mm = 0.3;
  auto annex = hot_folder_printer("annex", missing_);
  annex.scattering_radius_mm = 0.15;
  start({lab, annex});
  // No printer named: the first configured printer's material.
  auto created = upload_part(port(), kParams);
  ASSERT_EQ(created.status, 201u) << created.body;
  EXPECT_EQ(created.json()["params"]["scattering"]["radius_mm"], 0.3);
  // The printer it is for.
  auto params = kParams;
  params["print"] = {{"printer", "annex"}};
  created = upload_part(port(), params);
  ASSERT_EQ(created.status, 201u) << created.body;
  EXPECT_EQ(created.json()["params"]["scattering"]["radius_mm"], 0.15);
  // A radius of its own wins.
  params = kParams;
  params["scattering"] = {{"radius_mm", 0.7}};
  created = upload_part(port(), params);
  ASSERT_EQ(created.status, 201u) << created.body;
  EXPECT_EQ(created.json()["params"]["scattering"]["radius_mm"], 0.7);
}

}  // namespace
}  // namespace countershade::testing
