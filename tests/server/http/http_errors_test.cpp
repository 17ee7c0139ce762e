// Every error status of the API over real HTTP, auth on and off, the 413 answered from the
// headers, 503 with Retry-After, cancel of queued and running jobs, and the router/OpenAPI match.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "server/http/router.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

class HttpErrors : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("errors"); }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  void start(server::ServerConfig config, std::unique_ptr<server::JobEngine> engine = nullptr) {
    server_ = std::make_unique<TestServer>(std::move(config), std::move(engine));
  }
  std::uint16_t port() const { return server_->port(); }

  std::filesystem::path dir_;
  std::unique_ptr<TestServer> server_;
};

std::string error_code(const HttpResponse& response) {
  return response.json().at("error").at("code").get<std::string>();
}

TEST_F(HttpErrors, BadParamsNameTheField) {
  start(test_config(dir_));
  const auto mesh = sphere_ply(1);
  auto response = upload_raw(port(), mesh, "?params=%7B%22rays%22%3A3%7D");  // {"rays":3}
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(response.json()["error"]["field"], "rays");
  response = upload_raw(port(), mesh, "",
                        {{"X-Countershade-Params", R"({"lighting": {"spread_deg": 500}})"}});
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(response.json()["error"]["field"], "lighting.spread_deg");
  response = upload_raw(port(), mesh, "?params=not-json");
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(response.json()["error"]["field"], "params");
  const std::string boundary = "B0undary";
  response = http_request(
      port(),
      {"POST",
       "/api/v1/jobs",
       {{"Content-Type", "multipart/form-data; boundary=" + boundary}},
       multipart_body(boundary, {{"params", "", R"({"bogus": 1})"}, {"file", "s.ply", mesh}})});
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(response.json()["error"]["field"], "bogus");
  EXPECT_EQ(http_get(port(), "/api/v1/jobs?state=done").status, 400u);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs?limit=0").status, 400u);
}

TEST_F(HttpErrors, NotFoundConflictAndMethod) {
  start(test_config(dir_));
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/0123456789abcdef0123456789abcdef").status, 404u);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs/..%2F..%2Fetc").status, 404u);
  EXPECT_EQ(http_get(port(), "/nothing").status, 404u);
  EXPECT_EQ(http_request(port(), {"PUT", "/api/v1/jobs", {}, ""}).status, 405u);
  const auto created =
      upload_raw(port(), sphere_ply(1), "?filename=s.ply&params=%7B%22rays%22%3A16%7D");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  // Not succeeded yet or already: downloading before success is 409.
  const auto early = http_get(port(), "/api/v1/jobs/" + id + "/result.wrl");
  EXPECT_TRUE(early.status == 409u || early.status == 200u);
  wait_for_state(port(), id, {"succeeded", "failed"});
  // Finished: DELETE removes it, and from then on it is gone, not unknown.
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""}).status, 204u);
  const auto gone = http_get(port(), "/api/v1/jobs/" + id);
  EXPECT_EQ(gone.status, 410u);
  EXPECT_EQ(error_code(gone), "gone");
  // A failed job has no results: 409.
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n10 0 x\n0 10 0\n3 0 1 2\n";
  const auto failing = upload_raw(port(), ply, "?filename=bad.ply&params=%7B%22rays%22%3A16%7D");
  ASSERT_EQ(failing.status, 201u) << failing.body;
  const auto failed_id = failing.json()["id"].get<std::string>();
  ASSERT_EQ(wait_for_state(port(), failed_id, {"succeeded", "failed"})["state"], "failed");
  const auto conflict = http_get(port(), "/api/v1/jobs/" + failed_id + "/result.wrl");
  EXPECT_EQ(conflict.status, 409u);
  EXPECT_EQ(error_code(conflict), "wrong_state");
}

TEST_F(HttpErrors, UnsupportedAndUnreadable) {
  start(test_config(dir_));
  auto response =
      http_request(port(), {"POST", "/api/v1/jobs", {{"Content-Type", "text/plain"}}, "x"});
  EXPECT_EQ(response.status, 415u);
  response = upload_raw(port(), "just some text, no mesh", "?filename=notes.txt");
  EXPECT_EQ(response.status, 415u);
  EXPECT_EQ(error_code(response), "unsupported_format");
  response = upload_raw(port(), "ply\nformat ascii 1.0\nelement vertex 3\nproperty garbage\n",
                        "?filename=broken.ply");
  EXPECT_EQ(response.status, 422u) << response.body;
  EXPECT_EQ(error_code(response), "unreadable_mesh");
  response = upload_raw(port(), sphere_ply(1), "?sha256=" + std::string(64, 'a'));
  EXPECT_EQ(response.status, 422u);
  EXPECT_EQ(error_code(response), "checksum_mismatch");
}

TEST_F(HttpErrors, TooLargeIsAnsweredFromTheHeaders) {
  auto config = test_config(dir_);
  config.upload_limit_bytes = 1000;
  start(config);
  // Only the header is sent: the answer must come without any body byte.
  const auto answer = raw_exchange(port(),
                                   "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\n"
                                   "Content-Type: application/octet-stream\r\n"
                                   "Content-Length: 2000000000\r\n\r\n");
  ASSERT_TRUE(answer);
  EXPECT_EQ(answer->status, 413u);
  // With Expect: 100-continue (what curl sends), same answer and no 100.
  const auto expect = raw_exchange(port(),
                                   "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\n"
                                   "Content-Type: application/octet-stream\r\n"
                                   "Expect: 100-continue\r\nContent-Length: 5000\r\n\r\n");
  ASSERT_TRUE(expect);
  EXPECT_EQ(expect->status, 413u);
  // A chunked body over the limit is cut off at the limit.
  const auto chunked = raw_exchange(
      port(),
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/octet-stream\r\n"
      "Transfer-Encoding: chunked\r\n\r\n7d0\r\n" +
          std::string(2000, 'x') + "\r\n0\r\n\r\n");
  ASSERT_TRUE(chunked);
  EXPECT_EQ(chunked->status, 413u);
}

