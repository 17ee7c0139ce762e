#pragma once
// A photo of the printed calibration plate, registered and linearised. The photo must show the
// whole plate from above (a phone photo a little off the vertical, or a flatbed scan), upright
// within a quarter turn either way: the four corner fiducials give a homography from the plate's
// millimetres to the photo's pixels, and of their four cyclic orders the one under which the
// grey wedge reads brighter step after step is taken (so a photo turned by any quarter turn
// still registers; a mirrored one does not).
//
// Linearisation: each wedge step's mean colour is decoded as sRGB and turned into Rec. 709
// luminance Y; the wedge's known albedos a then fit a power law a = gain x Y^exponent (least
// squares on the logarithms). An sRGB photo gives exponent 1, a linear one (or another tone
// curve) a different exponent, and a darker or brighter exposure only a different gain. The
// photo's values are then in albedo units: a flat part of the plate reads its albedo times its
// relative irradiance.

#include <array>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/base/image.h"
#include "engine/calibration/calibration_plate.h"
#include "engine/calibration/homography.h"

namespace countershade {

/// The photo cannot be used: no fiducials, a wedge that does not rise, clipped exposure. The
/// message says what was found and where (pixel positions, wedge readings).
class PhotoError : public Error {
 public:
  using Error::Error;
};

struct WedgeReading {
  float albedo = 0;      // printed
  double luminance = 0;  // the photo's decoded Rec. 709 luminance, 0 .. 1
};

struct ToneCurve {
  double gain = 1, exponent = 1;
  double rms_log_error = 0;  // of the power law over the wedge, in natural-log units
  std::vector<WedgeReading> wedge;
  /// Albedo units of a decoded luminance.
  double linear(double luminance) const;
};

struct PlatePhoto {
  Image image;
  Homography plate_to_image;  // plate mm -> pixel (x right, y down, pixel centres at integers)
  std::array<Point2, 4> fiducials_px;  // in the plate's order (bottom-left, ... top-left)
  ToneCurve tone;
  /// Linear luminance (albedo units) at a point of the plate, bilinear between pixels.
  double sample(double x_mm, double y_mm) const;
  /// The size of one pixel on the plate near (x, y), in mm.
  double mm_per_px(double x_mm, double y_mm) const;
};

/// Finds the fiducials, registers and linearises. `what` names the photo in errors.
PlatePhoto register_plate_photo(Image image, const CalibrationPlate& plate,
                                const std::string& what = "photo");

/// sRGB decoding of one 0 .. 1 channel value.
double srgb_to_linear(double encoded);
/// sRGB encoding of one linear 0 .. 1 value.
double linear_to_srgb(double linear);

}  // namespace countershade
