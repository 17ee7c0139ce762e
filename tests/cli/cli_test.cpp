// The countershade command line, run as a real process: exit codes, messages, outputs, and
// the sample scan end to end.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/io/mesh_reader.h"
#include "engine/printers/builtin_profiles.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"

extern char** environ;

namespace countershade {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("countershade-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  pid_t spawn(const std::vector<std::string>& args) {
    std::vector<std::string> all{COUNTERSHADE_CLI};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, (dir_ / "stdout").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, (dir_ / "stderr").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    EXPECT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    return pid;
  }

  Outcome wait_for(pid_t pid) {
    int status = 0;
    waitpid(pid, &status, 0);
    Outcome o;
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    o.out = slurp(dir_ / "stdout");
    o.err = slurp(dir_ / "stderr");
    return o;
  }

  Outcome run(const std::vector<std::string>& args) { return wait_for(spawn(args)); }

  /// Writes a mesh as OBJ text, the simplest format to produce by hand.
  fs::path write_obj(const std::string& name, const TriangleMesh& m) {
    std::ofstream out(dir_ / name);
    for (const auto& p : m.positions) out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
    for (const auto& t : m.triangles)
      out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
    return dir_ / name;
  }

  /// Files other than the test's own stdout/stderr captures.
  std::vector<std::string> outputs() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const auto n = e.path().filename().string();
      if (n != "stdout" && n != "stderr" && n.find(".obj") == std::string::npos &&
          n.find(".ply.in") == std::string::npos)
        names.push_back(n);
    }
    return names;
  }

  fs::path dir_;
};

TEST_F(CliTest, NoArgumentsIsAUsageError) {
  const Outcome o = run({});
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("usage:"), std::string::npos);
}

TEST_F(CliTest, UnknownOptionAndBadValuesAreUsageErrors) {
  const auto mesh = write_obj("ball.obj", testing::make_icosphere(1.0, 2));
  EXPECT_EQ(run({"enhance", mesh, "-o", (dir_ / "o.wrl").string(), "--colour", "red"}).exit_code,
            2);
  const Outcome rays = run({"enhance", mesh, "-o", (dir_ / "o.wrl").string(), "--rays", "8"});
  EXPECT_EQ(rays.exit_code, 2);
  EXPECT_NE(rays.err.find("'rays'"), std::string::npos) << rays.err;
  EXPECT_EQ(run({"enhance", mesh, "-o", (dir_ / "o.stl").string()}).exit_code, 2);
  EXPECT_EQ(run({"enhance", mesh, "-o", (dir_ / "o.wrl").string(), "--fit", "--height-mm", "50"})
                .exit_code,
            2);
  EXPECT_TRUE(outputs().empty());
}

TEST_F(CliTest, MalformedInputExitsThreeNamingTheFile) {
  { std::ofstream(dir_ / "notes.ply.in") << "this is a shopping list, not a mesh\n"; }
  fs::rename(dir_ / "notes.ply.in", dir_ / "notes.ply");
  const Outcome o =
      run({"enhance", (dir_ / "notes.ply").string(), "-o", (dir_ / "o.wrl").string()});
  EXPECT_EQ(o.exit_code, 3) << o.err;
  EXPECT_NE(o.err.find("notes.ply"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "o.wrl"));
  const Outcome missing = run({"info", (dir_ / "absent.obj").string()});
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
}

TEST_F(CliTest, TooLargeExitsFourNamingTheAxis) {
  TriangleMesh spindle = testing::make_icosphere(1.0, 2);
  for (auto& v : spindle.positions) v.z *= 5.0f;
  const auto mesh = write_obj("spindle.obj", spindle);
  const Outcome o =
      run({"enhance", mesh, "-o", (dir_ / "o.wrl").string(), "--height-mm", "300", "--rays", "16"});
  EXPECT_EQ(o.exit_code, 4) << o.err;
  EXPECT_NE(o.err.find("Z"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("96.0 mm"), std::string::npos) << o.err;
  const Outcome info = run({"info", mesh, "--height-mm", "300"});
  EXPECT_EQ(info.exit_code, 4);
  EXPECT_TRUE(outputs().empty());
}

TEST_F(CliTest, EnhanceWritesVrmlReportAndFields) {
  const auto mesh = write_obj("bumpy.obj", testing::make_bumpy_sphere(1.0, 3, 0.05, 12.0));
  const Outcome o = run({"enhance", mesh, "-o", (dir_ / "bumpy.wrl").string(), "--height-mm", "40",
                         "--rays", "32", "--report", (dir_ / "report.json").string(), "--fields",
                         (dir_ / "fields.ply").string()});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.out.find("bumpy.wrl"), std::string::npos);
  const std::string wrl = slurp(dir_ / "bumpy.wrl");
  EXPECT_EQ(wrl.rfind("#VRML V2.0 utf8", 0), 0u);
  EXPECT_NE(wrl.find("colorPerVertex TRUE"), std::string::npos);
  const auto report = nlohmann::json::parse(slurp(dir_ / "report.json"));
  EXPECT_NEAR(report["estimate"]["size_mm"]["z"].get<double>(), 40.0, 1e-3);
  EXPECT_EQ(report["estimate"]["layers"], 393);  // ceil(40 / 0.102)
  EXPECT_EQ(report["params"]["rays"], 32);
  const ReadResult fields = read_mesh(dir_ / "fields.ply");
  EXPECT_EQ(fields.mesh.vertex_count(),
            testing::make_bumpy_sphere(1.0, 3, 0.05, 12.0).vertex_count());
  for (const auto& name : outputs()) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
}

