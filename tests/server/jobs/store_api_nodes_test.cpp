// Two api nodes and a worker node, three countershade-server processes on one PostgreSQL store
// and one data dir (issue 17): nothing of the data dir's SQLite file is in use on a shared
// store, so both api nodes serve at once (no standby). A job uploaded at one node is followed
// (its event stream) and downloaded at the other; a build made at one is seen, downloaded and
// printed at the other; the printer is driven by one node only, and every print (three jobs'
// automatic prints and the build's) is delivered once, into the one hot folder both nodes name.
// A build's progress reaches the event streams of both api nodes, whichever of them plans it.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <future>
#include <set>
#include <thread>

#include "server/storage/pg_connection.h"
#include "server/storage/pg_printer_locks.h"
#include "support/pg_cluster.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using std::chrono::milliseconds;

class StoreApiNodesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (PgCluster::shared() == nullptr) GTEST_SKIP() << PgCluster::missing_reason();
    url_ = PgCluster::shared()->fresh_schema_url();
    dir_ = make_temp_dir("store-api-nodes");
    fs::create_directories(dir_ / "hot");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<ChildServer> node(const std::string& role) {
    return std::make_unique<ChildServer>(
        dir_, std::vector<std::string>{"--store", url_, "--role", role, "--printer",
                                       "lab=hotfolder:" + (dir_ / "hot").string()});
  }

  std::string url_;
  fs::path dir_;
};

HttpResponse post_json(std::uint16_t port, const std::string& target, const json& body) {
  return http_request(port, {"POST", target, {{"Content-Type", "application/json"}}, body.dump()});
}

TEST_F(StoreApiNodesTest, TwoApiNodesServeOneStoreAndOneDataDirAtOnce) {
  const auto a = node("api");
  const auto b = node("api");  // started while a runs: it does not wait for a
  const auto worker = node("worker");
  ASSERT_EQ(http_get(b->port(), "/healthz").status, 200u);

  // Uploaded at a, each with an automatic print; the first followed at b from before it runs.
  // params {"rays": 32, "print": {"printer": "lab"}}
  const std::string query =
      "?filename=ball.ply&params=%7B%22rays%22%3A32%2C%22print%22%3A%7B%22printer%22"
      "%3A%22lab%22%7D%7D";
  std::vector<std::string> jobs;
  for (int i = 0; i < 3; ++i) {
    const auto created = upload_raw(a->port(), sphere_ply(2), query);
    ASSERT_EQ(created.status, 201u) << created.body;
    jobs.push_back(created.json()["id"]);
    if (i == 0) {
      ASSERT_EQ(http_get(b->port(), "/api/v1/jobs/" + jobs[0]).status, 200u);
    }
  }
  auto stream = std::async(std::launch::async, [&] {
    return read_events(b->port(), "/api/v1/jobs/" + jobs[0] + "/events", {},
                       std::chrono::seconds(120));
  });
  for (const auto& id : jobs) {
    EXPECT_EQ(wait_for_state(b->port(), id, {"succeeded", "failed", "canceled"})["state"],
              "succeeded");
  }
  std::vector<std::string> streamed;
  for (const auto& event : stream.get()) {
    if (event.event == "state") streamed.push_back(event.data["state"]);
  }
  EXPECT_EQ(streamed, (std::vector<std::string>{"queued", "running", "succeeded"}));
  const auto from_b = http_get(b->port(), "/api/v1/jobs/" + jobs[0] + "/result.wrl");
  ASSERT_EQ(from_b.status, 200u);
  EXPECT_EQ(from_b.body, http_get(a->port(), "/api/v1/jobs/" + jobs[0] + "/result.wrl").body);

  // A build made at b: seen, followed to its end and downloaded at a, then printed from a.
  const auto created = post_json(b->port(), "/api/v1/builds", {{"jobs", {jobs[0], jobs[1]}}});
  ASSERT_EQ(created.status, 201u) << created.body;
  const std::string build_id = created.json()["id"];
  const auto build = wait_for_document(a->port(), "/api/v1/builds/" + build_id,
                                       {"succeeded", "failed", "canceled"});
  ASSERT_EQ(build["state"], "succeeded") << build.dump();
  EXPECT_EQ(build["report"]["parts"].size(), 2u);
  const auto listed = http_get(a->port(), "/api/v1/builds").json();
  ASSERT_FALSE(listed["builds"].empty()) << listed.dump();
  EXPECT_EQ(listed["builds"][0]["id"], build_id);
  EXPECT_EQ(http_get(a->port(), "/api/v1/builds/" + build_id + "/result.wrl").status, 200u);
  EXPECT_EQ(
      post_json(a->port(), "/api/v1/builds/" + build_id + "/print", {{"printer", "lab"}}).status,
      201u);

  // Four prints, each delivered once, whichever node drives the printer; one node drives it.
  const auto entries = [&] { return http_get(b->port(), "/api/v1/spool").json()["entries"]; };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  const auto all_done = [&] {
    const auto list = entries();
    if (list.size() < 4) return false;
    for (const auto& entry : list) {
      if (entry["state"] != "completed") return false;
    }
    return true;
  };
  while (!all_done() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(50));
  }
  const auto list = entries();
  ASSERT_EQ(list.size(), 4u) << list.dump();
  std::set<std::string> printed;
  for (const auto& entry : list) {
    EXPECT_EQ(entry["state"], "completed") << entry.dump();
    printed.insert(entry["job_id"].get<std::string>());
  }
  EXPECT_EQ(printed, (std::set<std::string>{jobs[0], jobs[1], jobs[2], build_id}));
  std::size_t prints = 0;  // each print is its .wrl (and the ticket beside it)
  for (const auto& file : fs::directory_iterator(dir_ / "hot")) {
    prints += file.path().extension() == ".wrl" ? 1 : 0;
  }
  EXPECT_EQ(prints, 4u);
  pg::Connection store(url_);
  EXPECT_EQ(store
                .exec("SELECT count(*) FROM pg_locks WHERE locktype = 'advisory' AND granted"
                      " AND classid = $1::int4::oid AND objid = $2::int4::oid",
                      {pg::kPrinterLockClass, pg::printer_lock_key("lab")})
                .int64(0, 0),
            1);
}

