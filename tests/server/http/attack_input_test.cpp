// Hostile uploads over real HTTP, each with the answer expected: path traversal in file names
// (stored names sanitised, nothing written outside the data dir), declared vertex counts of
// 2^31 (a quick 422, no allocation), deeply nested or huge params JSON (400 naming params),
// and invalid UTF-8 in names, params and mesh files (sanitised or 400, and every JSON answer
// and job document stays valid UTF-8).
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <fstream>
#include <regex>

#include "server/utf8.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

/// The running test's data dir, as an answer could spell it: none may (its layout is the
/// server's business, and means nothing to a client).
std::vector<std::string>& server_paths() {
  static std::vector<std::string> paths;
  return paths;
}

void expect_no_server_path(const std::string& text) {
  for (const auto& path : server_paths()) {
    EXPECT_EQ(text.find(path), std::string::npos) << "a server path in an answer: " << text;
  }
}

class InputAttacks : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = make_temp_dir("attack-input");
    auto config = test_config(root_ / "data");
    config.queue_capacity = 64;
    server_ = std::make_unique<TestServer>(config);
    server_paths() = {root_.string(), std::filesystem::canonical(root_).string()};
  }
  void TearDown() override {
    // Every job's document and events, failed ones included, as any client may read them.
    const auto list = http_get(port(), "/api/v1/jobs?limit=200");
    expect_no_server_path(list.body);
    for (const auto& job : list.json()["jobs"]) {
      const auto id = job["id"].get<std::string>();
      if (job["state"] == "queued" || job["state"] == "running") continue;
      expect_no_server_path(http_get(port(), "/api/v1/jobs/" + id).body);
      for (const auto& event : read_events(port(), "/api/v1/jobs/" + id + "/events", {}, 10s)) {
        expect_no_server_path(event.data.dump());
      }
    }
    server_paths().clear();
    server_.reset();
    std::filesystem::remove_all(root_);
  }
  std::uint16_t port() const { return server_->port(); }
  std::filesystem::path data_dir() const { return root_ / "data"; }

  std::filesystem::path root_;
  std::unique_ptr<TestServer> server_;
};

const std::string kFewRays = "params=%7B%22rays%22%3A16%7D";  // {"rays":16}

std::string percent_encode(std::string_view text) {
  static constexpr char digits[] = "0123456789ABCDEF";
  std::string out;
  for (const unsigned char c : text) {
    if (std::isalnum(c) || c == '.' || c == '-' || c == '_') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += digits[c >> 4];
      out += digits[c & 15];
    }
  }
  return out;
}

/// The body parses as JSON, which nlohmann only does for valid UTF-8, and names no server path.
nlohmann::json valid_json(const HttpResponse& response) {
  EXPECT_TRUE(server::is_valid_utf8(response.body)) << response.body;
  expect_no_server_path(response.body);
  try {
    return response.json();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not JSON: " << e.what() << ": " << response.body;
    return {};
  }
}

std::string error_code(const HttpResponse& response) {
  return valid_json(response).at("error").at("code").get<std::string>();
}

HttpResponse upload_multipart(std::uint16_t port, const std::string& filename,
                              const std::string& mesh, const std::string& params = "") {
  const std::string boundary = "attack-boundary-42";
  std::vector<std::tuple<std::string, std::string, std::string>> parts;
  if (!params.empty()) parts.emplace_back("params", "", params);
  parts.emplace_back("file", filename, mesh);
  return http_request(port, {"POST",
                             "/api/v1/jobs",
                             {{"Content-Type", "multipart/form-data; boundary=" + boundary}},
                             multipart_body(boundary, parts)});
}

