// An upload's commit (fsyncs, the header probe, the store's transaction) runs off the I/O
// threads: with one I/O thread and a commit made slow on purpose, status calls keep answering
// while it runs, and the upload still gets its 201.
#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "server/jobs/engine_adapter.h"
#include "support/test_server.h"

namespace countershade::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

/// The real engine, with a header probe that takes 1.5 s (a slow disk, for the commit).
class SlowProbeEngine : public server::JobEngine {
 public:
  nlohmann::json apply_params(const nlohmann::json& request) override {
    return real_->apply_params(request);
  }
  MeshFormat recognise(const std::filesystem::path& file, const std::string& filename) override {
    return real_->recognise(file, filename);
  }
  MeshHeader probe(const std::filesystem::path& file) override {
    std::this_thread::sleep_for(1500ms);
    return real_->probe(file);
  }
  EnhanceReport run(const std::filesystem::path& input, const nlohmann::json& params,
                    const std::filesystem::path& out_dir, const RunControl& control) override {
    return real_->run(input, params, out_dir, control);
  }
  void render_preview(const std::filesystem::path& job_dir, const server::PreviewRequest& request,
                      const std::filesystem::path& png_path, const RunControl& control) override {
    real_->render_preview(job_dir, request, png_path, control);
  }

 private:
  std::unique_ptr<server::JobEngine> real_ = server::make_engine_adapter();
};

TEST(UploadCommit, ASlowCommitDoesNotStallTheIoThread) {
  const auto dir = make_temp_dir("upload-commit");
  {
    auto config = test_config(dir);
    config.io_threads = 1;  // a commit on it would hold up every other request
    TestServer server(config, std::make_unique<SlowProbeEngine>());
    auto upload = std::async(std::launch::async, [&] {
      return upload_raw(server.port(), sphere_ply(1),
                        "?filename=s.ply&params=%7B%22rays%22%3A16%7D");
    });
    std::this_thread::sleep_for(200ms);  // the body is in: the commit is under way
    auto slowest = Clock::duration::zero();
    int answered = 0;
    while (upload.wait_for(0s) != std::future_status::ready) {
      const auto t0 = Clock::now();
      EXPECT_EQ(http_get(server.port(), "/api/v1/jobs").status, 200u);
      slowest = std::max(slowest, Clock::now() - t0);
      ++answered;
      std::this_thread::sleep_for(20ms);
    }
    const auto created = upload.get();
    EXPECT_EQ(created.status, 201u) << created.body;
    EXPECT_GT(answered, 10) << "the commit was not slow: the test is void";
    EXPECT_LT(slowest, 300ms) << "a status call waited for the commit";
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace countershade::testing
