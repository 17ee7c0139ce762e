// `countershade calibrate make|fit` run as a process: the plate it writes, the fit of a
// synthetic photo, exit codes and messages for unusable photos.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/calibration/synthetic_photo.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/png_writer.h"
#include "support/cli_shell.h"

namespace countershade {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("countershade-calibrate-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs the CLI with stdout and stderr captured; returns the exit code.
  int run(const std::string& args) {
    const testing::CliOutcome outcome = testing::run_cli_shell(COUNTERSHADE_CLI, args, dir_);
    out_ = outcome.out;
    err_ = outcome.err;
    return outcome.exit_code;
  }
  static std::string read_text(const fs::path& p) { return testing::read_text_file(p); }
  std::string path(const char* name) const { return (dir_ / name).string(); }

  fs::path dir_;
  std::string out_, err_;
};

TEST_F(CalibrateCli, MakeWritesTheColouredPlateInMillimetres) {
  ASSERT_EQ(run("calibrate make -o " + path("plate.ply")), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("calibration plate 70 x 50 x 4 mm"));
  EXPECT_THAT(out_, HasSubstr("groove x  12.78  width 0.50  depth 0.10"));
  const ReadResult read = read_mesh(path("plate.ply"));
  const PlateMesh expected = plate_mesh(calibration_plate());
  EXPECT_EQ(read.mesh.vertex_count(), expected.mesh.vertex_count());
  EXPECT_TRUE(read.mesh.has_colors());
  ASSERT_EQ(run("calibrate make --size-mm 100 -o " + path("plate.wrl") + " --quiet"), 0) << err_;
  EXPECT_TRUE(fs::file_size(path("plate.wrl")) > 0);
}

TEST_F(CalibrateCli, MakeRefusesBadSizesAndFormatsAsUsageErrors) {
  EXPECT_EQ(run("calibrate make --size-mm 30 -o " + path("plate.ply")), 2);
  EXPECT_THAT(err_, HasSubstr("size_mm"));
  EXPECT_EQ(run("calibrate make -o " + path("plate.stl")), 2);
  EXPECT_EQ(run("calibrate"), 2);
  EXPECT_EQ(run("calibrate bake"), 2);
}

TEST_F(CalibrateCli, FitRefusesAFileThatIsNoImage) {
  std::ofstream(path("photo.png")) << "solid plate\n";
  EXPECT_EQ(run("calibrate fit " + path("photo.png")), 3);
  EXPECT_THAT(err_, HasSubstr("photo.png: not a PNG image"));
  EXPECT_EQ(run("calibrate fit " + path("missing.png")), 3);
  EXPECT_THAT(err_, HasSubstr("missing.png"));
}

TEST_F(CalibrateCli, FitRefusesAPhotoWithoutFiducials) {
  write_png(path("grey.png"), Image(320, 240, Rgb8{140, 140, 140}));
  EXPECT_EQ(run("calibrate fit " + path("grey.png")), 3);
  EXPECT_THAT(err_, HasSubstr("found 0 of the plate's 4 fiducials"));
}

TEST_F(CalibrateCli, FitGivesBackTheRadiusOfASyntheticPhotoAsTextAndJson) {
  const CalibrationPlate plate = calibration_plate();
  PlateModelOptions options;
  options.rays = 32;  // the CLI is run with the same rays, so the model is the same
  const PlateModel model(plate, options);
  const std::vector<float> shading = model.shading(0.25);
  write_png(path("photo.png"), testing::synthetic_photo(plate, model, shading,
                                                        testing::oblique_view(plate), 900, 700));
  ASSERT_EQ(run("calibrate fit " + path("photo.png") + " --rays 32 --json " + path("fit.json")), 0)
      << err_;
  EXPECT_THAT(out_, HasSubstr("scattering radius: "));
  const auto fit = nlohmann::json::parse(read_text(path("fit.json")));
  EXPECT_NEAR(fit.at("radius_mm").get<double>(), 0.25, 0.05 * 0.25) << fit.dump(2);
  EXPECT_EQ(fit.at("features").size(), 12u);
}

}  // namespace
}  // namespace countershade
