// Hostile ZIP uploads over real HTTP (issue 13), each built here as bytes: path traversal,
// absolute paths (also C:\ and backslashes), a symlink entry, a folder with data, an encrypted
// entry, too many entries, too many bytes unpacked, a zip bomb's ratio, a declared size the data
// contradicts, a ZIP that is not one, and ZIPs without a mesh or with two. Each answer has its
// status, code and field, its message names the entry, and none leaves a job, an upload or a
// file anywhere (in the data dir or beside it).
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <random>

#include "support/test_server.h"
#include "support/zip_bytes.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;

struct Attack {
  std::string what;
  std::string zip;
  unsigned status;
  std::string code;
  std::string named;  // the message must quote it
};

std::string incompressible(std::size_t bytes) {
  std::mt19937 random(7);
  std::string out(bytes, '\0');
  for (auto& c : out) c = static_cast<char>(random() & 0xff);
  return out;
}

class ZipAttacks : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = make_temp_dir("zip-attacks");
    auto config = test_config(root_ / "data");
    config.zip_entry_limit = 20;
    config.zip_unpacked_limit_bytes = 4 << 20;
    config.zip_ratio_limit = 200;
    server_ = std::make_unique<TestServer>(config);
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(root_);
  }

  /// Nothing but the server's own folders and database anywhere under root_.
  void expect_nothing_left(const std::string& what) {
    EXPECT_EQ(http_get(server_->port(), "/api/v1/jobs").json()["jobs"].size(), 0u) << what;
    EXPECT_EQ(files_under(root_ / "data" / "uploads"), 0u) << what;
    EXPECT_EQ(files_under(root_ / "data" / "jobs"), 0u) << what;
    EXPECT_TRUE(fs::is_empty(root_ / "data" / "jobs")) << what << ": a job folder is left";
    for (const auto& entry : fs::directory_iterator(root_)) {
      EXPECT_EQ(entry.path().filename(), "data") << what << ": " << entry.path() << " written";
    }
  }

  fs::path root_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(ZipAttacks, EveryAttackIsRefusedBeforeAnythingStays) {
  const std::string mesh = sphere_ply(1);
  const ZipMember ply{"scan.ply", mesh};
  std::vector<Attack> attacks;
  attacks.push_back({"traversal", zip_bytes({ply, {"../escape.txt", "x"}}), 400,
                     "zip_path_traversal", "../escape.txt"});
  attacks.push_back({"traversal inside", zip_bytes({ply, {"a/../../escape.txt", "x"}}), 400,
                     "zip_path_traversal", "a/../../escape.txt"});
  attacks.push_back({"absolute", zip_bytes({ply, {"/tmp/escape.txt", "x"}}), 400,
                     "zip_absolute_path", "/tmp/escape.txt"});
  attacks.push_back({"drive letter", zip_bytes({ply, {"C:/escape.txt", "x"}}), 400,
                     "zip_absolute_path", "C:/escape.txt"});
  attacks.push_back({"backslashes", zip_bytes({ply, {"C:\\Windows\\escape.txt", "x"}}), 400,
                     "zip_bad_name", "C:\\Windows\\escape.txt"});
  attacks.push_back({"dot-dot with backslashes", zip_bytes({ply, {"..\\escape.txt", "x"}}), 400,
                     "zip_bad_name", "..\\escape.txt"});
  attacks.push_back({"symlink",
                     zip_bytes({ply, {"link.png", "/etc/passwd", false, S_IFLNK | 0777}}), 400,
                     "zip_symlink", "link.png"});
  attacks.push_back({"device", zip_bytes({ply, {"dev.png", "", false, S_IFCHR | 0666}}), 400,
                     "zip_special_file", "dev.png"});
  // libzip writes no name twice: the second is renamed in the bytes.
  std::string twice = zip_bytes({ply, {"a.png", "x"}, {"b.png", "y"}});
  rename_in_bytes(twice, "b.png", "a.png");
  attacks.push_back({"duplicate", twice, 400, "zip_duplicate_name", "two entries"});
  attacks.push_back({"file and folder", zip_bytes({ply, {"t", "x"}, {"t/a.png", "y"}}), 400,
                     "zip_duplicate_name", "t"});
  std::string encrypted = zip_bytes({{"scan.ply", mesh, false}});
  set_encrypted_flag(encrypted);
  attacks.push_back({"encrypted", encrypted, 422, "zip_encrypted", "scan.ply"});
  std::vector<ZipMember> many{ply};
  for (int i = 0; i < 20; ++i) many.push_back({"t" + std::to_string(i) + ".png", "x"});
  attacks.push_back({"entries", zip_bytes(many), 422, "zip_too_many_entries", "zip_entry_limit"});
  attacks.push_back({"unpacked size", zip_bytes({ply, {"big.png", incompressible(5 << 20), false}}),
                     413, "zip_too_large", "big.png"});
  attacks.push_back({"bomb", zip_bytes({ply, {"bomb.png", std::string(3 << 20, '\0')}}), 422,
                     "zip_ratio", "bomb.png"});
  // Declares 100 bytes, inflates to 1 MiB: unpacking stops at byte 101.
  std::string lying = zip_bytes({{"z.png", std::string(1 << 20, 'z')}, ply});
  set_declared_size(lying, 100);  // of the first entry
  attacks.push_back({"lying size", lying, 400, "zip_size_mismatch", "z.png"});
  attacks.push_back(
      {"not a zip", std::string("PK\3\4") + std::string(200, 'x'), 400, "zip_malformed", ""});
  attacks.push_back(
      {"no mesh", zip_bytes({{"notes.txt", "x"}, {"tex.png", "y"}}), 422, "no_mesh", "notes.txt"});
  attacks.push_back({"two meshes", zip_bytes({ply, {"other/scan.obj", "v 0 0 0\n"}}), 422,
                     "several_meshes", "other/scan.obj"});

  for (const auto& attack : attacks) {
    SCOPED_TRACE(attack.what);
    const auto response = upload_raw(server_->port(), attack.zip,
                                     "?filename=attack.zip&params=%7B%22rays%22%3A16%7D");
    EXPECT_EQ(response.status, attack.status) << response.body;
    const auto error = response.json().at("error");
    EXPECT_EQ(error.at("code"), attack.code) << response.body;
    EXPECT_TRUE(error.contains("field") && !error["field"].is_null()) << response.body;
    const std::string message = error.at("message");
    EXPECT_NE(message.find(attack.named), std::string::npos) << message;
    EXPECT_EQ(message.find(root_.string()), std::string::npos) << "a server path: " << message;
    expect_nothing_left(attack.what);
  }
  EXPECT_FALSE(fs::exists(root_ / "escape.txt"));
  EXPECT_FALSE(fs::exists(root_ / "data" / "escape.txt"));
  EXPECT_FALSE(fs::exists("/tmp/escape.txt"));
}

