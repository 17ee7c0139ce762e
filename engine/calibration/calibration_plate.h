#pragma once
// The material calibration plate (issue 11): a printable slab whose top carries grooves and
// bumps of known widths and depths, a grey step wedge and four dark fiducial squares. Printed
// and photographed from above, its relief shows how much the material's scattering blurs the
// shading of geometry of each width (engine/calibration/radius_fit.h); the wedge gives the
// photo's tone curve and the fiducials its registration.
//
// Coordinates are the plate's, in millimetres: x along its width, y along its depth, z up,
// the flat top at z = 0 and the bottom at -thickness. Seen from above with +y up, the wedge
// runs along the bottom edge (albedo rising to the right), the bumps above it and the grooves
// along the top edge; fiducials sit in the four corners. Every length scales with width_mm
// (70 mm: features 0.5 to 5 mm wide).
//
// A feature's cross-section is a raised cosine, z = -/+ depth (1 + cos(2 pi (x - centre) /
// width)) / 2 over |x - centre| < width / 2, of depth 0.2 x width for every width, so that all
// features have the same shape and the opaque shading (ambient occlusion) of each is the same
// up to scale: only scattering, which has an absolute size, tells them apart. Shallow on
// purpose: like a sine of amplitude 0.1 x its period, near the slabs (0.05) on which the
// engine's convexity glow was fitted; features half as deep as wide glow in a path tracer far
// beyond what that linear model predicts (tests/fidelity/README.md, calibration). Along y each
// feature has its full depth over [y0, y1] and tapers smoothly to the flat top over
// taper_mm beyond.

#include <array>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/mesh.h"

namespace countershade {

struct PlateFeature {
  enum class Kind { groove, bump };
  Kind kind = Kind::groove;
  double width_mm = 0;          // full width at the flat top
  double depth_mm = 0;          // of a groove below the top, of a bump above it
  double centre_x_mm = 0;       // the feature's axis, along y
  double y0_mm = 0, y1_mm = 0;  // the full-depth part
  double taper_mm = 0;          // beyond y0 and y1, down to the flat top
  double cell_half_mm = 0;      // half the flat-bordered cell around it, for reading its profile
};

/// An axis-aligned rectangle of the top, [x0, x1] x [y0, y1] in mm.
struct PlateRect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double centre_x() const { return (x0 + x1) / 2; }
  double centre_y() const { return (y0 + y1) / 2; }
  bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

struct WedgeStep {
  float albedo = 0;  // linear reflectance printed on this step
  PlateRect area;
};

struct CalibrationPlate {
  double width_mm = 70, depth_mm = 50, thickness_mm = 4;
  float base_albedo = 0.7f;      // the plate's colour outside the wedge and fiducials
  float fiducial_albedo = 0.0f;  // the corner squares
  std::vector<PlateFeature> features;
  std::vector<WedgeStep> wedge;  // albedo strictly increasing
  /// Bottom-left, bottom-right, top-right, top-left (counter-clockwise seen from above).
  std::array<PlateRect, 4> fiducials;
};

struct PlateOptions {
  /// The plate's width in mm; every length scales with it. 50 .. 200 (the Z450's tray).
  double width_mm = 70;
};

/// The plate's layout. Throws ParamError("size_mm") for a width out of range.
CalibrationPlate calibration_plate(const PlateOptions& options = {});

/// Height of the top surface at (x, y), in mm (0 on the flat).
double plate_height_mm(const CalibrationPlate& plate, double x_mm, double y_mm);

/// The albedo printed at (x, y) of the top.
float plate_albedo(const CalibrationPlate& plate, double x_mm, double y_mm);

/// The plate's top as a height-field grid: vertex (column c, row r) at index r * xs.size() + c,
/// at (xs[c], ys[r], plate_height_mm). Columns are dense across the features (a twentieth of a
/// feature's width) and at every edge of the wedge and fiducials, sparse on the flat.
struct PlateTop {
  std::vector<double> xs, ys;
  TriangleMesh mesh;  // the top alone, open, in mm
  std::vector<Color3f> colors;
  std::size_t index(std::size_t column, std::size_t row) const { return row * xs.size() + column; }
};
PlateTop plate_top(const CalibrationPlate& plate);

/// The printable plate: the top, side walls and a flat bottom, closed and consistently
/// oriented (outward normals), with per-vertex colours (the walls and bottom in base_albedo).
struct PlateMesh {
  TriangleMesh mesh;
  std::vector<Color3f> colors;
};
PlateMesh plate_mesh(const CalibrationPlate& plate);

}  // namespace countershade
