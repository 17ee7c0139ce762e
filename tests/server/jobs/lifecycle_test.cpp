// Whole job lifecycles with the real engine over real HTTP: raw and multipart uploads, polling,
// SSE events in order (and resumed with Last-Event-ID), WRL/PLY/3MF/OBJ/report downloads parsed,
// listing, metrics, cancel of a running engine job (DELETE, and the cancel-only route, which
// never removes a finished job), and the bunny when the samples are there.
#include <gtest/gtest.h>

#include <fstream>

#include "engine/io/mesh_reader.h"
#include "server/http/sha256.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

class Lifecycle : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("lifecycle");
    server_ = std::make_unique<TestServer>(test_config(dir_));
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  std::uint16_t port() const { return server_->port(); }

  /// Downloads both results and the report and checks they parse and match the input.
  void check_results(const std::string& id, std::size_t input_vertices) {
    const auto wrl = http_get(port(), "/api/v1/jobs/" + id + "/result.wrl");
    ASSERT_EQ(wrl.status, 200u);
    EXPECT_EQ(wrl.body.rfind("#VRML V2.0 utf8", 0), 0u);
    EXPECT_NE(wrl.body.find("Color"), std::string::npos);
    const auto ply = http_get(port(), "/api/v1/jobs/" + id + "/result.ply");
    ASSERT_EQ(ply.status, 200u);
    const auto ply_path = dir_ / (id + "-downloaded.ply");
    std::ofstream(ply_path, std::ios::binary) << ply.body;
    const auto mesh = read_mesh(ply_path);
    EXPECT_EQ(mesh.mesh.vertex_count(), input_vertices);
    EXPECT_TRUE(mesh.mesh.has_colors());
    // The 3MF is a ZIP package holding the model part; the OBJ has a coloured vertex line
    // per vertex (their contents: tests/engine/io/threemf_writer_test, obj_writer_test).
    const auto threemf = http_get(port(), "/api/v1/jobs/" + id + "/result.3mf");
    ASSERT_EQ(threemf.status, 200u);
    EXPECT_EQ(threemf.header("content-type"), "model/3mf");
    EXPECT_EQ(threemf.header("content-disposition"),
              "attachment; filename=\"" + id.substr(0, 8) + "-result.3mf\"");
    EXPECT_EQ(threemf.body.substr(0, 4), std::string("PK\x03\x04", 4));
    EXPECT_NE(threemf.body.find("3D/3dmodel.model"), std::string::npos);
    const auto obj = http_get(port(), "/api/v1/jobs/" + id + "/result.obj");
    ASSERT_EQ(obj.status, 200u);
    EXPECT_EQ(obj.header("content-type"), "model/obj");
    EXPECT_EQ(coloured_obj_vertices(obj.body), input_vertices);
    const auto report = http_get(port(), "/api/v1/jobs/" + id + "/report.json");
    ASSERT_EQ(report.status, 200u);
    EXPECT_TRUE(report.json().is_object());
  }

  std::filesystem::path dir_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(Lifecycle, RawUploadPollEventsAndDownloads) {
  const auto mesh = sphere_ply(3);  // 642 vertices
  server::Sha256 digest;
  digest.update(mesh);
  const auto sha = digest.hex_digest();
  const auto created = upload_raw(port(), mesh,
                                  "?filename=sphere.ply&sha256=" + sha +
                                      "&params=%7B%22rays%22%3A32%2C%22height_mm%22%3A40%7D");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto job = created.json();
  const auto id = job["id"].get<std::string>();
  EXPECT_EQ(created.header("location"), "/api/v1/jobs/" + id);
  EXPECT_EQ(job["format"], "ply");
  EXPECT_EQ(job["filename"], "sphere.ply");
  EXPECT_EQ(job["sha256"], sha);
  EXPECT_EQ(job["vertex_count"], 642);
  EXPECT_EQ(job["params"]["rays"], 32);  // as applied: every key
  EXPECT_TRUE(job["params"].contains("strength"));

  const auto events = read_events(port(), "/api/v1/jobs/" + id + "/events");
  ASSERT_GE(events.size(), 3u);
  std::vector<std::string> states;
  std::uint64_t last_state_id = 0;
  for (const auto& event : events) {
    const auto state_id = std::stoull(event.id.substr(0, event.id.find('.')));
    EXPECT_GE(state_id, last_state_id) << "out of order: " << event.id;
    last_state_id = state_id;
    if (event.event == "state") states.push_back(event.data["state"]);
    if (event.event == "progress") {
      EXPECT_EQ(event.data["state"], "running");
    }
  }
  EXPECT_EQ(states, (std::vector<std::string>{"queued", "running", "succeeded"}));

  const auto done = wait_for_state(port(), id, {"succeeded", "failed"});
  ASSERT_EQ(done["state"], "succeeded") << done.dump();
  EXPECT_EQ(done["progress"], 1.0);
  EXPECT_TRUE(done["report"].is_object());
  EXPECT_FALSE(done["finished_at"].is_null());
  check_results(id, 642);

  // Resume after state event 2 (running): only the terminal state event remains.
  const auto resumed =
      read_events(port(), "/api/v1/jobs/" + id + "/events", {{"Last-Event-ID", "2.5"}});
  ASSERT_EQ(resumed.size(), 1u);
  EXPECT_EQ(resumed[0].id, "3");
  EXPECT_EQ(resumed[0].data["state"], "succeeded");
}

