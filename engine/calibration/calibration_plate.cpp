#include "engine/calibration/calibration_plate.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "engine/base/errors.h"

namespace countershade {
namespace {

// The layout at the reference width; calibration_plate() scales every length by width / 70.
constexpr double kReferenceWidthMm = 70;
constexpr double kFeatureWidthsMm[] = {0.5, 0.8, 1.2, 2.0, 3.0, 5.0};
constexpr double kDepthPerWidth = 0.2;
constexpr float kWedgeAlbedos[] = {0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f};

/// The flat border on each side of a feature: wide enough to read the flat level beside it and
/// to keep its neighbours' occlusion away.
double flat_border_mm(double width_mm) {
  return std::max(2.0, 0.8 * width_mm);
}

/// Lays out one row of features centred between x0 and x1, equal gaps between their cells.
void add_row(CalibrationPlate& plate, PlateFeature::Kind kind, double scale, double y0, double y1) {
  double cells = 0;
  for (double w : kFeatureWidthsMm) cells += w + 2 * flat_border_mm(w);
  const double x0 = 9, x1 = 61;
  const double gap = (x1 - x0 - cells) / (std::size(kFeatureWidthsMm) + 1);
  double x = x0 + gap;
  for (double w : kFeatureWidthsMm) {
    const double half_cell = w / 2 + flat_border_mm(w);
    PlateFeature f;
    f.kind = kind;
    f.width_mm = w * scale;
    f.depth_mm = kDepthPerWidth * w * scale;
    f.centre_x_mm = (x + half_cell) * scale;
    f.y0_mm = y0 * scale;
    f.y1_mm = y1 * scale;
    f.taper_mm = 2 * scale;
    f.cell_half_mm = half_cell * scale;
    plate.features.push_back(f);
    x += 2 * half_cell + gap;
  }
}

double raised_cosine(double t) {  // 1 at t = 0, 0 at |t| >= 1/2, smooth
  return std::abs(t) >= 0.5 ? 0.0 : 0.5 * (1 + std::cos(2 * std::numbers::pi * t));
}

/// The feature's depth factor along y: 1 over [y0, y1], a half cosine to 0 over the taper.
double taper(const PlateFeature& f, double y) {
  double outside = 0;
  if (y < f.y0_mm) outside = f.y0_mm - y;
  if (y > f.y1_mm) outside = y - f.y1_mm;
  if (outside >= f.taper_mm) return 0;
  return 0.5 * (1 + std::cos(std::numbers::pi * outside / f.taper_mm));
}

/// Sorted, de-duplicated breakpoints, each interval subdivided at the spacing `spacing(mid)`.
std::vector<double> subdivide(std::vector<double> breaks, const auto& spacing) {
  std::sort(breaks.begin(), breaks.end());
  std::vector<double> out;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double a = breaks[i], b = breaks[i + 1];
    if (b - a < 1e-9) continue;
    const double h = spacing((a + b) / 2);
    const int n = std::max(1, static_cast<int>(std::ceil((b - a) / h - 1e-9)));
    for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * k / n);
  }
  out.push_back(breaks.back());
  return out;
}

}  // namespace

CalibrationPlate calibration_plate(const PlateOptions& options) {
  if (!(options.width_mm >= 50 && options.width_mm <= 200))
    throw ParamError("size_mm", "the plate's width must be 50 .. 200 mm, not " +
                                    std::to_string(options.width_mm));
  const double s = options.width_mm / kReferenceWidthMm;
  CalibrationPlate plate;
  plate.width_mm = 70 * s;
  plate.depth_mm = 50 * s;
  plate.thickness_mm = 4 * s;
  add_row(plate, PlateFeature::Kind::bump, s, 17, 28);
  add_row(plate, PlateFeature::Kind::groove, s, 35, 46);
  const double step = 52.0 / std::size(kWedgeAlbedos);
  for (std::size_t i = 0; i < std::size(kWedgeAlbedos); ++i) {
    const double x = 9 + step * static_cast<double>(i);
    plate.wedge.push_back({kWedgeAlbedos[i], {x * s, 2.5 * s, (x + step) * s, 11.5 * s}});
  }
  plate.fiducials = {PlateRect{2 * s, 2 * s, 7 * s, 7 * s}, PlateRect{63 * s, 2 * s, 68 * s, 7 * s},
                     PlateRect{63 * s, 43 * s, 68 * s, 48 * s},
                     PlateRect{2 * s, 43 * s, 7 * s, 48 * s}};
  return plate;
}

double plate_height_mm(const CalibrationPlate& plate, double x_mm, double y_mm) {
  // Features never overlap (each row's cells are apart, the rows' tapers too): a sum is exact.
  double height = 0;
  for (const PlateFeature& f : plate.features) {
    const double z =
        f.depth_mm * raised_cosine((x_mm - f.centre_x_mm) / f.width_mm) * taper(f, y_mm);
    height += f.kind == PlateFeature::Kind::groove ? -z : z;
  }
  return height;
}

