// GET /api/v1/jobs/{id}/preview.png over real HTTP with the real engine: the PNGs decode to the
// size asked for and show the part (not a blank image), the defaults exist as soon as the job
// has succeeded, an on-demand picture is cached in the job's folder and served byte-identical,
// concurrent first requests render once and never on the I/O thread, and every error status.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <future>
#include <mutex>
#include <span>
#include <thread>

#include "engine/base/errors.h"
#include "engine/io/mesh_writer.h"
#include "engine/preview/preview.h"
#include "server/jobs/engine_adapter.h"
#include "support/preview_test_support.h"
#include "support/test_meshes.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

/// The real engine, with its preview renders counted and, while closed, held at a gate, so a
/// test decides when a render may proceed.
class GatedEngine : public server::JobEngine {
 public:
  explicit GatedEngine(bool open) : real_(server::make_engine_adapter()), open_(open) {}
  nlohmann::json apply_params(const nlohmann::json& request) override {
    return real_->apply_params(request);
  }
  MeshFormat recognise(const std::filesystem::path& file, const std::string& filename) override {
    return real_->recognise(file, filename);
  }
  MeshHeader probe(const std::filesystem::path& file) override { return real_->probe(file); }
  EnhanceReport run(const std::filesystem::path& input, const nlohmann::json& params,
                    const std::filesystem::path& out_dir, const RunControl& control) override {
    return real_->run(input, params, out_dir, control);
  }
  void render_preview(const std::filesystem::path& job_dir, const server::PreviewRequest& request,
                      const std::filesystem::path& png_path, const RunControl& control) override {
    {
      std::unique_lock lock(mutex_);
      ++renders_;
      changed_.notify_all();
      const bool opened = changed_.wait_for(lock, std::chrono::seconds(60),
                                            [&] { return open_ || control.stop.stop_requested(); });
      if (!opened) throw SolverError("GatedEngine: gate kept closed for 60 s");
    }
    control.checkpoint();
    real_->render_preview(job_dir, request, png_path, control);
  }

  void open() {
    std::lock_guard lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }
  int renders() {
    std::lock_guard lock(mutex_);
    return renders_;
  }
  /// Waits until a render has reached the gate.
  bool wait_for_render(std::chrono::seconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return renders_ > 0; });
  }

 private:
  std::unique_ptr<server::JobEngine> real_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool open_;
  int renders_ = 0;
};

/// A 20 mm sphere with bumps 1.6 mm across: shading detail for every kind of preview.
std::string bumpy_ply() {
  const auto dir = make_temp_dir("bumpy");
  const auto path = dir / "bumpy.ply";
  write_ply(path, make_bumpy_sphere(10.0, 4, 0.1, 40.0), {});
  auto bytes = read_file(path);
  std::filesystem::remove_all(dir);
  return bytes;
}

Image decoded(const HttpResponse& response) {
  const auto* data = reinterpret_cast<const std::byte*>(response.body.data());
  auto image = decode_png(std::span(data, response.body.size()));
  if (!image) throw std::runtime_error("the body is not a PNG libpng reads");
  return *image;
}

/// Variance of the grey level over the image: a blank (one-colour) image has none.
double grey_variance(const Image& image) {
  double sum = 0, sum2 = 0;
  const double n = static_cast<double>(image.width()) * image.height();
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const Rgb8 p = image.at(x, y);
      const double g = (p.r + p.g + p.b) / 3.0;
      sum += g;
      sum2 += g * g;
    }
  return sum2 / n - (sum / n) * (sum / n);
}

/// Pixels that are not the neutral background: the part (and the scale bar).
double part_fraction(const Image& image) {
  std::size_t part = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const Rgb8 p = image.at(x, y);
      part += !(p.r == kPreviewBackground.r && p.g == kPreviewBackground.g &&
                p.b == kPreviewBackground.b);
    }
  return static_cast<double>(part) / (static_cast<double>(image.width()) * image.height());
}

/// Pixels of a clear hue, by the texture's colours: sky blue, and the green of its hills.
struct Hues {
  std::size_t blue = 0, green = 0;
};
Hues hues(const Image& image) {
  Hues h;
  for (const Rgb8& p : image.pixels()) {
    h.blue += p.b > p.r + 40 && p.b > p.g;
    h.green += p.g > p.r + 30 && p.g > p.b + 30;
  }
  return h;
}