TEST_F(InputAttacks, TraversalInFileNamesIsSanitisedAndNothingLeavesTheDataDir) {
  const auto mesh = sphere_ply(1);
  // (name sent, name the job must show)
  const std::vector<std::pair<std::string, std::string>> names = {
      {"../../escape.ply", "escape.ply"},
      {"../../../../../../tmp/escape.ply", "escape.ply"},
      {"/etc/cron.d/escape.ply", "escape.ply"},
      {"..\\..\\escape.ply", "escape.ply"},
      {"C:\\Windows\\System32\\escape.ply", "escape.ply"},
      {"C:escape.ply", "C_escape.ply"},
      {std::string("escape.ply\0.txt", 15), "escape.ply_.txt"},
      {"..", "upload"},
      {"...", "upload"},
      {".hidden.ply", "hidden.ply"},
      {"a/../../b.ply", "b.ply"},
  };
  std::set<std::string> ids;
  for (const auto& [sent, expected] : names) {
    SCOPED_TRACE(sent);
    // In the query, in a raw upload's Content-Disposition, and as a multipart file name.
    std::vector<HttpResponse> answers;
    answers.push_back(
        upload_raw(port(), mesh, "?" + kFewRays + "&filename=" + percent_encode(sent)));
    if (sent.find('\0') == std::string::npos) {  // a NUL cannot travel in an HTTP header
      answers.push_back(
          upload_raw(port(), mesh, "?" + kFewRays,
                     {{"Content-Disposition", "attachment; filename=\"" + sent + "\""}}));
    }
    answers.push_back(upload_multipart(port(), sent, mesh, R"({"rays": 16})"));
    for (const auto& answer : answers) {
      ASSERT_EQ(answer.status, 201u) << answer.body;
      const auto job = valid_json(answer);
      EXPECT_EQ(job["filename"], expected);
      ids.insert(job["id"].get<std::string>());
    }
  }
  // Every job ends first: a running job writes and renames files in its folder (results,
  // previews, their temporary names), which a walk of the tree must not race with.
  for (const auto& id : ids) {
    EXPECT_EQ(wait_for_state(port(), id, {"succeeded", "failed"})["state"], "succeeded") << id;
  }
  // Only the data dir under the root, and in it only the store, uploads/ and jobs/<id>/.
  for (const auto& entry : std::filesystem::directory_iterator(root_)) {
    EXPECT_EQ(entry.path().filename(), "data") << "written outside the data dir: " << entry.path();
  }
  EXPECT_FALSE(std::filesystem::exists("/tmp/escape.ply"));
  // Top level: the store (and its lock), uploads/, jobs/ and builds/ (empty: no build was asked
  // for); below jobs/ only id-named dirs.
  // On a shared (PostgreSQL) store uploads arrive in uploads/<host>/<pid>/.
  std::array<char, 256> host{};
  ::gethostname(host.data(), host.size() - 1);
  const std::regex allowed(
      R"(countershade\.db.*|uploads(/)" +
      std::regex_replace(host.data(), std::regex(R"([.\-])"), R"(\$&)") +
      R"((/[0-9]+)?)?(/[0-9a-f]{32}\.part)?|jobs|jobs/[0-9a-f]{32}(/.*)?|builds)");
  for (const auto& entry : std::filesystem::recursive_directory_iterator(data_dir())) {
    const auto relative = std::filesystem::relative(entry.path(), data_dir()).string();
    if (relative.rfind("spool", 0) == 0) continue;  // the printer spooler's own files
    EXPECT_TRUE(std::regex_match(relative, allowed)) << "unexpected file " << relative;
    EXPECT_NE(entry.path().filename(), "escape.ply") << "a client's name reached the disk";
  }
  for (const auto& id : ids) {
    EXPECT_TRUE(std::filesystem::exists(data_dir() / "jobs" / id / "input.ply")) << id;
  }
}