TEST_F(StoreApiNodesTest, ABuildsProgressReachesTheStreamsOfBothApiNodes) {
  const auto a = node("api");
  const auto b = node("api");
  const auto worker = node("worker");
  std::vector<std::string> jobs;
  for (int i = 0; i < 3; ++i) {
    const auto created =
        upload_raw(a->port(), sphere_ply(2), "?filename=ball.ply&params=%7B%22rays%22%3A16%7D");
    ASSERT_EQ(created.status, 201u) << created.body;
    jobs.push_back(created.json()["id"]);
  }
  for (const auto& id : jobs) {
    ASSERT_EQ(wait_for_state(a->port(), id, {"succeeded", "failed", "canceled"})["state"],
              "succeeded");
  }
  // The first build keeps b's one build worker busy, so the second waits queued while both
  // nodes' streams open on it; then one node plans it (b, or a by its sweep), and the other's
  // stream hears the progress only through the store.
  const json slow = {{"jobs", {jobs[0], jobs[1]}}, {"rotate", "free"}};  // seconds of search
  ASSERT_EQ(post_json(b->port(), "/api/v1/builds", slow).status, 201u);
  const auto created = post_json(b->port(), "/api/v1/builds", {{"jobs", jobs}});
  ASSERT_EQ(created.status, 201u) << created.body;
  const std::string build_id = created.json()["id"];
  const auto follow = [&](std::uint16_t port) {
    return std::async(std::launch::async, [port, &build_id] {
      return read_events(port, "/api/v1/builds/" + build_id + "/events", {},
                         std::chrono::seconds(120));
    });
  };
  auto at_a = follow(a->port());
  auto at_b = follow(b->port());
  for (auto* stream : {&at_a, &at_b}) {
    int progress = 0;
    std::vector<std::string> states;
    for (const auto& event : stream->get()) {
      if (event.event == "state") states.push_back(event.data["state"]);
      progress += event.event == "progress" ? 1 : 0;
    }
    EXPECT_EQ(states, (std::vector<std::string>{"queued", "running", "succeeded"}));
    EXPECT_GT(progress, 0) << (stream == &at_a ? "a" : "b") << " heard no progress";
  }
}

}  // namespace
}  // namespace countershade::testing
