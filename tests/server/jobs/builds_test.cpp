// Builds through the HTTP API against the real server and the real engine (issue 14): finished
// jobs packed into one Z450 build, its report, VRML and pictures, its events, every refusal
// with its status and field, the build that holds only what fits the first Z450 build, restarts
// (a build queued, one left running by a kill -9, one stopped by a shutdown, and a real kill -9
// of the server process) that lose nothing, and its print as one spool entry.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "engine/printers/builtin_profiles.h"
#include "printer/printer_config.h"
#include "server/jobs/job_store.h"
#include "server/jobs/open_build_store.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kLayerMm = 0.102;  // the Z450's default layer

HttpResponse post_json(std::uint16_t port, const std::string& target, const std::string& body) {
  return http_request(port, {"POST", target, {{"Content-Type", "application/json"}}, body});
}

json wait_for_build(std::uint16_t port, const std::string& id,
                    const std::set<std::string>& states) {
  return wait_for_document(port, "/api/v1/builds/" + id, states);
}

const std::set<std::string> kFinished = {"succeeded", "failed", "canceled"};

json build_body(const std::vector<std::string>& jobs) {
  return {{"jobs", jobs}};
}

/// The number of vertices of every Shape in a VRML file, in order.
std::vector<std::size_t> shape_vertex_counts(const std::string& vrml) {
  std::vector<std::size_t> counts;
  std::istringstream in(vrml);
  std::string line;
  bool in_points = false;
  while (std::getline(in, line)) {
    if (line == "      point [") {
      in_points = true;
      counts.push_back(0);
    } else if (in_points && line == "      ]") {
      in_points = false;
    } else if (in_points) {
      ++counts.back();
    }
  }
  return counts;
}

/// The vertex count a PLY header declares.
std::size_t ply_vertex_count(const std::string& ply) {
  const auto at = ply.find("element vertex ");
  return at == std::string::npos ? 0 : std::stoul(ply.substr(at + 15));
}

std::string error_field(const HttpResponse& response) {
  const auto body = response.json();
  return body["error"].value("field", std::string());
}
std::string error_code(const HttpResponse& response) {
  return response.json()["error"]["code"].get<std::string>();
}

bool is_png(const std::string& bytes) {
  return bytes.rfind("\x89PNG\r\n\x1a\n", 0) == 0;
}