float plate_albedo(const CalibrationPlate& plate, double x_mm, double y_mm) {
  for (const PlateRect& r : plate.fiducials)
    if (r.contains(x_mm, y_mm)) return plate.fiducial_albedo;
  for (const WedgeStep& step : plate.wedge)
    if (step.area.contains(x_mm, y_mm)) return step.albedo;
  return plate.base_albedo;
}

PlateTop plate_top(const CalibrationPlate& plate) {
  const double s = plate.width_mm / kReferenceWidthMm;
  const double coarse = 0.25 * s;
  std::vector<double> xb{0, plate.width_mm}, yb{0, plate.depth_mm};
  for (const PlateRect& r : plate.fiducials) {
    xb.insert(xb.end(), {r.x0, r.x1});
    yb.insert(yb.end(), {r.y0, r.y1});
  }
  for (const WedgeStep& step : plate.wedge) {
    xb.insert(xb.end(), {step.area.x0, step.area.x1});
    yb.insert(yb.end(), {step.area.y0, step.area.y1});
  }
  // Dense columns across each feature and a margin beside it, with its centre and edges on
  // columns so that the mesh holds its exact depth and width.
  const double margin = 0.5 * s;
  for (const PlateFeature& f : plate.features) {
    const double half = f.width_mm / 2;
    xb.insert(xb.end(), {f.centre_x_mm - half - margin, f.centre_x_mm - half, f.centre_x_mm,
                         f.centre_x_mm + half, f.centre_x_mm + half + margin});
    yb.insert(yb.end(), {f.y0_mm - f.taper_mm, f.y0_mm, f.y1_mm, f.y1_mm + f.taper_mm});
  }
  PlateTop top;
  top.xs = subdivide(xb, [&](double x) {
    for (const PlateFeature& f : plate.features)
      if (std::abs(x - f.centre_x_mm) < f.width_mm / 2 + margin) return f.width_mm / 20;
    return coarse;
  });
  top.ys = subdivide(yb, [&](double y) {
    for (const PlateFeature& f : plate.features)
      if ((y > f.y0_mm - f.taper_mm && y < f.y0_mm) || (y > f.y1_mm && y < f.y1_mm + f.taper_mm))
        return coarse;
    return 2 * coarse;
  });
  const std::size_t columns = top.xs.size(), rows = top.ys.size();
  top.mesh.positions.reserve(columns * rows);
  for (double y : top.ys) {
    for (double x : top.xs) {
      top.mesh.positions.push_back({static_cast<float>(x), static_cast<float>(y),
                                    static_cast<float>(plate_height_mm(plate, x, y))});
      const float a = plate_albedo(plate, x, y);
      top.colors.push_back({a, a, a});
    }
  }
  // Counter-clockwise seen from above: normals up.
  for (std::size_t r = 0; r + 1 < rows; ++r) {
    for (std::size_t c = 0; c + 1 < columns; ++c) {
      const auto v00 = static_cast<std::uint32_t>(top.index(c, r));
      const auto v10 = static_cast<std::uint32_t>(top.index(c + 1, r));
      const auto v01 = static_cast<std::uint32_t>(top.index(c, r + 1));
      const auto v11 = static_cast<std::uint32_t>(top.index(c + 1, r + 1));
      top.mesh.triangles.push_back({v00, v10, v11});
      top.mesh.triangles.push_back({v00, v11, v01});
    }
  }
  return top;
}

PlateMesh plate_mesh(const CalibrationPlate& plate) {
  PlateTop top = plate_top(plate);
  const std::size_t columns = top.xs.size(), rows = top.ys.size();
  const auto n = static_cast<std::uint32_t>(top.mesh.vertex_count());
  PlateMesh out;
  out.mesh = top.mesh;
  out.colors = top.colors;
  // The bottom: the same grid, flat at -thickness, facing down.
  const Color3f base{plate.base_albedo, plate.base_albedo, plate.base_albedo};
  for (std::uint32_t v = 0; v < n; ++v) {
    const Vec3f& p = top.mesh.positions[v];
    out.mesh.positions.push_back({p.x, p.y, static_cast<float>(-plate.thickness_mm)});
    out.colors.push_back(base);
  }
  for (const Triangle& t : top.mesh.triangles)
    out.mesh.triangles.push_back({t[0] + n, t[2] + n, t[1] + n});
  // The walls: the top's boundary walked counter-clockwise seen from above, each edge a → b
  // joined to its copy on the bottom so that the wall faces outwards.
  std::vector<std::uint32_t> loop;
  const auto at = [&](std::size_t c, std::size_t r) {
    return static_cast<std::uint32_t>(top.index(c, r));
  };
  for (std::size_t c = 0; c + 1 < columns; ++c) loop.push_back(at(c, 0));
  for (std::size_t r = 0; r + 1 < rows; ++r) loop.push_back(at(columns - 1, r));
  for (std::size_t c = columns - 1; c > 0; --c) loop.push_back(at(c, rows - 1));
  for (std::size_t r = rows - 1; r > 0; --r) loop.push_back(at(0, r));
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const std::uint32_t a = loop[i], b = loop[(i + 1) % loop.size()];
    out.mesh.triangles.push_back({a, a + n, b + n});
    out.mesh.triangles.push_back({a, b + n, b});
  }
  return out;
}

}  // namespace countershade
