// Textured scans through the service over real HTTP (issue 13): a GLB alone, the spider OBJ
// with its MTL and JPEGs as several multipart files and as one ZIP, BoxTextured's .gltf with its
// .bin and PNG as multipart; each job succeeds, lists result.zip among its results, and its
// result.zip holds a VRML whose ImageTexture names a PNG inside it. The hand-made bumpy square
// uploaded as OBJ, glTF and GLB gives the same colours. Models from Debian's assimp-testmodels.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <regex>

#include "engine/io/mesh_reader.h"
#include "support/test_server.h"
#include "support/textured_fixtures.h"
#include "support/zip_bytes.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;

const fs::path kModels = "/usr/share/assimp/models";
// A 20 mm print: the texel stage shades points 0.1 mm apart on the printed surface, so at the
// default 100 mm the spider took 14 s a job (the ZIP test 28 s) for the same uploads, bundle
// handling and results; at 20 mm 1.2 s (2.5 s).
const std::string kParams = R"({"rays": 16, "height_mm": 20})";
// kParams URL-encoded, for the uploads that send it in the query.
const std::string kParamsQuery = "params=%7B%22rays%22%3A16%2C%22height_mm%22%3A20%7D";
const std::string kBoundary = "bundle-boundary-7f3a";

/// (name as sent, bytes) for each file.
using Files = std::vector<std::pair<std::string, std::string>>;

Files read_files(const fs::path& folder, const std::vector<std::string>& names) {
  Files files;
  for (const auto& name : names) files.emplace_back(name, read_file(folder / name));
  return files;
}

// spider.mtl names five images (map_Kd with Windows separators): all of them come along.
const std::vector<std::string> kSpiderFiles = {
    "spider.obj",        "spider.mtl",   "SpiderTex.jpg",   "wal67ar_small.jpg",
    "wal69ar_small.jpg", "drkwood2.jpg", "engineflare1.jpg"};

std::string error_code(const HttpResponse& response) {
  return response.json().at("error").at("code").get<std::string>();
}