TEST_F(ZipAttacks, TheSameZipAsAFilePartAndWithMainNamingTheMesh) {
  const std::string mesh = sphere_ply(1);
  const auto two = zip_bytes({{"a/scan.ply", mesh}, {"b/other.ply", sphere_ply(2)}});
  const std::string boundary = "zip-boundary-1";
  const auto post = [&](std::vector<std::tuple<std::string, std::string, std::string>> parts) {
    return http_request(server_->port(),
                        {"POST",
                         "/api/v1/jobs",
                         {{"Content-Type", "multipart/form-data; boundary=" + boundary}},
                         multipart_body(boundary, parts)});
  };
  // A file part named .zip is a ZIP too: checked the same way.
  auto response = post({{"file", "scan.zip", two}});
  EXPECT_EQ(response.status, 422u);
  EXPECT_EQ(response.json()["error"]["code"], "several_meshes");
  expect_nothing_left("two meshes in a part");
  response = post(
      {{"params", "", R"({"rays": 16})"}, {"main", "", "b/other.ply"}, {"file", "scan.zip", two}});
  ASSERT_EQ(response.status, 201u) << response.body;
  const auto job = wait_for_state(server_->port(), response.json()["id"], {"succeeded", "failed"});
  EXPECT_EQ(job["state"], "succeeded") << job.dump();
  EXPECT_EQ(job["vertex_count"], 162);  // the second mesh's (the first has 42)
  EXPECT_EQ(job["filename"], "scan.zip");
  // Unpacked as the ZIP holds it, in the job's input folder only.
  const auto input = root_ / "data" / "jobs" / job["id"].get<std::string>() / "input";
  EXPECT_TRUE(fs::is_regular_file(input / "a" / "scan.ply"));
  EXPECT_TRUE(fs::is_regular_file(input / "b" / "other.ply"));
  EXPECT_EQ(files_under(root_ / "data" / "uploads"), 0u) << "the ZIP itself is not kept";
}

}  // namespace
}  // namespace countershade::testing