TEST_F(InputAttacks, DeclaredCountsOf2To31AreAQuick422WithoutAllocating) {
  const std::string ply_vertices =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\n"
      "property float x\nproperty float y\nproperty float z\n"
      "element face 0\nproperty list uchar int vertex_indices\nend_header\n" +
      std::string(36, '\0');
  const std::string ply_faces =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\n"
      "element face 2147483648\nproperty list uchar int vertex_indices\nend_header\n" +
      std::string(36 + 13, '\0');
  const std::string ply_ascii =
      "ply\nformat ascii 1.0\nelement vertex 2147483648\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n0 0 1\n0 1 0\n";
  const std::string ply_no_properties =
      "ply\nformat ascii 1.0\nelement vertex 2147483648\nend_header\n";
  const std::string off_vertices = "OFF\n2147483648 1 0\n0 0 0\n0 0 1\n0 1 0\n3 0 1 2\n";
  const std::string off_faces = "OFF\n3 2147483648 0\n0 0 0\n0 0 1\n0 1 0\n3 0 1 2\n";
  const std::string off_both = "OFF 2147483648 2147483648 0\n";
  const auto peak_kib = [] {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
    }
    return 0L;
  };
  const long peak_before = peak_kib();
  for (const auto& [name, bytes] :
       std::vector<std::pair<std::string, std::string>>{{"vertices.ply", ply_vertices},
                                                        {"faces.ply", ply_faces},
                                                        {"ascii.ply", ply_ascii},
                                                        {"bare.ply", ply_no_properties},
                                                        {"vertices.off", off_vertices},
                                                        {"faces.off", off_faces},
                                                        {"both.off", off_both}}) {
    SCOPED_TRACE(name);
    const auto t0 = Clock::now();
    const auto response = upload_raw(port(), bytes, "?filename=" + name);
    EXPECT_LT(Clock::now() - t0, 2s);
    EXPECT_EQ(response.status, 422u) << response.body;
    EXPECT_EQ(error_code(response), "unreadable_mesh");
    EXPECT_EQ(valid_json(response)["error"]["field"], "file");
  }
  // 2^31 vertices of 12 bytes would be 24 GiB; the server's peak grew by far less than 1.
  EXPECT_LT(peak_kib() - peak_before, 256 * 1024);
  EXPECT_EQ(http_get(port(), "/api/v1/jobs").json()["jobs"].size(), 0u);
}

TEST_F(InputAttacks, ElementsWithoutPropertiesCannotKeepAWorkerBusy) {
  // A huge count of zero-byte elements passes every size check: the reader must not spend
  // a loop turn on each, or the job would hold its worker for years.
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement nothing 18446744073709551615\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n0 0 0\n10 0 0\n0 10 0\n3 0 1 2\n";
  const auto response = upload_raw(port(), ply, "?filename=empty-elements.ply&" + kFewRays);
  if (response.status == 422u) return;  // refused from the header: as good
  ASSERT_EQ(response.status, 201u) << response.body;
  const auto id = response.json()["id"].get<std::string>();
  const auto job = wait_for_state(port(), id, {"succeeded", "failed"}, 30s);
  EXPECT_TRUE(job["state"] == "succeeded" || job["state"] == "failed") << job.dump();
}

TEST_F(InputAttacks, MeshErrorsNameTheUploadedFileAndDegenerateMeshesAreBadInput) {
  // Refused from the header, at the upload.
  auto response = upload_raw(port(), "ply\nformat ascii 1.0\nelement vertex 3\nproperty\n",
                             "?filename=laurana.ply");
  ASSERT_EQ(response.status, 422u) << response.body;
  EXPECT_EQ(error_code(response), "unreadable_mesh");
  const auto upload_message = valid_json(response)["error"]["message"].get<std::string>();
  EXPECT_EQ(upload_message.rfind("laurana.ply", 0), 0u) << upload_message;

  // Failed while running: a word where the header promises a number.
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  response = upload_raw(port(), header + "0 0 0\n10 0 x\n0 10 0\n3 0 1 2\n",
                        "?filename=laurana.ply&" + kFewRays);
  ASSERT_EQ(response.status, 201u) << response.body;
  auto job = wait_for_state(port(), valid_json(response)["id"].get<std::string>(),
                            {"succeeded", "failed"});
  ASSERT_EQ(job["state"], "failed") << job.dump();
  EXPECT_EQ(job["error"]["code"], "unreadable_mesh");
  const auto run_message = job["error"]["message"].get<std::string>();
  EXPECT_EQ(run_message.rfind("laurana.ply", 0), 0u) << run_message;

  // Every face of zero area: bad input with its own code, not our bug.
  response = upload_raw(port(), header + "0 0 0\n10 0 0\n20 0 0\n3 0 1 2\n",
                        "?filename=flat.ply&" + kFewRays);
  ASSERT_EQ(response.status, 201u) << response.body;
  job = wait_for_state(port(), valid_json(response)["id"].get<std::string>(),
                       {"succeeded", "failed"});
  ASSERT_EQ(job["state"], "failed") << job.dump();
  EXPECT_EQ(job["error"]["code"], "invalid_mesh") << job.dump();
  EXPECT_NE(job["error"]["message"].get<std::string>().find("zero area"), std::string::npos);
}