class Builds : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("builds"); }
  void TearDown() override {
    server_.reset();
    fs::remove_all(dir_);
  }
  server::ServerConfig config() const {
    auto config = test_config(dir_ / "data");
    // Its folder is not mounted: a print stays pending (retried), so it can be looked at.
    config.printers = {
        printer::parse_printer_argument("z1=hotfolder:" + (dir_ / "not-mounted").string())};
    return config;
  }
  void start(std::unique_ptr<server::JobEngine> engine = nullptr) {
    server_.reset();
    server_ = std::make_unique<TestServer>(config(), std::move(engine));
  }
  std::uint16_t port() const { return server_->port(); }

  fs::path dir_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(Builds, PacksEveryJobIntoOneBuildWithItsReportVrmlPicturesAndEvents) {
  start();
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 30),
                                         succeeded_sphere_job(port(), 20)};
  const auto created =
      post_json(port(), "/api/v1/builds", json{{"jobs", jobs}, {"printer", "z1"}}.dump());
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  EXPECT_EQ(created.header("location"), "/api/v1/builds/" + id);
  EXPECT_EQ(created.json()["jobs"], jobs);
  EXPECT_EQ(created.json()["gap_mm"], 2.0);
  EXPECT_EQ(created.json()["rotate"], "quarter");
  EXPECT_EQ(created.json()["printer"], "z1");

  const auto build = wait_for_build(port(), id, kFinished);
  ASSERT_EQ(build["state"], "succeeded") << build.dump();
  EXPECT_EQ(build["progress"], 1.0);
  EXPECT_EQ(build["left_over_jobs"], json::array());
  EXPECT_EQ(build["builds_needed"], 1);
  const json& report = build["report"];
  // Every job is a part; three small balls stand side by side, so the tallest sets the height.
  std::set<std::string> parts;
  long one_by_one_layers = 0;
  for (const auto& part : report["parts"]) {
    parts.insert(part["job_id"].get<std::string>());
    EXPECT_EQ(part["rotation_deg"].get<int>() % 90, 0);
    EXPECT_EQ(part["offset_mm"].size(), 3u);
    one_by_one_layers += static_cast<long>(std::ceil(part["size_mm"][2].get<double>() / kLayerMm));
  }
  EXPECT_EQ(parts, std::set<std::string>(jobs.begin(), jobs.end()));
  const double height_mm = report["height_mm"].get<double>();
  EXPECT_NEAR(height_mm, 30.0, 0.01);
  EXPECT_EQ(report["layers"].get<long>(), static_cast<long>(std::ceil(height_mm / kLayerMm)));
  EXPECT_NEAR(report["print_minutes"]["nominal"].get<double>(),
              report["layers"].get<double>() / 3.3, 1e-9);
  EXPECT_DOUBLE_EQ(report["drying_minutes"].get<double>(), 90.0);
  EXPECT_GT(report["packing_density"].get<double>(), 0.0);
  EXPECT_LT(report["packing_density"].get<double>(), 1.0);
  EXPECT_EQ(report["one_by_one"]["layers"].get<long>(), one_by_one_layers);
  EXPECT_DOUBLE_EQ(report["one_by_one"]["drying_minutes"].get<double>(), 3 * 90.0);

  // report.json is the document's report.
  const auto report_file = http_get(port(), "/api/v1/builds/" + id + "/report.json");
  ASSERT_EQ(report_file.status, 200u);
  EXPECT_EQ(report_file.json(), report);
  // The VRML holds every part with all its vertices, in placement order.
  const auto vrml = http_get(port(), "/api/v1/builds/" + id + "/result.wrl");
  ASSERT_EQ(vrml.status, 200u);
  EXPECT_EQ(vrml.header("content-type"), "model/vrml");
  EXPECT_EQ(vrml.body.rfind("#VRML V2.0 utf8", 0), 0u);
  std::vector<std::size_t> expected_counts;
  for (const auto& part : report["parts"]) {
    const auto ply =
        http_get(port(), "/api/v1/jobs/" + part["job_id"].get<std::string>() + "/result.ply");
    expected_counts.push_back(ply_vertex_count(ply.body));
  }
  EXPECT_EQ(shape_vertex_counts(vrml.body), expected_counts);
  EXPECT_EQ(expected_counts.front(), 162u);
  // The pictures are PNGs; the view is named.
  for (const char* view : {"", "?view=top", "?view=front"}) {
    const auto png = http_get(port(), "/api/v1/builds/" + id + "/preview.png" + view);
    ASSERT_EQ(png.status, 200u) << view;
    EXPECT_EQ(png.header("content-type"), "image/png");
    EXPECT_TRUE(is_png(png.body)) << view;
  }
  const auto side = http_get(port(), "/api/v1/builds/" + id + "/preview.png?view=side");
  EXPECT_EQ(side.status, 400u);
  EXPECT_EQ(error_field(side), "view");

  // The events replay the stored states and end after the last.
  const auto events = read_events(port(), "/api/v1/builds/" + id + "/events");
  std::vector<std::string> states;
  for (const auto& e : events) {
    if (e.event == "state") states.push_back(e.data["state"].get<std::string>());
    EXPECT_EQ(e.data["job_id"], id);
  }
  EXPECT_EQ(states, (std::vector<std::string>{"queued", "running", "succeeded"}));
  const auto resumed =
      read_events(port(), "/api/v1/builds/" + id + "/events", {{"Last-Event-ID", "2"}});
  ASSERT_EQ(resumed.size(), 1u);
  EXPECT_EQ(resumed[0].id, "3");

  // Listed, newest first; removed, then unknown.
  const auto second = post_json(port(), "/api/v1/builds", build_body({jobs[0]}).dump());
  ASSERT_EQ(second.status, 201u);
  const auto second_id = second.json()["id"].get<std::string>();
  wait_for_build(port(), second_id, kFinished);
  const auto list = http_get(port(), "/api/v1/builds").json()["builds"];
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0]["id"], second_id);
  EXPECT_EQ(list[1]["id"], id);
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/builds/" + second_id, {}, ""}).status, 204u);
  // Removed, its addresses answer 410 with what it was (a tombstone), unlike an unknown id.
  const auto gone = http_get(port(), "/api/v1/builds/" + second_id);
  EXPECT_EQ(gone.status, 410u);
  EXPECT_EQ(gone.json()["error"]["code"], "gone");
  EXPECT_NE(gone.json()["error"]["message"].get<std::string>().find("removed (deleted) after it "
                                                                    "succeeded"),
            std::string::npos)
      << gone.body;
  EXPECT_EQ(http_get(port(), "/api/v1/builds/" + second_id + "/result.wrl").status, 410u);
  EXPECT_EQ(http_get(port(), "/api/v1/builds/" + second_id + "/events").status, 410u);
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/builds/" + second_id, {}, ""}).status, 410u);
  EXPECT_EQ(http_get(port(), "/api/v1/builds/" + std::string(32, 'c')).status, 404u);
  EXPECT_FALSE(fs::exists(server_->config().data_dir / "builds" / second_id));
}

