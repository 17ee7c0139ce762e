// The fit gives back the radius of a photo made from the engine's own model at a known radius,
// seen obliquely through an sRGB tone curve at an unknown exposure.
#include "engine/calibration/radius_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "engine/calibration/synthetic_photo.h"

namespace countershade {
namespace {

using testing::oblique_view;
using testing::synthetic_photo;

/// One plate and model for the tests: the rays and the heat solver's set-up are the costly part.
struct Shared {
  CalibrationPlate plate = calibration_plate();
  PlateModel model{plate, PlateModelOptions{}};
};

class RadiusFitTest : public ::testing::Test {
 protected:
  RadiusFitTest() : plate_(&shared().plate), model_(&shared().model) {}
  static const Shared& shared() {
    static const Shared instance;
    return instance;
  }

  RadiusFit fit_photo_of(double radius_mm, double exposure) const {
    const std::vector<float> shading = model_->shading(radius_mm);
    Image image =
        synthetic_photo(*plate_, *model_, shading, oblique_view(*plate_), 900, 700, exposure);
    const PlatePhoto photo = register_plate_photo(std::move(image), *plate_);
    return fit_radius(photo, *plate_, *model_, RadiusFitOptions{});
  }

  const CalibrationPlate* plate_;
  const PlateModel* model_;
};

TEST_F(RadiusFitTest, FindsASmallRadiusWithinFivePercent) {
  const RadiusFit fit = fit_photo_of(0.12, 0.9);
  EXPECT_NEAR(fit.radius_mm, 0.12, 0.05 * 0.12) << to_text(fit);
  EXPECT_FALSE(fit.at_bound);
  EXPECT_GT(fit.explained, 0.95) << to_text(fit);
  EXPECT_NEAR(fit.walk_radius_mm, fit.radius_mm / 0.246, 1e-9);
  ASSERT_EQ(fit.features.size(), plate_->features.size());
}

TEST_F(RadiusFitTest, FindsALargerRadiusWithinFivePercent) {
  const RadiusFit fit = fit_photo_of(0.35, 1.05);
  EXPECT_NEAR(fit.radius_mm, 0.35, 0.05 * 0.35) << to_text(fit);
  EXPECT_GT(fit.explained, 0.95) << to_text(fit);
  // The tone curve of an sRGB photo, linearised: exponent 1, the gain undoing the exposure.
  EXPECT_NEAR(fit.tone.exponent, 1.0, 0.03);
  EXPECT_NEAR(fit.tone.gain, 1 / 1.05, 0.05);
  // The physics the plate measures: a narrow groove keeps less of its opaque contrast than a
  // wide one of the same shape (at this radius; at small ones the glow of deep grooves wins).
  const FeatureFit& narrow = fit.features[6];  // groove 0.5 mm
  const FeatureFit& wide = fit.features[11];   // groove 5 mm
  ASSERT_EQ(narrow.feature.kind, PlateFeature::Kind::groove);
  EXPECT_LT(std::abs(narrow.contrast_photo), std::abs(wide.contrast_photo));
  // The JSON carries the radius, the goodness and every feature.
  const nlohmann::json j = to_json(fit);
  EXPECT_DOUBLE_EQ(j.at("radius_mm").get<double>(), fit.radius_mm);
  EXPECT_TRUE(j.contains("rms_error"));
  EXPECT_TRUE(j.contains("explained"));
  ASSERT_EQ(j.at("features").size(), 12u);
  EXPECT_TRUE(j.at("features")[0].contains("rms_error"));
  EXPECT_NE(to_text(fit).find("scattering radius: "), std::string::npos);
  std::printf("%s", to_text(fit).c_str());
}

}  // namespace
}  // namespace countershade