TEST_F(Lifecycle, MultipartUploadAsCurlSendsIt) {
  const std::string boundary = "------------------------d74496d66958873e";
  const auto body = multipart_body(boundary, {{"params", "", R"({"rays": 16, "height_mm": 30})"},
                                              {"file", "ball.ply", sphere_ply(2)}});
  const auto created =
      http_request(port(), {"POST",
                            "/api/v1/jobs",
                            {{"Content-Type", "multipart/form-data; boundary=" + boundary}},
                            body});
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  EXPECT_EQ(created.json()["filename"], "ball.ply");
  const auto done = wait_for_state(port(), id, {"succeeded", "failed"});
  ASSERT_EQ(done["state"], "succeeded") << done.dump();
  check_results(id, 162);

  const auto list = http_get(port(), "/api/v1/jobs?state=succeeded");
  ASSERT_EQ(list.status, 200u);
  EXPECT_EQ(list.json()["jobs"][0]["id"], id);
  const auto metrics = http_get(port(), "/metrics");
  EXPECT_NE(metrics.body.find("countershade_jobs{state=\"succeeded\"} 1"), std::string::npos)
      << metrics.body;
  EXPECT_NE(metrics.body.find("countershade_stage_seconds_sum{stage=\"ambient_occlusion\"}"),
            std::string::npos);
}

TEST_F(Lifecycle, RaysPerSecondGaugeIsTheEnginesMeasureAlsoForObj) {
  // An OBJ declares no vertex count in a header: the gauge must not depend on one.
  const auto created = upload_raw(port(), to_obj(make_icosphere(10.0, 3)),
                                  "?filename=ball.obj&params=%7B%22rays%22%3A32%7D");
  ASSERT_EQ(created.status, 201u) << created.body;
  EXPECT_EQ(created.json()["format"], "obj");
  const auto done =
      wait_for_state(port(), created.json()["id"].get<std::string>(), {"succeeded", "failed"});
  ASSERT_EQ(done["state"], "succeeded") << done.dump();
  const double reported = done["report"]["ambient_occlusion"]["rays_per_second"].get<double>();
  ASSERT_GT(reported, 0.0);
  const auto metrics = http_get(port(), "/metrics").body;
  const std::string name = "\ncountershade_ao_rays_per_second ";
  const auto at = metrics.find(name);
  ASSERT_NE(at, std::string::npos) << metrics;
  EXPECT_NEAR(std::stod(metrics.substr(at + name.size())), reported, reported * 1e-5) << metrics;
}

TEST_F(Lifecycle, CancelStopsARunningEngineJobWithinASecond) {
  // 10242 vertices x 65536 rays would take minutes: it must be stopped, not finished.
  const auto created = upload_raw(port(), sphere_ply(5), "?params=%7B%22rays%22%3A65536%7D");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    const auto job = http_get(port(), "/api/v1/jobs/" + id).json();
    if (job["stage"] == "ambient_occlusion") break;
    ASSERT_NE(job["state"], "failed") << job.dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""}).status, 202u);
  const auto job = wait_for_state(port(), id, {"canceled", "failed", "succeeded"});
  EXPECT_EQ(job["state"], "canceled");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + id + "/result.ply").status, 409u);
}