TEST_F(CliTest, ParamsFileWithFlagOverrides) {
  const auto mesh = write_obj("ball.obj", testing::make_icosphere(1.0, 2));
  { std::ofstream(dir_ / "params.json") << R"({"height_mm": 30, "rays": 16, "strength": 2})"; }
  const Outcome o = run({"enhance", mesh, "-o", (dir_ / "b.ply").string(), "--params",
                         (dir_ / "params.json").string(), "--fit", "--report",
                         (dir_ / "r.json").string(), "--quiet"});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(o.out.empty());
  const auto report = nlohmann::json::parse(slurp(dir_ / "r.json"));
  EXPECT_EQ(report["params"]["fit"], true);
  EXPECT_TRUE(report["params"]["height_mm"].is_null());
  EXPECT_EQ(report["params"]["strength"], 2.0);
  const ReadResult ply = read_mesh(dir_ / "b.ply");
  EXPECT_TRUE(ply.mesh.has_colors());
  { std::ofstream(dir_ / "bad.json") << R"({"height_mm": 30,)"; }
  const Outcome bad = run(
      {"enhance", mesh, "-o", (dir_ / "c.ply").string(), "--params", (dir_ / "bad.json").string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
}

// nlohmann's parser reports a number beyond double's range as out_of_range, not parse_error;
// it once escaped as an internal error (exit 1). Found by tests/fuzz/fuzz_params.
TEST_F(CliTest, ParamsFileWithAnOverflowingNumberIsAParamsError) {
  const auto mesh = write_obj("ball.obj", testing::make_icosphere(1.0, 1));
  { std::ofstream(dir_ / "huge.json") << R"({"height_mm": 1e999})"; }
  const Outcome o = run({"enhance", mesh, "-o", (dir_ / "c.ply").string(), "--params",
                         (dir_ / "huge.json").string()});
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_NE(o.err.find("huge.json: not valid JSON"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "c.ply"));
}

TEST_F(CliTest, SigintCancelsWithExitFiveAndNoOutput) {
  const auto mesh = write_obj("big.obj", testing::make_bumpy_sphere(1.0, 6, 0.03, 20.0));
  const pid_t pid = spawn({"enhance", mesh, "-o", (dir_ / "big.wrl").string(), "--rays", "4096"});
  // Wait until occlusion has started (it reports on stderr), with a deadline.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (slurp(dir_ / "stderr").find("ambient_occlusion") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto sent = std::chrono::steady_clock::now();
  kill(pid, SIGINT);
  const Outcome o = wait_for(pid);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  EXPECT_EQ(o.exit_code, 5) << o.err;
  EXPECT_NE(o.err.find("countershade: canceled, no output written"), std::string::npos) << o.err;
  EXPECT_LT(seconds, 5.0);
  EXPECT_TRUE(outputs().empty());
}

TEST_F(CliTest, PrintRefusesABrokenReportNamingTheMember) {
  const auto mesh = write_obj("ball.obj", testing::make_icosphere(1.0, 2));
  const auto part = (dir_ / "ball.wrl").string();
  const Outcome enhanced = run({"enhance", mesh, "-o", part, "--rays", "16", "--quiet", "--report",
                                (dir_ / "ball.json").string()});
  ASSERT_EQ(enhanced.exit_code, 0) << enhanced.err;
  auto report = nlohmann::json::parse(slurp(dir_ / "ball.json"));
  EXPECT_EQ(report["output"], "ball.wrl");
  report["estimate"].erase("layers");
  std::ofstream(dir_ / "broken.json") << report.dump(2);
  fs::create_directories(dir_ / "hot");
  const Outcome o =
      run({"print", part, "--printer", "lab=hotfolder:" + (dir_ / "hot").string(), "--spool-db",
           (dir_ / "spool.db").string(), "--report", (dir_ / "broken.json").string(), "--no-wait"});
  EXPECT_EQ(o.exit_code, 3) << o.err;
  EXPECT_NE(o.err.find("report: estimate.layers: missing"), std::string::npos) << o.err;
  EXPECT_TRUE(fs::is_empty(dir_ / "hot"));
}

TEST_F(CliTest, InfoPrintsCountsAndEstimates) {
  const auto mesh = write_obj("ball.obj", testing::make_icosphere(1.0, 2));
  const Outcome o = run({"info", mesh, "--height-mm", "10", "--json"});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto info = nlohmann::json::parse(o.out);
  EXPECT_EQ(info["vertices"], 162);
  EXPECT_EQ(info["triangles"], 320);
  EXPECT_EQ(info["print"]["layers"], 99);
  EXPECT_NEAR(info["print"]["print_minutes"]["nominal"].get<double>(), 30.0, 0.5);
}

TEST_F(CliTest, InfoSizesWithEnhancesFlagsAndSaysWhatEnhancePrints) {
  // A post 100 units tall in the file's Y: lying (keep) it prints 10 mm high, upright 100 mm.
  const auto mesh = write_obj("post.obj", testing::make_box(10, 100, 10));
  const auto print_of = [&](std::vector<std::string> flags) {
    flags.insert(flags.begin(), {"info", mesh.string(), "--json"});
    const Outcome o = run(flags);
    EXPECT_EQ(o.exit_code, 0) << o.err;
    return o.exit_code == 0 ? nlohmann::json::parse(o.out)["print"] : nlohmann::json();
  };
  auto print = print_of({"--scale", "1"});
  EXPECT_NEAR(print["size_mm"][2].get<double>(), 10.0, 1e-3);
  print = print_of({"--scale", "1", "--orient", "y-up"});
  EXPECT_NEAR(print["size_mm"][2].get<double>(), 100.0, 1e-3);
  EXPECT_EQ(print["layers"], 981);  // 100 mm / 0.102 mm, rounded up
  EXPECT_EQ(print_of({"--scale", "1", "--orient", "y-up", "--layer-mm", "0.089"})["layers"], 1124);
  // --fit: the largest upright post that fits the Z450's 204 mm of height.
  print = print_of({"--fit", "--orient", "y-up"});
  EXPECT_GT(print["size_mm"][2].get<double>(), 190.0);
  EXPECT_LE(print["size_mm"][2].get<double>(), 204.0);

  // The same figures as enhance's report for the same flags.
  const auto report = dir_ / "report.json";
  const Outcome enhanced =
      run({"enhance", mesh, "-o", (dir_ / "post.wrl").string(), "--report", report.string(),
           "--fit", "--orient", "y-up", "--rays", "16", "--quiet"});
  ASSERT_EQ(enhanced.exit_code, 0) << enhanced.err;
  const auto estimate = nlohmann::json::parse(slurp(report))["estimate"];
  EXPECT_NEAR(estimate["size_mm"]["z"].get<double>(), print["size_mm"][2].get<double>(), 1e-6);
  EXPECT_EQ(estimate["layers"], print["layers"]);

  // Enhance's rules: the sizing flags are exclusive, and the layer one of the printer's.
  EXPECT_EQ(run({"info", mesh, "--fit", "--height-mm", "50"}).exit_code, 2);
  EXPECT_EQ(run({"info", mesh, "--orient", "sideways"}).exit_code, 2);
  EXPECT_EQ(run({"info", mesh, "--layer-mm", "0.2"}).exit_code, 2);
}

// --printer-model (issue 16): info sizes the bunny for every built-in profile, --fit filling
// that profile's volume; enhance and a profile of one's own from a file follow it too.
TEST_F(CliTest, InfoAndEnhanceFollowThePrinterModel) {
  const fs::path bunny = fs::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  const fs::path mesh =
      fs::exists(bunny) ? bunny : write_obj("post.obj", testing::make_box(10, 20, 40));
  if (!fs::exists(bunny)) std::printf("(the bunny is absent: sized on a box instead)\n");
  for (const PrinterProfile& profile : builtin_profiles()) {
    const Outcome o =
        run({"info", mesh.string(), "--fit", "--printer-model", profile.name, "--json"});
    ASSERT_EQ(o.exit_code, 0) << o.err;
    const auto print = nlohmann::json::parse(o.out)["print"];
    EXPECT_EQ(print["printer_model"], profile.name);
    const double limit[3] = {profile.volume.x_mm, profile.volume.y_mm, profile.volume.z_mm};
    double fullest = 0;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(print["size_mm"][i].get<double>(), limit[i]) << profile.name << " axis " << i;
      fullest = std::max(fullest, print["size_mm"][i].get<double>() / limit[i]);
    }
    EXPECT_NEAR(fullest, 1.0, 2e-6) << profile.name;
    const double layer = profile.layer_choices_mm.front();
    EXPECT_EQ(print["layer_mm"], layer) << profile.name;
    EXPECT_EQ(print["layers"],
              std::lround(std::ceil(print["size_mm"][2].get<double>() / layer * (1 - 1e-12))))
        << profile.name;
  }
  const Outcome wrong = run({"info", mesh.string(), "--printer-model", "z650"});
  EXPECT_NE(wrong.exit_code, 0);
  EXPECT_NE(wrong.err.find("printer_model"), std::string::npos) << wrong.err;

  // Enhance on a small post for the CJP 660Pro: 30 mm at 0.1 mm is 300 layers.
  const auto post = write_obj("small.obj", testing::make_box(10, 10, 30));
  const auto report = dir_ / "cjp.json";
  const Outcome enhanced =
      run({"enhance", post, "-o", (dir_ / "cjp.wrl").string(), "--report", report.string(),
           "--scale", "1", "--printer-model", "projet-cjp-660pro", "--rays", "16", "--quiet"});
  ASSERT_EQ(enhanced.exit_code, 0) << enhanced.err;
  const auto saved = nlohmann::json::parse(slurp(report));
  EXPECT_EQ(saved["params"]["printer_model"], "projet-cjp-660pro");
  EXPECT_EQ(saved["estimate"]["layers"], 300);
  EXPECT_NEAR(saved["estimate"]["print_minutes"]["nominal"].get<double>(), 30.0 / 28 * 60, 1e-9);

  // A profile of one's own from a file: a 25 mm tall bed refuses the 30 mm post.
  const auto own = dir_ / "tiny.json";
  std::ofstream(own) << R"({"name": "tiny", "volume_mm": [50, 50, 25], "layer_mm": [0.05],
      "speed": {"layers_per_minute": [1, 2, 3]}, "formats": ["ply"]})";
  const Outcome tiny =
      run({"info", post.string(), "--scale", "1", "--printer-model", own.string(), "--json"});
  EXPECT_EQ(tiny.exit_code, 4) << tiny.err;  // does not fit
  const auto refused = nlohmann::json::parse(tiny.out)["print"];
  EXPECT_EQ(refused["fits"], false);
  EXPECT_EQ(refused["axis"], "Z");
  EXPECT_NEAR(refused["excess_mm"].get<double>(), 5.0, 1e-4);
}

