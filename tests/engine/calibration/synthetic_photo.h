#pragma once
// A photo of the calibration plate made from the engine's own print model: each pixel is the
// plate's albedo times the model's shading at a known radius, averaged over 3 x 3 points of the
// pixel, seen through a known homography, scaled by an exposure and encoded as sRGB. The fit
// must give that radius back.

#include <cmath>
#include <span>

#include "engine/base/image.h"
#include "engine/calibration/calibration_plate.h"
#include "engine/calibration/homography.h"
#include "engine/calibration/plate_model.h"
#include "engine/calibration/plate_photo.h"

namespace countershade::testing {

inline Image synthetic_photo(const CalibrationPlate& plate, const PlateModel& model,
                             std::span<const float> shading, const Homography& plate_to_image,
                             int width, int height, double exposure = 1.0) {
  const Homography to_plate = plate_to_image.inverse();
  Image image(width, height);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      double sum = 0;
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
          const Point2 p = to_plate.apply({u + i / 3.0, v + j / 3.0});
          if (p.x < 0 || p.y < 0 || p.x > plate.width_mm || p.y > plate.depth_mm) continue;
          sum += exposure * plate_albedo(plate, p.x, p.y) * model.at(shading, p.x, p.y);
        }
      }
      const auto byte = static_cast<std::uint8_t>(std::lround(255 * linear_to_srgb(sum / 9)));
      image.at(u, v) = {byte, byte, byte};
    }
  }
  return image;
}

/// A slightly oblique view of the whole plate in a 900 x 700 picture, about 12 px per mm.
inline Homography oblique_view(const CalibrationPlate& plate) {
  const std::array<Point2, 4> corners{Point2{0, 0}, Point2{plate.width_mm, 0},
                                      Point2{plate.width_mm, plate.depth_mm},
                                      Point2{0, plate.depth_mm}};
  const std::array<Point2, 4> pixels{Point2{40, 650}, Point2{865, 665}, Point2{845, 70},
                                     Point2{60, 45}};
  return Homography::from_points(corners, pixels);
}

}  // namespace countershade::testing