std::string nested(std::size_t depth) {
  return "{\"lighting\": " + std::string(depth, '[') + std::string(depth, ']') + "}";
}

TEST_F(InputAttacks, DeeplyNestedParamsAre400NamingParams) {
  const auto mesh = sphere_ply(1);
  const auto expect_params_error = [](const HttpResponse& response) {
    EXPECT_EQ(response.status, 400u) << response.body.substr(0, 300);
    EXPECT_EQ(error_code(response), "bad_params");
    EXPECT_EQ(valid_json(response)["error"]["field"], "params");
  };
  // In the query (bounded by the header limit: 4000 levels fit 16 KiB).
  auto response = upload_raw(port(), mesh, "?params=" + percent_encode(nested(2000)));
  expect_params_error(response);
  EXPECT_NE(response.json()["error"]["message"].get<std::string>().find("deeper than 32"),
            std::string::npos);
  // In a multipart part: 30000 levels fit its 64 KiB limit.
  expect_params_error(upload_multipart(port(), "s.ply", mesh, nested(30000)));
  // 100000 unbalanced '[' are over that limit: still 400 naming params, no parse at all.
  expect_params_error(upload_multipart(port(), "s.ply", mesh, std::string(100000, '[')));
  // Just past the limit (the innermost '[' at depth 33, the object being depth 0) and just
  // within it.
  expect_params_error(upload_raw(port(), mesh, "?params=" + percent_encode(nested(33))));
  response = upload_raw(port(), mesh, "?params=" + percent_encode(nested(32)));
  EXPECT_EQ(response.status, 400u);  // within the depth limit: refused by the schema instead
  EXPECT_EQ(valid_json(response)["error"]["field"], "lighting");
  EXPECT_EQ(http_get(port(), "/healthz").status, 200u);
}

TEST_F(InputAttacks, HugeParamsAreRefusedByTheirSize) {
  const auto mesh = sphere_ply(1);
  // A megabyte of valid JSON in the multipart params part.
  std::string big = "{\"comment\": \"" + std::string(1 << 20, 'x') + "\"}";
  auto response = upload_multipart(port(), "s.ply", mesh, big);
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(valid_json(response)["error"]["field"], "params");
  // In a header: over the header limit.
  response = upload_raw(port(), mesh, "", {{"X-Countershade-Params", big.substr(0, 32 * 1024)}});
  EXPECT_EQ(response.status, 431u);
}