// A build follows its printer's profile (issue 16): an HP's bed, layer and speed.
TEST_F(Builds, ABuildForAnotherPrinterUsesItsProfile) {
  auto settings = config();
  settings.printers[0].model = *find_builtin_profile("hp-jet-fusion-580");
  server_ = std::make_unique<TestServer>(settings, nullptr);
  // Prepared for the first printer's profile, the HP's, at its 0.08 mm layer.
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 30)};
  const auto created =
      post_json(port(), "/api/v1/builds", json{{"jobs", jobs}, {"printer", "z1"}}.dump());
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto build = wait_for_build(port(), created.json()["id"].get<std::string>(), kFinished);
  ASSERT_EQ(build["state"], "succeeded") << build.dump();
  const json& report = build["report"];
  EXPECT_EQ(report["printer"], "hp-jet-fusion-580");
  EXPECT_EQ(report["build_volume_mm"], (json{332.0, 190.0, 248.0}));
  EXPECT_EQ(report["layer_mm"], 0.08);
  const double height_mm = report["height_mm"].get<double>();
  const auto layers = static_cast<long>(std::ceil(height_mm / 0.08 * (1 - 1e-12)));
  EXPECT_EQ(report["layers"].get<long>(), layers);
  // 28.8 mm of height an hour, applied to the stacked layers.
  EXPECT_NEAR(report["print_minutes"]["nominal"].get<double>(), layers * 0.08 / 28.8 * 60, 1e-9);
  EXPECT_DOUBLE_EQ(report["drying_minutes"].get<double>(), 0.0);
}

TEST_F(Builds, WhatDoesNotFitTheFirstBuildIsLeftOverForAnother) {
  start();
  // Two 150 mm balls: side by side they need 2 x 150 mm + 3 gaps, more than either side of the
  // bed, and stacked more than its 204 mm height: one build each.
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 150),
                                         succeeded_sphere_job(port(), 150)};
  const auto created = post_json(port(), "/api/v1/builds", build_body(jobs).dump());
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto build = wait_for_build(port(), created.json()["id"], kFinished);
  ASSERT_EQ(build["state"], "succeeded") << build.dump();
  EXPECT_EQ(build["builds_needed"], 2);
  ASSERT_EQ(build["report"]["parts"].size(), 1u);
  const auto in_build = build["report"]["parts"][0]["job_id"].get<std::string>();
  ASSERT_EQ(build["left_over_jobs"].size(), 1u);
  const auto left_over = build["left_over_jobs"][0].get<std::string>();
  EXPECT_EQ(std::set<std::string>({in_build, left_over}),
            std::set<std::string>(jobs.begin(), jobs.end()));
  const auto vrml =
      http_get(port(), "/api/v1/builds/" + build["id"].get<std::string>() + "/result.wrl");
  EXPECT_EQ(shape_vertex_counts(vrml.body).size(), 1u);
}

// rotate "free": the packer tries every 15 degrees, and the report says so; every part's turn
// is a multiple of 15, and the parts are all in the one build.
TEST_F(Builds, FreeTurnsAreEveryFifteenDegrees) {
  start();
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 25)};
  const auto created =
      post_json(port(), "/api/v1/builds", json{{"jobs", jobs}, {"rotate", "free"}}.dump());
  ASSERT_EQ(created.status, 201u) << created.body;
  EXPECT_EQ(created.json()["rotate"], "free");
  const auto build = wait_for_build(port(), created.json()["id"].get<std::string>(), kFinished);
  ASSERT_EQ(build["state"], "succeeded") << build.dump();
  EXPECT_EQ(build["rotate"], "free");
  const json& report = build["report"];
  EXPECT_EQ(report["rotate"], "free");
  EXPECT_EQ(report["rotate_step_deg"], 15);
  ASSERT_EQ(report["parts"].size(), 2u);
  for (const auto& part : report["parts"]) {
    const int deg = part["rotation_deg"].get<int>();
    EXPECT_EQ(deg % 15, 0) << deg;
    EXPECT_GE(deg, 0);
    EXPECT_LT(deg, 360);
  }
}