TEST_F(CliTest, StanfordBunnyEndToEnd) {
  const fs::path bunny = fs::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  if (!fs::exists(bunny))
    GTEST_SKIP() << "sample scan not found at " << bunny << " (../shared/meshes is absent)";
  const Outcome wrl = run({"enhance", bunny.string(), "-o", (dir_ / "bunny.wrl").string(), "--rays",
                           "64", "--report", (dir_ / "bunny.json").string()});
  ASSERT_EQ(wrl.exit_code, 0) << wrl.err;
  const Outcome ply =
      run({"enhance", bunny.string(), "-o", (dir_ / "bunny.ply").string(), "--rays", "64"});
  ASSERT_EQ(ply.exit_code, 0) << ply.err;
  const ReadResult back = read_mesh(dir_ / "bunny.ply");
  const auto report = nlohmann::json::parse(slurp(dir_ / "bunny.json"));
  EXPECT_EQ(report["input"]["vertices"], 35947);
  EXPECT_EQ(report["input"]["triangles"], 69451);
  EXPECT_EQ(back.mesh.vertex_count(), report["mesh"]["vertices"].get<std::size_t>());
  EXPECT_EQ(back.mesh.triangle_count(), report["mesh"]["triangles"].get<std::size_t>());
  ASSERT_TRUE(back.mesh.has_colors());
  // The bunny's folds and bumps must get colours around mid grey, darker and lighter by a
  // tenth or more where the print would show its relief wrongly, and the predicted print must
  // come closer to the opaque detail than the plain one.
  double lo = 1, hi = 0, mean = 0;
  for (const auto& c : back.mesh.colors)
    lo = std::min<double>(lo, c.r), hi = std::max<double>(hi, c.r), mean += c.r;
  mean /= static_cast<double>(back.mesh.colors.size());
  EXPECT_LT(lo, 0.4);
  EXPECT_GT(hi, 0.6);
  EXPECT_NEAR(mean, 0.5, 0.05);
  const auto& score = report["detail_score"];
  EXPECT_LT(score["enhanced_error"].get<double>(), 0.7 * score["plain_error"].get<double>())
      << score;
  EXPECT_NEAR(report["estimate"]["size_mm"]["z"].get<double>(), 100.0, 0.01);
  const std::string vrml = slurp(dir_ / "bunny.wrl");
  EXPECT_NE(vrml.find("colorPerVertex TRUE"), std::string::npos);
}

}  // namespace
}  // namespace countershade