TEST_F(InputAttacks, InvalidUtf8InNamesAndParamsNeverBreaksTheJson) {
  const auto mesh = sphere_ply(1);
  const std::string bad = "\xff\xfe\xc0\xaf\xed\xa0\x80";  // no valid sequence among them
  // File names: sanitised to ASCII, wherever they come from.
  auto response =
      upload_raw(port(), mesh, "?" + kFewRays + "&filename=" + percent_encode(bad + ".ply"));
  ASSERT_EQ(response.status, 201u) << response.body;
  EXPECT_EQ(valid_json(response)["filename"], "_______.ply");
  response = upload_multipart(port(), "scan-" + bad + ".ply", mesh, R"({"rays": 16})");
  ASSERT_EQ(response.status, 201u);
  EXPECT_EQ(valid_json(response)["filename"], "scan-_______.ply");
  // Params strings: not JSON (nlohmann refuses ill-formed UTF-8), 400 naming params.
  response = upload_raw(port(), mesh,
                        "?params=" + percent_encode("{\"lighting\": {\"mode\": \"" + bad + "\"}}"));
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(valid_json(response)["error"]["field"], "params");
  response = upload_multipart(port(), "s.ply", mesh, "{\"" + bad + "\": 1}");
  EXPECT_EQ(response.status, 400u);
  valid_json(response);
  // A form field name and a job id in the path, echoed in the error.
  const std::string boundary = "b-utf8";
  response =
      http_request(port(), {"POST",
                            "/api/v1/jobs",
                            {{"Content-Type", "multipart/form-data; boundary=" + boundary}},
                            multipart_body(boundary, {{bad, "", "x"}, {"file", "s.ply", mesh}})});
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(error_code(response), "unknown_field");
  response = http_get(port(), "/api/v1/jobs/" + percent_encode(bad));
  EXPECT_EQ(response.status, 404u);
  valid_json(response);
  // A mesh whose header quotes invalid bytes: the 422 message stays valid.
  response = upload_raw(port(), "ply\nformat ascii 1.0\nelement vertex 3\nproperty " + bad + "\n",
                        "?filename=broken.ply");
  EXPECT_EQ(response.status, 422u);
  EXPECT_EQ(error_code(response), "unreadable_mesh");
  // A mesh that fails while running, with invalid bytes where a number should be: the job
  // document, the list and the event stream stay valid JSON.
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n10 0 " +
      bad + "\n0 10 0\n3 0 1 2\n";
  response = upload_raw(port(), ply, "?filename=bad-number.ply&" + kFewRays);
  if (response.status == 201u) {
    const auto id = response.json()["id"].get<std::string>();
    const auto job = wait_for_state(port(), id, {"succeeded", "failed"});
    EXPECT_EQ(job["state"], "failed");
    valid_json(http_get(port(), "/api/v1/jobs/" + id));
    valid_json(http_get(port(), "/api/v1/jobs"));
    const auto events = read_events(port(), "/api/v1/jobs/" + id + "/events", {}, 10s);
    ASSERT_FALSE(events.empty());
    EXPECT_EQ(events.back().data["state"], "failed");
  } else {
    EXPECT_EQ(response.status, 422u);
    valid_json(response);
  }
  EXPECT_EQ(http_get(port(), "/healthz").status, 200u);
}

TEST(Utf8, ValidTextIsKeptAndEveryIllFormedSequenceReplaced) {
  using server::is_valid_utf8;
  using server::valid_utf8;
  EXPECT_TRUE(is_valid_utf8("plain ascii"));
  EXPECT_TRUE(is_valid_utf8("B\xc3\xbcste \xe2\x82\xac \xf0\x9f\x97\xbf"));  // Büste € 🗿
  EXPECT_EQ(valid_utf8("B\xc3\xbcste"), "B\xc3\xbcste");
  const std::string fffd = "\xef\xbf\xbd";
  EXPECT_EQ(valid_utf8("a\xff"
                       "b"),
            "a" + fffd + "b");
  EXPECT_EQ(valid_utf8("\xc0\xaf"), fffd + fffd);                        // overlong '/'
  EXPECT_EQ(valid_utf8("\xed\xa0\x80"), fffd + fffd + fffd);             // a UTF-16 surrogate
  EXPECT_EQ(valid_utf8("\xf4\x90\x80\x80"), fffd + fffd + fffd + fffd);  // past U+10FFFF
  EXPECT_EQ(valid_utf8("end\xe2\x82"), "end" + fffd + fffd);             // truncated at the end
  for (const auto& text :
       {std::string("\xff"), std::string("\xe2\x28\xa1"), std::string("x\xf0\x9f\x97")}) {
    EXPECT_FALSE(is_valid_utf8(text));
    EXPECT_TRUE(is_valid_utf8(valid_utf8(text)));
    EXPECT_NO_THROW((void)nlohmann::json(valid_utf8(text)).dump());
  }
}

}  // namespace
}  // namespace countershade::testing