class BundleUploads : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kModels / "OBJ/spider.obj")) {
      GTEST_SKIP() << kModels << " is absent (Debian package assimp-testmodels)";
    }
    dir_ = make_temp_dir("bundle-uploads");
    server_ = std::make_unique<TestServer>(test_config(dir_ / "data"));
  }
  void TearDown() override {
    server_.reset();
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::uint16_t port() const { return server_->port(); }

  HttpResponse upload_files(const Files& files, const std::vector<std::string>& extra = {}) {
    std::vector<std::tuple<std::string, std::string, std::string>> parts{{"params", "", kParams}};
    for (const auto& [name, bytes] : files) parts.emplace_back("file", name, bytes);
    for (std::size_t i = 0; i + 1 < extra.size(); i += 2)
      parts.emplace_back(extra[i], "", extra[i + 1]);
    return http_request(port(), {"POST",
                                 "/api/v1/jobs",
                                 {{"Content-Type", "multipart/form-data; boundary=" + kBoundary}},
                                 multipart_body(kBoundary, parts)});
  }

  /// The job of a 201 answer, once it has succeeded.
  nlohmann::json succeeded(const HttpResponse& created) {
    EXPECT_EQ(created.status, 201u) << created.body;
    if (created.status != 201u) return {};
    const auto id = created.json()["id"].get<std::string>();
    auto job = wait_for_state(port(), id, {"succeeded", "failed", "canceled"});
    EXPECT_EQ(job["state"], "succeeded") << job.dump();
    return job;
  }

  /// result.zip: a VRML whose ImageTextures name PNGs that are in the ZIP; returns its files.
  std::map<std::string, std::string> expect_result_zip(const nlohmann::json& job) {
    const auto id = job["id"].get<std::string>();
    const auto results = job.value("results", nlohmann::json::array());
    EXPECT_NE(std::find(results.begin(), results.end(), "result.zip"), results.end()) << job.dump();
    const auto response = http_get(port(), "/api/v1/jobs/" + id + "/result.zip");
    EXPECT_EQ(response.status, 200u) << response.body.substr(0, 300);
    EXPECT_EQ(response.header("content-type"), "application/zip");
    if (response.status != 200u) return {};
    auto files = unzip_bytes(response.body);
    EXPECT_TRUE(files.contains("result.wrl"));
    const std::string& wrl = files["result.wrl"];
    EXPECT_NE(wrl.find("ImageTexture"), std::string::npos);
    const std::regex url(R"re(ImageTexture\s*\{[^}]*url\s*\[?\s*"([^"]+)")re");
    std::size_t named = 0;
    for (std::sregex_iterator it(wrl.begin(), wrl.end(), url), end; it != end; ++it, ++named) {
      const std::string png = (*it)[1];
      EXPECT_TRUE(files.contains(png)) << "the VRML names " << png << ", which is not in the ZIP";
      if (files.contains(png)) {
        EXPECT_EQ(files[png].substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
      }
    }
    EXPECT_GE(named, 1u) << "no ImageTexture url in result.wrl";
    return files;
  }

  TriangleMesh result_mesh(const std::string& id) {
    const auto response = http_get(port(), "/api/v1/jobs/" + id + "/result.ply");
    EXPECT_EQ(response.status, 200u);
    const auto path = dir_ / (id + ".ply");
    std::ofstream(path, std::ios::binary) << response.body;
    return read_mesh(path).mesh;
  }

  fs::path dir_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(BundleUploads, AGlbAloneRunsEndToEndWithItsTexture) {
  const auto glb = read_file(kModels / "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb");
  const auto created = upload_raw(port(), glb, "?filename=BoxTextured.glb&" + kParamsQuery);
  const auto job = succeeded(created);
  ASSERT_FALSE(job.is_null());
  EXPECT_EQ(job["format"], "glb");
  EXPECT_EQ(job["filename"], "BoxTextured.glb");
  const auto id = job["id"].get<std::string>();
  const auto wrl = http_get(port(), "/api/v1/jobs/" + id + "/result.wrl");
  ASSERT_EQ(wrl.status, 200u);
  EXPECT_NE(wrl.body.find("ImageTexture"), std::string::npos);
  EXPECT_NE(wrl.body.find("\"result.png\""), std::string::npos) << "the VRML names its PNG";
  const auto png = http_get(port(), "/api/v1/jobs/" + id + "/result.png");
  ASSERT_EQ(png.status, 200u) << png.body;
  EXPECT_EQ(png.header("content-type"), "image/png");
  EXPECT_EQ(png.body.substr(0, 8), "\x89PNG\r\n\x1a\n");
  const auto files = expect_result_zip(job);
  if (files.contains("result.png")) {
    EXPECT_EQ(files.at("result.png"), png.body);
  }
}

TEST_F(BundleUploads, TheSpiderAsSeveralFilesAndAsAZip) {
  const auto files = read_files(kModels / "OBJ", kSpiderFiles);
  const auto multipart = succeeded(upload_files(files));
  ASSERT_FALSE(multipart.is_null());
  EXPECT_EQ(multipart["filename"], "spider.obj");
  EXPECT_EQ(multipart["format"], "obj");
  std::uint64_t total = 0;
  for (const auto& [name, bytes] : files) total += bytes.size();
  EXPECT_EQ(multipart["size_bytes"], total);
  expect_result_zip(multipart);

  std::vector<ZipMember> members;
  for (const auto& [name, bytes] : files) members.push_back({"spider/" + name, bytes});
  members.insert(members.begin(), {"spider/", ""});
  const auto zip = zip_bytes(members);
  const auto zipped = succeeded(upload_raw(port(), zip, "?filename=spider.zip&" + kParamsQuery,
                                           {{"Content-Type", "application/zip"}}));
  ASSERT_FALSE(zipped.is_null());
  EXPECT_EQ(zipped["filename"], "spider.zip");
  EXPECT_EQ(zipped["format"], "obj");
  EXPECT_EQ(zipped["size_bytes"], zip.size());
  expect_result_zip(zipped);
  // The same scan either way: the same counter-shaded colours.
  const auto a = result_mesh(multipart["id"]);
  const auto b = result_mesh(zipped["id"]);
  ASSERT_EQ(a.vertex_count(), b.vertex_count());
  EXPECT_EQ(a.colors, b.colors);
}

TEST_F(BundleUploads, TheSpiderWithoutItsImagesFailsNamingTheMissingOne) {
  const auto created =
      upload_files(read_files(kModels / "OBJ", {"spider.obj", "spider.mtl", "SpiderTex.jpg"}));
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto job = wait_for_state(port(), created.json()["id"], {"succeeded", "failed"});
  ASSERT_EQ(job["state"], "failed");
  const std::string message = job["error"]["message"];
  EXPECT_NE(message.find("wal67ar_small.jpg"), std::string::npos) << message;
  EXPECT_EQ(message.find(dir_.string()), std::string::npos) << "a server path: " << message;
}

TEST_F(BundleUploads, BoxTexturedGltfWithItsBinAndPngAsMultipart) {
  const auto files = read_files(kModels / "glTF2/BoxTextured-glTF",
                                {"BoxTextured.gltf", "BoxTextured0.bin", "CesiumLogoFlat.png"});
  const auto job = succeeded(upload_files(files));
  ASSERT_FALSE(job.is_null());
  EXPECT_EQ(job["format"], "gltf");
  expect_result_zip(job);
}

TEST_F(BundleUploads, TheSameModelAsObjGltfAndGlbGivesTheSameColours) {
  const auto fixture = TexturedFixture::bumpy_square(8);
  for (const char* folder : {"obj", "gltf", "glb"}) fs::create_directories(dir_ / folder);
  const auto obj = fixture.write_obj(dir_ / "obj");
  const auto gltf = fixture.write_gltf(dir_ / "gltf");
  const auto glb = fixture.write_glb(dir_ / "glb");
  const auto folder_files = [](const fs::path& folder) {
    Files files;
    for (const auto& entry : fs::directory_iterator(folder))
      files.emplace_back(entry.path().filename().string(), read_file(entry.path()));
    return files;
  };
  const auto from_obj = succeeded(upload_files(folder_files(obj.parent_path())));
  const auto from_gltf = succeeded(upload_files(folder_files(gltf.parent_path())));
  const auto from_glb = succeeded(upload_files({{glb.filename().string(), read_file(glb)}}));
  ASSERT_FALSE(from_obj.is_null() || from_gltf.is_null() || from_glb.is_null());
  EXPECT_EQ(from_obj["format"], "obj");
  EXPECT_EQ(from_gltf["format"], "gltf");
  EXPECT_EQ(from_glb["format"], "glb");
  const auto reference = result_mesh(from_obj["id"]);
  ASSERT_GT(reference.vertex_count(), 0u);
  ASSERT_TRUE(reference.has_colors());
  for (const auto& other : {from_gltf, from_glb}) {
    SCOPED_TRACE(other["format"].get<std::string>());
    const auto mesh = result_mesh(other["id"]);
    ASSERT_TRUE(mesh.has_colors());
    // Readers may order or split vertices differently: each vertex against the nearest one.
    int worst = 0;
    for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
      std::size_t nearest = 0;
      float best = std::numeric_limits<float>::max();
      for (std::size_t j = 0; j < reference.vertex_count(); ++j) {
        const Vec3f d = mesh.positions[i] - reference.positions[j];
        const float distance = dot(d, d);
        if (distance < best) best = distance, nearest = j;
      }
      EXPECT_LT(best, 1e-6f) << "vertex " << i << " has no counterpart";
      const Color3f a = mesh.colors[i], b = reference.colors[nearest];
      for (const auto& [x, y] : {std::pair{a.r, b.r}, {a.g, b.g}, {a.b, b.b}})
        worst = std::max(worst, std::abs(int(to_byte(x)) - int(to_byte(y))));
    }
    EXPECT_LE(worst, 1) << "colours differ by " << worst << " 8-bit steps";
  }
}

TEST_F(BundleUploads, ABundleJobRunsAfterARestartAndGoesWithItsFolder) {
  // The first server's engine holds the run until it stops: the job is queued again.
  server_.reset();
  const auto data = dir_ / "restart";
  server_ = std::make_unique<TestServer>(test_config(data), std::make_unique<HoldingEngine>());
  const auto created = upload_files(read_files(kModels / "OBJ", kSpiderFiles));
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  wait_for_state(port(), id, {"running"});
  server_.reset();
  const auto folder = data / "jobs" / id;
  EXPECT_TRUE(fs::is_regular_file(folder / "input" / "spider.obj"));
  EXPECT_EQ(read_file(folder / "input.main"), "spider.obj\n");
  // The restarted server finds the input from the job's folder alone.
  server_ = std::make_unique<TestServer>(test_config(data));
  const auto job = wait_for_state(port(), id, {"succeeded", "failed"});
  ASSERT_EQ(job["state"], "succeeded") << job.dump();
  expect_result_zip(job);
  // Removing the job removes the bundle with it.
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""}).status, 204u);
  EXPECT_FALSE(fs::exists(folder));
}

