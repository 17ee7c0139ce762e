// Registration and linearisation of plate photos, and the errors for photos that cannot be used.
#include "engine/calibration/plate_photo.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "engine/calibration/synthetic_photo.h"

namespace countershade {
namespace {

using ::testing::HasSubstr;

/// A photo of the plate with no relief (shading 1 everywhere): only colours.
Image flat_photo(const CalibrationPlate& plate, const PlateModel& model, const Homography& view,
                 double exposure = 1.0) {
  const std::vector<float> ones(model.top().mesh.vertex_count(), 1.0f);
  return testing::synthetic_photo(plate, model, ones, view, 900, 700, exposure);
}

/// One plate and model for the tests: the rays are the costly part.
struct Shared {
  CalibrationPlate plate = calibration_plate();
  PlateModel model{plate, PlateModelOptions{.lighting = {}, .rays = 16, .glow = true}};
};

class PlatePhotoTest : public ::testing::Test {
 protected:
  PlatePhotoTest() : plate_(&shared().plate), model_(&shared().model) {}
  static const Shared& shared() {
    static const Shared instance;
    return instance;
  }
  const CalibrationPlate* plate_;
  const PlateModel* model_;
};

TEST_F(PlatePhotoTest, FindsTheFiducialsOfAnObliqueView) {
  const Homography view = testing::oblique_view(*plate_);
  const PlatePhoto photo = register_plate_photo(flat_photo(*plate_, *model_, view), *plate_);
  for (std::size_t i = 0; i < 4; ++i) {
    const PlateRect& r = plate_->fiducials[i];
    const Point2 expected = view.apply({r.centre_x(), r.centre_y()});
    EXPECT_NEAR(photo.fiducials_px[i].x, expected.x, 1.0) << i;
    EXPECT_NEAR(photo.fiducials_px[i].y, expected.y, 1.0) << i;
  }
  // Linearised, the flat base reads its albedo.
  EXPECT_NEAR(photo.sample(35, 31.5), plate_->base_albedo, 0.01);
}

TEST_F(PlatePhotoTest, AnUpsideDownPhotoRegistersByItsWedge) {
  // The oblique view turned half a turn in the picture (900 x 700).
  const Homography view = testing::oblique_view(*plate_);
  const auto& h = view.rows();
  const Homography turned({-h[0] + 899 * h[6], -h[1] + 899 * h[7], -h[2] + 899 * h[8],
                           -h[3] + 699 * h[6], -h[4] + 699 * h[7], -h[5] + 699 * h[8], h[6], h[7],
                           h[8]});
  const PlatePhoto photo = register_plate_photo(flat_photo(*plate_, *model_, turned), *plate_);
  const Point2 expected =
      turned.apply({plate_->fiducials[0].centre_x(), plate_->fiducials[0].centre_y()});
  EXPECT_NEAR(photo.fiducials_px[0].x, expected.x, 1.0);
  EXPECT_NEAR(photo.fiducials_px[0].y, expected.y, 1.0);
  EXPECT_NEAR(photo.tone.exponent, 1.0, 0.03);
}

TEST_F(PlatePhotoTest, APhotoWithoutFiducialsIsRefusedSayingSo) {
  const Image grey(400, 300, Rgb8{128, 128, 128});
  try {
    register_plate_photo(grey, *plate_, "grey.png");
    FAIL() << "no error";
  } catch (const PhotoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("grey.png"));
    EXPECT_THAT(e.what(), HasSubstr("found 0 of the plate's 4 fiducials"));
  }
}

TEST_F(PlatePhotoTest, ABlackPhotoIsRefused) {
  EXPECT_THROW(register_plate_photo(Image(400, 300), *plate_), PhotoError);
}

TEST_F(PlatePhotoTest, AWedgeThatDoesNotRiseIsRefusedWithItsReadings) {
  // Paint the darkest wedge step over in a light grey: the wedge falls, then rises.
  const Homography view = testing::oblique_view(*plate_);
  Image image = flat_photo(*plate_, *model_, view);
  const Homography to_plate = view.inverse();
  const auto base = static_cast<std::uint8_t>(std::lround(255 * linear_to_srgb(0.95)));
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      const Point2 p = to_plate.apply({double(u), double(v)});
      if (plate_->wedge[0].area.contains(p.x, p.y)) image.at(u, v) = {base, base, base};
    }
  }
  try {
    register_plate_photo(std::move(image), *plate_, "wedge.png");
    FAIL() << "no error";
  } catch (const PhotoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("wedge.png: the grey wedge is not monotonic"));
    EXPECT_THAT(e.what(), HasSubstr("0.20 ->"));
  }
}

TEST_F(PlatePhotoTest, AClippedPhotoIsRefused) {
  const Homography view = testing::oblique_view(*plate_);
  EXPECT_THROW(register_plate_photo(flat_photo(*plate_, *model_, view, 1.6), *plate_), PhotoError);
}

TEST(Homography, MapsItsFourPointsAndInverts) {
  const std::array<Point2, 4> from{Point2{0, 0}, Point2{1, 0}, Point2{1, 1}, Point2{0, 1}};
  const std::array<Point2, 4> to{Point2{10, 20}, Point2{30, 22}, Point2{28, 45}, Point2{9, 40}};
  const Homography h = Homography::from_points(from, to);
  const Homography back = h.inverse();
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(h.apply(from[i]).x, to[i].x, 1e-9);
    EXPECT_NEAR(h.apply(from[i]).y, to[i].y, 1e-9);
    EXPECT_NEAR(back.apply(to[i]).x, from[i].x, 1e-9);
  }
  const std::array<Point2, 4> line{Point2{0, 0}, Point2{1, 1}, Point2{2, 2}, Point2{3, 3}};
  EXPECT_THROW(Homography::from_points(from, line), SolverError);
}

TEST(Srgb, RoundTrips) {
  for (double v : {0.0, 0.002, 0.2, 0.5, 1.0})
    EXPECT_NEAR(srgb_to_linear(linear_to_srgb(v)), v, 1e-9);
}

}  // namespace
}  // namespace countershade
