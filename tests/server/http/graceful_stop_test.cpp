// SIGTERM drains before the server exits (measured on the real executable): a download being
// sent finishes whole, an event stream ends with a last "stopping" event at once, the process
// exits as soon as they are done; a client that never takes its answer is cut at the drain
// time; connections with nothing to send (never a byte, or idle between requests) close at
// once and hold nothing up.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <fstream>
#include <future>

#include "support/raw_connection.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kFileBytes = 12 * 1024 * 1024;
constexpr std::string_view kDownload =
    "GET /app.js HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";

class GracefulStop : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("graceful-stop");
    std::filesystem::create_directories(dir_ / "www");
    std::ofstream(dir_ / "www" / "app.js", std::ios::binary) << std::string(kFileBytes, 'x');
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  void start(int drain_seconds) {
    const auto config = dir_ / "config.json";
    std::ofstream(config) << nlohmann::json{{"drain_seconds", drain_seconds}}.dump();
    server_ = std::make_unique<ChildServer>(
        dir_ / "data", std::vector<std::string>{"--config", config.string(), "--www-dir",
                                                (dir_ / "www").string()});
  }
  std::uint16_t port() const { return server_->port(); }

  std::filesystem::path dir_;
  std::unique_ptr<ChildServer> server_;
};

TEST_F(GracefulStop, ADownloadFinishesAndAStreamEndsWithALastEventThenItExits) {
  start(20);
  // A job of minutes (10242 vertices x 65536 rays), running, and its event stream.
  const auto created = upload_raw(port(), sphere_ply(5), "?params=%7B%22rays%22%3A65536%7D");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  wait_for_state(port(), id, {"running"});
  auto stream = std::async(std::launch::async, [&] {
    auto events = read_events(port(), "/api/v1/jobs/" + id + "/events", {}, 60s);
    return std::make_pair(std::move(events), Clock::now());
  });
  // A download that takes about 3 s at the client's pace.
  RawConnection download(port(), 32 * 1024);
  ASSERT_TRUE(download.send(kDownload));
  std::this_thread::sleep_for(300ms);

  const auto t0 = Clock::now();
  auto exited = std::async(std::launch::async, [&] {
    const int status = server_->terminate();
    return std::make_pair(status, Clock::now());
  });
  const auto received = download.read_paced(4 * 1024 * 1024, 30s);
  const auto responses = parse_responses(received.bytes);
  ASSERT_EQ(responses.size(), 1u) << received.bytes.size() << " bytes arrived";
  EXPECT_EQ(responses[0].status, 200u);
  EXPECT_EQ(responses[0].body.size(), kFileBytes) << "the download was cut";

  const auto [events, stream_ended] = stream.get();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().event, "stopping");
  EXPECT_LT(stream_ended - t0, 1s) << "the stream was not ended at once";

  const auto [status, exit_time] = exited.get();
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_GT(exit_time - t0, 2s) << "exited before the download was done";
  EXPECT_LT(exit_time - t0, 15s) << "waited for more than the download";

  // The running job was stopped after the drain, and is queued again for the next start.
  ChildServer again(dir_ / "data");
  const auto job = http_get(again.port(), "/api/v1/jobs/" + id).json();
  EXPECT_TRUE(job["state"] == "queued" || job["state"] == "running") << job.dump();
}

TEST_F(GracefulStop, AClientThatNeverTakesItsAnswerIsCutAtTheDrainTime) {
  start(2);
  RawConnection stuck(port(), 32 * 1024);
  ASSERT_TRUE(stuck.send(kDownload));  // and never reads
  std::this_thread::sleep_for(300ms);
  const auto t0 = Clock::now();
  const int status = server_->terminate();
  const auto took = Clock::now() - t0;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_GE(took, 1900ms);
  EXPECT_LT(took, 5s);
}

TEST_F(GracefulStop, SilentAndIdleConnectionsCloseAtOnceAndHoldNothingUp) {
  start(20);
  // A connection that never sends a byte (a browser's preconnect), and a keep-alive one that
  // got its answer and sends nothing more: neither may hold the 20 s drain open.
  RawConnection silent(port());
  RawConnection idle(port());
  ASSERT_TRUE(idle.send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  ASSERT_EQ(idle.read_responses(1, 5s).size(), 1u);
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE(silent.peer_closed());
  EXPECT_FALSE(idle.peer_closed());

  const auto t0 = Clock::now();
  const int status = server_->terminate();
  const auto took = Clock::now() - t0;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_LT(took, 3s) << "the drain waited for connections that had nothing to send";
  EXPECT_TRUE(silent.peer_closed());
  EXPECT_TRUE(idle.peer_closed());
}

}  // namespace
}  // namespace countershade::testing