class Previews : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("previews"); }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }

  void start(std::unique_ptr<server::JobEngine> engine = nullptr, int io_threads = 2) {
    auto config = test_config(dir_);
    config.io_threads = io_threads;
    server_ = std::make_unique<TestServer>(config, std::move(engine));
  }
  std::uint16_t port() const { return server_->port(); }

  /// Uploads the bumpy sphere (or the given file) and waits until the job has succeeded.
  std::string finished_job(const std::string& bytes = bumpy_ply(),
                           const std::string& filename = "bumpy.ply") {
    const auto created = upload_raw(
        port(), bytes,
        "?filename=" + filename + "&params=%7B%22rays%22%3A32%2C%22height_mm%22%3A20%7D");
    EXPECT_EQ(created.status, 201u) << created.body;
    const auto id = created.json()["id"].get<std::string>();
    const auto job = wait_for_state(port(), id, {"succeeded", "failed", "canceled"});
    EXPECT_EQ(job["state"], "succeeded") << job.dump();
    return id;
  }
  HttpResponse preview(const std::string& id, const std::string& query) {
    return http_get(port(), "/api/v1/jobs/" + id + "/preview.png" + query);
  }
  std::filesystem::path previews_dir(const std::string& id) const {
    return dir_ / "jobs" / id / "previews";
  }

  std::filesystem::path dir_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(Previews, PlainAndEnhancedFrontAreThereWhenTheJobSucceeds) {
  start();
  const auto id = finished_job();
  // Rendered by the job itself: on disk before anyone asked.
  const auto plain_file = previews_dir(id) / "plain-front-512.png";
  const auto enhanced_file = previews_dir(id) / "enhanced-front-512.png";
  ASSERT_TRUE(std::filesystem::exists(plain_file));
  ASSERT_TRUE(std::filesystem::exists(enhanced_file));

  const auto plain = preview(id, "?kind=plain&view=front&size=512");
  ASSERT_EQ(plain.status, 200u) << plain.body;
  EXPECT_EQ(plain.header("content-type"), "image/png");
  EXPECT_EQ(plain.body.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(plain.body, read_file(plain_file));
  const Image plain_image = decoded(plain);
  EXPECT_EQ(plain_image.width(), 512);
  EXPECT_EQ(plain_image.height(), 512);
  EXPECT_GT(part_fraction(plain_image), 0.2);  // a 20 mm sphere framed in the image
  EXPECT_GT(grey_variance(plain_image), 25.0);

  // Defaults: enhanced, front, 512.
  const auto enhanced = preview(id, "");
  ASSERT_EQ(enhanced.status, 200u) << enhanced.body;
  EXPECT_EQ(enhanced.body, read_file(enhanced_file));
  EXPECT_NE(enhanced.body, plain.body);  // the counter-shaded colours show
  EXPECT_GT(grey_variance(decoded(enhanced)), 25.0);
}

TEST_F(Previews, OnDemandPictureIsCachedInTheJobFolderAndServedIdentically) {
  start();
  const auto id = finished_job();
  const auto cache_file = previews_dir(id) / "opaque-top-128.png";
  ASSERT_FALSE(std::filesystem::exists(cache_file));
  const auto first = preview(id, "?kind=opaque&view=top&size=128");
  ASSERT_EQ(first.status, 200u) << first.body;
  const Image image = decoded(first);
  EXPECT_EQ(image.width(), 128);
  EXPECT_EQ(image.height(), 128);
  EXPECT_GT(part_fraction(image), 0.2);
  EXPECT_GT(grey_variance(image), 25.0);
  ASSERT_TRUE(std::filesystem::exists(cache_file));
  EXPECT_EQ(read_file(cache_file), first.body);
  const auto second = preview(id, "?size=128&view=top&kind=opaque");
  ASSERT_EQ(second.status, 200u);
  EXPECT_EQ(second.body, first.body);
  // Written atomically: no temporary is left beside the pictures.
  for (const auto& entry : std::filesystem::directory_iterator(previews_dir(id))) {
    EXPECT_EQ(entry.path().extension(), ".png") << entry.path();
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
  // Every kind and view answers with its own picture.
  const auto color_left = preview(id, "?kind=color&view=left&size=64");
  ASSERT_EQ(color_left.status, 200u);
  EXPECT_EQ(decoded(color_left).width(), 64);
  EXPECT_NE(color_left.body, preview(id, "?kind=color&view=right&size=64").body);
}

TEST_F(Previews, ConcurrentFirstRequestsRenderOnceAndNeverOnTheIoThread) {
  // One I/O thread: if a render ran on it, /healthz could not be answered during the render.
  auto engine = std::make_unique<GatedEngine>(false);
  GatedEngine& gate = *engine;
  start(std::move(engine), 1);
  const auto id = finished_job();
  std::vector<std::future<HttpResponse>> answers;
  for (int i = 0; i < 4; ++i) {
    answers.push_back(std::async(std::launch::async,
                                 [&] { return preview(id, "?kind=color&view=back&size=256"); }));
  }
  ASSERT_TRUE(gate.wait_for_render(std::chrono::seconds(30)));
  const auto health = http_get(port(), "/healthz");
  EXPECT_EQ(health.status, 200u);
  // All four are in before the gate opens: a status answer needs no render, and each request
  // is on its own connection; give the other three time to arrive.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (auto& answer : answers)
    EXPECT_EQ(answer.wait_for(std::chrono::seconds(0)), std::future_status::timeout);
  gate.open();
  std::string body;
  for (auto& answer : answers) {
    const auto response = answer.get();
    ASSERT_EQ(response.status, 200u) << response.body;
    if (body.empty()) body = response.body;
    EXPECT_EQ(response.body, body);
  }
  EXPECT_EQ(gate.renders(), 1);
  EXPECT_EQ(decoded(preview(id, "?kind=color&view=back&size=256")).width(), 256);
  EXPECT_EQ(gate.renders(), 1);  // served from the cache
}

TEST_F(Previews, BadQueryFieldsAreNamed) {
  start();
  const auto id = finished_job();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"?kind=shiny", "kind"}, {"?view=diagonal", "view"}, {"?size=63", "size"},
      {"?size=2049", "size"},  {"?size=5x", "size"},       {"?size=", "size"},
      {"?view=1,0,0", "view"}, {"?kind=PLAIN", "kind"}};
  for (const auto& [query, field] : cases) {
    const auto response = preview(id, query);
    EXPECT_EQ(response.status, 400u) << query;
    EXPECT_EQ(response.json()["error"]["field"], field) << query << ": " << response.body;
  }
  EXPECT_EQ(preview(id, "?size=64").status, 200u);
  EXPECT_EQ(preview(id, "?size=2048&kind=color&view=top").status, 200u);
}