TEST_F(Builds, EveryRefusalHasItsStatusAndNamesItsField) {
  start();
  const auto job = succeeded_sphere_job(port(), 20);
  const auto large =
      succeeded_sphere_job(port(), 200);  // 200 mm wide: more than 203 mm less two gaps
  struct Case {
    std::string body;
    unsigned status;
    std::string code, field;
  } cases[] = {
      {"{\"jobs\": [", 400, "bad_params", "body"},
      {"[1, 2]", 400, "bad_params", "body"},
      {R"({"jobs": []})", 400, "bad_params", "jobs"},
      {R"({"jobs": "x"})", 400, "bad_params", "jobs"},
      {R"({})", 400, "bad_params", "jobs"},
      {json{{"jobs", {job, 7}}}.dump(), 400, "bad_params", "jobs[1]"},
      {json{{"jobs", {job, job}}}.dump(), 400, "bad_params", "jobs[1]"},
      {json{{"jobs", json::array({job})}, {"gap_mm", 25}}.dump(), 400, "bad_params", "gap_mm"},
      {json{{"jobs", json::array({job})}, {"gap_mm", -1}}.dump(), 400, "bad_params", "gap_mm"},
      {json{{"jobs", json::array({job})}, {"gap_mm", "2"}}.dump(), 400, "bad_params", "gap_mm"},
      {json{{"jobs", json::array({job})}, {"rotate", "any"}}.dump(), 400, "bad_params", "rotate"},
      {json{{"jobs", json::array({job})}, {"printer", "nope"}}.dump(), 400, "unknown_printer",
       "printer"},
      {json{{"jobs", json::array({job})}, {"printer", 3}}.dump(), 400, "bad_params", "printer"},
      {json{{"jobs", json::array({job})}, {"colour", "red"}}.dump(), 400, "unknown_field",
       "colour"},
      {json{{"jobs", {job, std::string(32, 'a')}}}.dump(), 404, "not_found", "jobs[1]"},
      {json{{"jobs", json::array({"not-an-id"})}}.dump(), 404, "not_found", "jobs[0]"},
      {json{{"jobs", {job, large}}}.dump(), 422, "part_too_large", "jobs[1]"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.body);
    const auto response = post_json(port(), "/api/v1/builds", c.body);
    ASSERT_EQ(response.status, c.status) << response.body;
    EXPECT_EQ(error_code(response), c.code);
    EXPECT_EQ(error_field(response), c.field);
  }
  // The same large part fits without the gap: the refusal is the volume's, not the part's.
  EXPECT_EQ(
      post_json(port(), "/api/v1/builds",
                json{{"jobs", json::array({large})}, {"gap_mm", 0}, {"rotate", "none"}}.dump())
          .status,
      201u);
  EXPECT_EQ(http_get(port(), "/api/v1/builds/" + std::string(32, 'b')).status, 404u);
  EXPECT_EQ(http_get(port(), "/api/v1/builds/nope").status, 404u);
  EXPECT_EQ(http_get(port(), "/api/v1/builds?limit=0").status, 400u);
}