TEST_F(HttpErrors, AuthRequiredWhenTokensAreConfigured) {
  auto config = test_config(dir_);
  const std::string token = "test-token-0123456789";
  config.tokens = {token};
  start(config);
  EXPECT_EQ(http_get(port(), "/healthz").status, 200u);
  EXPECT_EQ(http_get(port(), "/api/v1/openapi.yaml").status, 200u);
  const auto denied = http_get(port(), "/api/v1/jobs");
  EXPECT_EQ(denied.status, 401u);
  EXPECT_FALSE(denied.header("www-authenticate").empty());
  EXPECT_EQ(
      http_get(port(), "/api/v1/jobs", {{"Authorization", "Bearer wrong-token-0000000"}}).status,
      401u);
  EXPECT_EQ(http_get(port(), "/metrics").status, 401u);
  EXPECT_EQ(upload_raw(port(), sphere_ply(1), "").status, 401u);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs", {{"Authorization", "Bearer " + token}}).status, 200u);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs", {{"X-Api-Key", token}}).status, 200u);
  const auto created =
      upload_raw(port(), sphere_ply(1), "?params=%7B%22rays%22%3A16%7D", {{"X-Api-Key", token}});
  EXPECT_EQ(created.status, 201u);
}

TEST_F(HttpErrors, AuthOffOnLoopbackWithoutTokens) {
  start(test_config(dir_));
  EXPECT_EQ(http_get(port(), "/api/v1/jobs").status, 200u);
  EXPECT_EQ(http_get(port(), "/metrics").status, 200u);
}

TEST_F(HttpErrors, FullQueueAnswers503WithRetryAfter) {
  auto config = test_config(dir_);
  config.queue_capacity = 1;
  start(config, std::make_unique<HoldingEngine>());
  const auto mesh = sphere_ply(1);
  const auto first = upload_raw(port(), mesh, "");
  ASSERT_EQ(first.status, 201u);
  const auto first_id = first.json()["id"].get<std::string>();
  wait_for_state(port(), first_id, {"running"});
  const auto second = upload_raw(port(), mesh, "");
  ASSERT_EQ(second.status, 201u);  // queued behind the running one
  EXPECT_EQ(second.json()["queue_position"], 0);
  const auto third = upload_raw(port(), mesh, "");
  EXPECT_EQ(third.status, 503u);
  EXPECT_EQ(third.header("retry-after"), "7");
  EXPECT_EQ(error_code(third), "queue_full");
  // Cancel the queued job at once, then the running one within a second.
  const auto second_id = second.json()["id"].get<std::string>();
  const auto canceled = http_request(port(), {"DELETE", "/api/v1/jobs/" + second_id, {}, ""});
  EXPECT_EQ(canceled.status, 200u);
  EXPECT_EQ(canceled.json()["state"], "canceled");
  const auto t0 = std::chrono::steady_clock::now();
  const auto stopping = http_request(port(), {"DELETE", "/api/v1/jobs/" + first_id, {}, ""});
  EXPECT_EQ(stopping.status, 202u);
  EXPECT_TRUE(stopping.json()["cancel_requested"].get<bool>());
  const auto job = wait_for_state(port(), first_id, {"canceled", "failed", "succeeded"});
  EXPECT_EQ(job["state"], "canceled");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
}

std::set<std::string> openapi_routes() {
  std::ifstream in(COUNTERSHADE_OPENAPI_FILE);
  std::stringstream text;
  text << in.rdbuf();
  std::set<std::string> found;
  std::string path;
  const std::regex path_line("^  (/[^:]*):\\s*$");
  const std::regex method_line("^    (get|post|put|delete|patch):\\s*$");
  std::string line;
  bool in_paths = false;
  while (std::getline(text, line)) {
    if (line == "paths:")
      in_paths = true;
    else if (!line.empty() && line[0] != ' ')
      in_paths = false;
    if (!in_paths) continue;
    std::smatch match;
    if (std::regex_match(line, match, path_line))
      path = match[1];
    else if (std::regex_match(line, match, method_line)) {
      std::string method = match[1];
      for (auto& c : method) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      found.insert(method + " " + path);
    }
  }
  return found;
}

TEST(OpenApi, EveryRouteIsDocumentedAndTheReverse) {
  std::set<std::string> served;
  for (const auto& route : server::routes()) {
    served.insert(std::string(boost::beast::http::to_string(route.method)) + " " +
                  std::string(route.pattern));
  }
  const auto documented = openapi_routes();
  EXPECT_FALSE(documented.empty());
  for (const auto& route : served)
    EXPECT_TRUE(documented.contains(route)) << "undocumented: " << route;
  for (const auto& route : documented)
    EXPECT_TRUE(served.contains(route)) << "not served: " << route;
}

TEST_F(HttpErrors, ServesItsOpenApiDocument) {
  start(test_config(dir_));
  const auto response = http_get(port(), "/api/v1/openapi.yaml");
  ASSERT_EQ(response.status, 200u);
  EXPECT_NE(response.body.find("openapi: 3.1.0"), std::string::npos);
  EXPECT_NE(response.body.find("/api/v1/jobs/{id}/events"), std::string::npos);
}

}  // namespace
}  // namespace countershade::testing