TEST_F(BundleUploads, AnUntexturedJobHasNoResultZip) {
  const auto job = succeeded(upload_raw(port(), sphere_ply(1), "?filename=s.ply&" + kParamsQuery));
  ASSERT_FALSE(job.is_null());
  const auto results = job.value("results", nlohmann::json::array());
  EXPECT_EQ(results, nlohmann::json(
                         {"result.wrl", "result.ply", "result.3mf", "result.obj", "report.json"}));
  const auto zip = http_get(port(), "/api/v1/jobs/" + job["id"].get<std::string>() + "/result.zip");
  EXPECT_EQ(zip.status, 404u);
  EXPECT_EQ(error_code(zip), "no_texture");
  EXPECT_NE(zip.json()["error"]["message"].get<std::string>().find("no textured result"),
            std::string::npos);
}

TEST_F(BundleUploads, SeveralFilesAreRefusedWhenTheMainOneIsUnclear) {
  const auto mesh = sphere_ply(1);
  auto response = upload_files({{"a.ply", mesh}, {"a.ply", mesh}});
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(error_code(response), "duplicate_file");
  EXPECT_NE(response.body.find("a.ply"), std::string::npos);
  // Names equal once sanitised are the same name.
  response = upload_files({{"my scan.ply", mesh}, {"my_scan.ply", mesh}});
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(error_code(response), "duplicate_file");
  response = upload_files({{"notes.txt", "x"}, {"tex.png", "y"}});
  EXPECT_EQ(response.status, 422u);
  EXPECT_EQ(error_code(response), "no_mesh");
  EXPECT_NE(response.body.find("notes.txt"), std::string::npos);
  response = upload_files({{"a.ply", mesh}, {"b.ply", mesh}});
  EXPECT_EQ(response.status, 422u);
  EXPECT_EQ(error_code(response), "several_meshes");
  EXPECT_NE(response.body.find("'a.ply', 'b.ply'"), std::string::npos) << response.body;
  response = upload_files({{"a.ply", mesh}, {"b.ply", mesh}}, {"main", "c.ply"});
  EXPECT_EQ(response.status, 400u);
  EXPECT_EQ(error_code(response), "unknown_main");
  // Refused uploads leave no job and no file.
  EXPECT_EQ(http_get(port(), "/api/v1/jobs").json()["jobs"].size(), 0u);
  EXPECT_EQ(files_under(dir_ / "data" / "uploads"), 0u);
  EXPECT_EQ(files_under(dir_ / "data" / "jobs"), 0u);
  // Named, the second mesh is the job's, and the checksum is its own.
  response = upload_files({{"a.ply", mesh}, {"b.ply", sphere_ply(2)}},
                          {"main", "b.ply", "sha256", std::string(64, 'a')});
  EXPECT_EQ(response.status, 422u);
  EXPECT_EQ(error_code(response), "checksum_mismatch");
  EXPECT_NE(response.body.find("main file"), std::string::npos);
  const auto job =
      succeeded(upload_files({{"a.ply", mesh}, {"b.ply", sphere_ply(2)}}, {"main", "b.ply"}));
  ASSERT_FALSE(job.is_null());
  EXPECT_EQ(job["filename"], "b.ply");
  EXPECT_EQ(job["vertex_count"], 162);  // b.ply's (a.ply has 42)
}

TEST_F(BundleUploads, TooManyFilesIs413NamingTheSetting) {
  server_.reset();
  auto config = test_config(dir_ / "data2");
  config.upload_file_limit = 3;
  server_ = std::make_unique<TestServer>(config);
  Files files{{"a.ply", sphere_ply(1)}};
  for (int i = 0; i < 3; ++i) files.emplace_back("t" + std::to_string(i) + ".png", "x");
  const auto response = upload_files(files);
  EXPECT_EQ(response.status, 413u);
  EXPECT_EQ(error_code(response), "too_many_files");
  EXPECT_NE(response.body.find("upload_file_limit"), std::string::npos);
  EXPECT_EQ(files_under(dir_ / "data2" / "uploads"), 0u);
}

}  // namespace
}  // namespace countershade::testing