TEST_F(Builds, AJobNotSucceededIs409AndABuildNotSucceededHasNoFilesNorPrint) {
  start();
  const auto job = succeeded_sphere_job(port(), 20);
  // From here on runs and plannings hold until stopped.
  start(std::make_unique<HoldingEngine>());
  const auto running = upload_raw(port(), sphere_ply(2), "?filename=held.ply");
  ASSERT_EQ(running.status, 201u);
  const auto running_id = running.json()["id"].get<std::string>();
  wait_for_state(port(), running_id, {"running"});
  const auto refused = post_json(port(), "/api/v1/builds", build_body({job, running_id}).dump());
  ASSERT_EQ(refused.status, 409u) << refused.body;
  EXPECT_EQ(error_code(refused), "wrong_state");
  EXPECT_EQ(error_field(refused), "jobs[1]");

  const auto created = post_json(port(), "/api/v1/builds", build_body({job}).dump());
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  wait_for_build(port(), id, {"running"});
  for (const char* file : {"/result.wrl", "/report.json", "/preview.png"}) {
    const auto response = http_get(port(), "/api/v1/builds/" + id + file);
    EXPECT_EQ(response.status, 409u) << file;
    EXPECT_EQ(error_code(response), "wrong_state") << file;
  }
  const auto print = post_json(port(), "/api/v1/builds/" + id + "/print", R"({"printer": "z1"})");
  EXPECT_EQ(print.status, 409u);
  EXPECT_EQ(error_code(print), "wrong_state");
  // A running build is asked to stop (202) and ends canceled.
  const auto stopping = http_request(port(), {"DELETE", "/api/v1/builds/" + id, {}, ""});
  EXPECT_EQ(stopping.status, 202u);
  EXPECT_TRUE(stopping.json()["cancel_requested"].get<bool>());
  EXPECT_EQ(wait_for_build(port(), id, kFinished)["state"], "canceled");
  EXPECT_FALSE(fs::exists(server_->config().data_dir / "builds" / id / "result.wrl"));
}

TEST_F(Builds, BuildsQueuedOrRunningAtARestartArePlannedAgainAndLoseNothing) {
  start();
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 25)};
  // A build running when the server stops goes back to queued (the shutdown's stop).
  start(std::make_unique<HoldingEngine>());
  const auto stopped = post_json(port(), "/api/v1/builds", build_body(jobs).dump());
  ASSERT_EQ(stopped.status, 201u);
  const auto stopped_id = stopped.json()["id"].get<std::string>();
  wait_for_build(port(), stopped_id, {"running"});
  server_.reset();

  // As a kill -9 leaves them: one build queued, one running with half a file and a temporary.
  const auto data = config().data_dir;
  std::string queued_id, killed_id;
  {
    const auto owned = server::open_build_store(config().store, data);
    auto& store = *owned;
    for (std::string* id : {&queued_id, &killed_id}) {
      api::Build build;
      build.id = *id = std::string(31, id == &queued_id ? 'c' : 'd') + "0";
      build.request.jobs = jobs;
      build.created_at_ms = server::now_ms();
      store.insert(build);
    }
    ASSERT_TRUE(store.transition(killed_id, {api::JobState::queued},
                                 {.to = api::JobState::running, .start_attempt = true}));
    fs::create_directories(data / "builds" / killed_id);
    std::ofstream(data / "builds" / killed_id / "result.wrl") << "#VRML V2.0 utf8\nShape {";
    fs::create_directories(data / "builds" / killed_id / "attempt-1");
    std::ofstream(data / "builds" / killed_id / "attempt-1" / "result.wrl") << "#VRML V2.0";
    std::ofstream(data / "builds" / killed_id / ".report.json.tmp-a1b2c3") << "{";
  }
  start();
  for (const auto& id : {stopped_id, queued_id, killed_id}) {
    const auto build = wait_for_build(port(), id, kFinished);
    ASSERT_EQ(build["state"], "succeeded") << build.dump();
    EXPECT_EQ(build["report"]["parts"].size(), 2u);
    EXPECT_EQ(build["left_over_jobs"], json::array());
    const auto vrml = http_get(port(), "/api/v1/builds/" + id + "/result.wrl");
    EXPECT_EQ(shape_vertex_counts(vrml.body), (std::vector<std::size_t>{162, 162}));
  }
  EXPECT_EQ(wait_for_build(port(), killed_id, kFinished)["attempts"], 2);
  EXPECT_EQ(wait_for_build(port(), stopped_id, kFinished)["attempts"], 2);
  EXPECT_FALSE(fs::exists(data / "builds" / killed_id / ".report.json.tmp-a1b2c3"));
  // Each run wrote to its attempt's folder; the one that succeeded promoted its files, and
  // none is left.
  for (const auto& id : {stopped_id, queued_id, killed_id}) {
    for (const auto& entry : fs::directory_iterator(data / "builds" / id)) {
      EXPECT_FALSE(entry.path().filename().string().starts_with("attempt-")) << entry.path();
    }
  }
  // The killed build's history says what happened: it ran, went back to queued, ran again.
  std::vector<std::string> states;
  for (const auto& e : read_events(port(), "/api/v1/builds/" + killed_id + "/events")) {
    if (e.event == "state") states.push_back(e.data["state"].get<std::string>());
  }
  EXPECT_EQ(states,
            (std::vector<std::string>{"queued", "running", "queued", "running", "succeeded"}));
}

