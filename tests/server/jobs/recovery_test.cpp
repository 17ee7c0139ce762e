// Restart recovery: a job interrupted by a graceful stop, and by kill -9 of the server process,
// runs again after a restart on the same data dir and finishes with a right result.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <fstream>

#include "engine/io/mesh_reader.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

/// The vertex count of a succeeded job's downloaded PLY result, after its second attempt.
std::size_t rerun_result_vertices(std::uint16_t port, const std::string& id,
                                  const std::filesystem::path& dir) {
  const auto job = wait_for_state(port, id, {"succeeded", "failed"}, std::chrono::seconds(240));
  EXPECT_EQ(job["state"], "succeeded") << job.dump();
  EXPECT_EQ(job["attempts"], 2);
  const auto ply = http_get(port, "/api/v1/jobs/" + id + "/result.ply");
  if (ply.status != 200u) return 0;
  std::ofstream(dir / "out.ply", std::ios::binary) << ply.body;
  return read_mesh(dir / "out.ply").mesh.vertex_count();
}

TEST(Recovery, GracefulStopRequeuesAndRestartFinishes) {
  const auto dir = make_temp_dir("recovery");
  std::string id;
  {
    // The holding engine keeps the job running until the stop.
    TestServer first(test_config(dir), std::make_unique<HoldingEngine>());
    const auto created = upload_raw(first.port(), sphere_ply(3), "?params=%7B%22rays%22%3A32%7D");
    ASSERT_EQ(created.status, 201u) << created.body;
    id = created.json()["id"].get<std::string>();
    wait_for_state(first.port(), id, {"running"});
    first.stop();
  }
  {
    TestServer second(test_config(dir));
    EXPECT_EQ(rerun_result_vertices(second.port(), id, dir), 642u);
    // The state history survived: queued, running, queued (the stop), running, succeeded.
    const auto events = read_events(second.port(), "/api/v1/jobs/" + id + "/events");
    std::vector<std::string> states;
    for (const auto& event : events) {
      if (event.event == "state") states.push_back(event.data["state"]);
    }
    EXPECT_EQ(states,
              (std::vector<std::string>{"queued", "running", "queued", "running", "succeeded"}));
  }
  std::filesystem::remove_all(dir);
}

TEST(Recovery, KilledServerRerunsTheJobAfterRestart) {
  const auto dir = make_temp_dir("kill9");
  std::string id;
  {
    ChildServer first(dir);
    // Long enough to be mid-AO when killed (10242 vertices x 2048 rays).
    const auto created = upload_raw(first.port(), sphere_ply(5), "?params=%7B%22rays%22%3A2048%7D");
    ASSERT_EQ(created.status, 201u) << created.body;
    id = created.json()["id"].get<std::string>();
    wait_for_state(first.port(), id, {"running"});
    first.kill_now();
  }
  {
    ChildServer second(dir);
    EXPECT_EQ(rerun_result_vertices(second.port(), id, dir), 10242u);
    // SIGTERM: a clean exit.
    const int status = second.terminate();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace countershade::testing