TEST_F(Previews, UnknownJobIs404AndUnfinishedJobIs409) {
  start(std::make_unique<HoldingEngine>());
  EXPECT_EQ(preview("0123456789abcdef0123456789abcdef", "").status, 404u);
  EXPECT_EQ(preview("not-a-job", "").status, 404u);
  const auto created = upload_raw(port(), sphere_ply(2), "?filename=s.ply");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto id = created.json()["id"].get<std::string>();
  wait_for_state(port(), id, {"running"});
  const auto running = preview(id, "?kind=plain");
  EXPECT_EQ(running.status, 409u) << running.body;
  EXPECT_EQ(running.json()["error"]["code"], "wrong_state");
  EXPECT_EQ(http_request(port(), {"DELETE", "/api/v1/jobs/" + id, {}, ""}).status, 202u);
  wait_for_state(port(), id, {"canceled"});
  EXPECT_EQ(preview(id, "").status, 409u);
}

TEST_F(Previews, AJobWithoutPreviewInputsIs404NotACrash) {
  start();
  const auto id = finished_job();
  // As a job that ran before the server kept preview inputs.
  std::filesystem::remove(dir_ / "jobs" / id / "preview-inputs.ply");
  const auto response = preview(id, "?kind=opaque&view=back&size=96");
  EXPECT_EQ(response.status, 404u) << response.body;
  EXPECT_EQ(response.json()["error"]["code"], "no_preview");
  EXPECT_FALSE(std::filesystem::exists(previews_dir(id) / "opaque-back-96.png"));
  EXPECT_EQ(preview(id, "?kind=plain").status, 200u);  // made when the job ran
}

TEST_F(Previews, ATexturedJobsPreviewsShowItsTexture) {
  // Debian's assimp-testmodels (deploy/install-deps.sh): a cube with the Cesium logo, sky blue
  // over green hills, on every face, in one GLB.
  const std::filesystem::path glb =
      "/usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb";
  if (!std::filesystem::exists(glb)) GTEST_SKIP() << glb << " is absent (assimp-testmodels)";
  start();
  const auto id = finished_job(read_file(glb), "BoxTextured.glb");
  ASSERT_TRUE(std::filesystem::exists(dir_ / "jobs" / id / "report.json"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "jobs" / id / "preview-inputs.texture"));

  // The job's own previews, rendered from the result in memory, and on-demand ones rendered
  // later from the stored inputs: both show the logo's colours, not a grey cube.
  const std::pair<const char*, std::size_t> queries[] = {{"?kind=plain", 512},
                                                         {"?kind=enhanced", 512},
                                                         {"?kind=color&view=top&size=128", 128},
                                                         {"?kind=plain&view=left&size=128", 128}};
  std::vector<std::string> bodies;
  for (const auto& [query, side] : queries) {
    const auto response = preview(id, query);
    ASSERT_EQ(response.status, 200u) << response.body;
    const Hues h = hues(decoded(response));
    EXPECT_GT(h.blue, side * side / 50) << query;
    EXPECT_GT(h.green, side * side / 50) << query;
    bodies.push_back(response.body);
  }
  EXPECT_NE(bodies[0], bodies[1]);  // the counter-shading shows

  // Without its texture file the job's inputs cannot be rendered: 404 naming the file.
  std::filesystem::remove(dir_ / "jobs" / id / "preview-inputs.texture");
  const auto missing = preview(id, "?kind=enhanced&view=back&size=96");
  EXPECT_EQ(missing.status, 404u) << missing.body;
  EXPECT_EQ(missing.json()["error"]["code"], "no_preview");
  EXPECT_NE(missing.json()["error"]["message"].get<std::string>().find("preview-inputs.texture"),
            std::string::npos)
      << missing.body;
}

}  // namespace
}  // namespace countershade::testing