TEST_F(Builds, AKillMinusNineOfTheServerWhilePlanningLosesNoBuild) {
  const auto data = dir_ / "child";
  std::vector<std::string> jobs;
  std::string id;
  {
    ChildServer child(data);
    jobs = {succeeded_sphere_job(child.port(), 20), succeeded_sphere_job(child.port(), 20)};
    const auto created = post_json(child.port(), "/api/v1/builds", build_body(jobs).dump());
    ASSERT_EQ(created.status, 201u) << created.body;
    id = created.json()["id"].get<std::string>();
    child.kill_now();  // queued, running or written: whatever it was, it is stored
  }
  ChildServer child(data);
  const auto build = wait_for_build(child.port(), id, kFinished);
  ASSERT_EQ(build["state"], "succeeded") << build.dump();
  EXPECT_EQ(build["report"]["parts"].size(), 2u);
  const auto vrml = http_get(child.port(), "/api/v1/builds/" + id + "/result.wrl");
  EXPECT_EQ(shape_vertex_counts(vrml.body), (std::vector<std::size_t>{162, 162}));
}

TEST_F(Builds, APrintIsOneSpoolEntryWhoseTicketListsTheParts) {
  start();
  const std::vector<std::string> jobs = {succeeded_sphere_job(port(), 20),
                                         succeeded_sphere_job(port(), 20)};
  const auto created =
      post_json(port(), "/api/v1/builds", json{{"jobs", jobs}, {"printer", "z1"}}.dump());
  ASSERT_EQ(created.status, 201u);
  const auto id = created.json()["id"].get<std::string>();
  ASSERT_EQ(wait_for_build(port(), id, kFinished)["state"], "succeeded");

  // The build's own printer when the body names none.
  const auto printed = post_json(port(), "/api/v1/builds/" + id + "/print", "");
  ASSERT_EQ(printed.status, 201u) << printed.body;
  const auto entry = printed.json();
  EXPECT_EQ(entry["job_id"], id);
  EXPECT_EQ(entry["printer"], "z1");
  const json& ticket = entry["ticket"];
  EXPECT_EQ(ticket["job_id"], id);
  EXPECT_EQ(std::set<std::string>(ticket["parts"].begin(), ticket["parts"].end()),
            std::set<std::string>(jobs.begin(), jobs.end()));
  const auto report = http_get(port(), "/api/v1/builds/" + id).json()["report"];
  EXPECT_EQ(ticket["layers"], report["layers"]);
  // Asked again: the same entry, not a second print.
  const auto again = post_json(port(), "/api/v1/builds/" + id + "/print", R"({"printer": "z1"})");
  EXPECT_EQ(again.status, 409u);
  EXPECT_EQ(error_code(again), "already_spooled");
  EXPECT_EQ(again.json()["spool_entry"]["id"], entry["id"]);
  const auto spool = http_get(port(), "/api/v1/spool?job_id=" + id).json()["entries"];
  EXPECT_EQ(spool.size(), 1u);
  EXPECT_EQ(http_get(port(), "/api/v1/builds/" + id).json()["spool_entry"]["id"], entry["id"]);
  // Waiting to print, it cannot be removed.
  const auto remove = http_request(port(), {"DELETE", "/api/v1/builds/" + id, {}, ""});
  EXPECT_EQ(remove.status, 409u);
  EXPECT_EQ(error_code(remove), "wrong_state");
  // Errors of the print route name the printer.
  const auto unknown =
      post_json(port(), "/api/v1/builds/" + id + "/print", R"({"printer": "nope"})");
  EXPECT_EQ(unknown.status, 400u);
  EXPECT_EQ(error_field(unknown), "printer");
  const auto other = post_json(port(), "/api/v1/builds", build_body({jobs[0]}).dump());
  const auto other_id = other.json()["id"].get<std::string>();
  wait_for_build(port(), other_id, kFinished);
  const auto no_printer = post_json(port(), "/api/v1/builds/" + other_id + "/print", "");
  EXPECT_EQ(no_printer.status, 400u);
  EXPECT_EQ(error_field(no_printer), "printer");
}

}  // namespace
}  // namespace countershade::testing