TEST_F(Lifecycle, CancelRouteCancelsQueuedAndRunningJobsAndNeverRemovesAFinishedOne) {
  const auto cancel = [&](const std::string& id) {
    return http_request(port(), {"POST", "/api/v1/jobs/" + id + "/cancel", {}, ""});
  };
  // A small job that succeeds: its cancel is 409 already_finished and the result stays.
  const auto small = upload_raw(port(), sphere_ply(1), "?params=%7B%22rays%22%3A16%7D");
  ASSERT_EQ(small.status, 201u) << small.body;
  const std::string done = small.json()["id"];
  ASSERT_EQ(wait_for_state(port(), done, {"succeeded", "failed"})["state"], "succeeded");
  const auto late = cancel(done);
  EXPECT_EQ(late.status, 409u) << late.body;
  EXPECT_EQ(late.json()["error"]["code"], "already_finished");
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + done).json()["state"], "succeeded");
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + done + "/result.wrl").status, 200u);

  // One worker: a long job runs, a second one waits behind it.
  const auto long_params = "?params=%7B%22rays%22%3A65536%7D";
  const auto running =
      upload_raw(port(), sphere_ply(5), long_params).json()["id"].get<std::string>();
  const auto queued =
      upload_raw(port(), sphere_ply(5), long_params).json()["id"].get<std::string>();
  wait_for_state(port(), running, {"running"});
  const auto canceled_queued = cancel(queued);
  ASSERT_EQ(canceled_queued.status, 200u) << canceled_queued.body;
  EXPECT_EQ(canceled_queued.json()["state"], "canceled");
  const auto stopping = cancel(running);
  ASSERT_EQ(stopping.status, 202u) << stopping.body;
  EXPECT_TRUE(stopping.json()["cancel_requested"].get<bool>());
  EXPECT_EQ(wait_for_state(port(), running, {"canceled", "failed", "succeeded"})["state"],
            "canceled");
  // Canceled jobs are finished too: a second cancel changes nothing and removes nothing.
  for (const auto& id : {queued, running}) {
    const auto again = cancel(id);
    EXPECT_EQ(again.status, 409u) << again.body;
    EXPECT_EQ(again.json()["error"]["code"], "already_finished");
    EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + id).status, 200u);
  }
  // Unknown, malformed and removed jobs, and the wrong method.
  EXPECT_EQ(cancel(std::string(32, 'a')).status, 404u);
  EXPECT_EQ(cancel("not-a-job").status, 404u);
  ASSERT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + done, {}, ""}).status, 204u);
  EXPECT_EQ(cancel(done).status, 410u);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/" + queued + "/cancel").status, 405u);
}

TEST_F(Lifecycle, StanfordBunny) {
  const std::filesystem::path bunny =
      std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  if (!std::filesystem::exists(bunny)) GTEST_SKIP() << "no sample scan at " << bunny;
  const auto created = upload_raw(port(), read_file(bunny),
                                  "?filename=stanford-bunny.obj&params=%7B%22rays%22%3A32%7D");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  EXPECT_EQ(created.json()["format"], "obj");
  const auto done = wait_for_state(port(), id, {"succeeded", "failed"}, std::chrono::seconds(240));
  ASSERT_EQ(done["state"], "succeeded") << done.dump();
  const auto ply = http_get(port(), "/api/v1/jobs/" + id + "/result.ply");
  ASSERT_EQ(ply.status, 200u);
  const auto path = dir_ / "bunny-result.ply";
  std::ofstream(path, std::ios::binary) << ply.body;
  const auto mesh = read_mesh(path);
  EXPECT_GT(mesh.mesh.vertex_count(), 30000u);
  EXPECT_EQ(mesh.mesh.colors.size(), mesh.mesh.vertex_count());
}

}  // namespace
}  // namespace countershade::testing
