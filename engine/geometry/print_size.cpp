#include "engine/geometry/print_size.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "engine/base/errors.h"

namespace countershade {
namespace {

using Rotation = std::array<std::array<double, 3>, 3>;

constexpr Rotation kIdentity{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
// (x, y, z) -> (x, -z, y): the file's +Y becomes the printer's +Z; a rotation, not a mirror.
constexpr Rotation kYUpToZUp{{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};

/// The fit scale is taken this much below the exact limit so that the placed float
/// coordinates stay inside the volume after rounding (0.2 um on 200 mm).
constexpr double kFitMargin = 1e-6;
/// A candidate orientation must beat the current one by this relative amount to replace it,
/// so ties keep the simpler (earlier) choice and the part is not turned for nothing.
constexpr double kImprovement = 1e-6;

Vec3d rotate(const Rotation& r, const Vec3d& p) {
  return {r[0][0] * p.x + r[0][1] * p.y + r[0][2] * p.z,
          r[1][0] * p.x + r[1][1] * p.y + r[1][2] * p.z,
          r[2][0] * p.x + r[2][1] * p.y + r[2][2] * p.z};
}

BoundingBox rotated_box(std::span<const Vec3d> points, const Rotation& r) {
  BoundingBox box{Vec3d(rotate(r, points[0])), Vec3d(rotate(r, points[0]))};
  for (const Vec3d& p : points) {
    const Vec3d q = rotate(r, p);
    for (int i = 0; i < 3; ++i) {
      box.min[i] = std::min(box.min[i], q[i]);
      box.max[i] = std::max(box.max[i], q[i]);
    }
  }
  return box;
}

/// Extent of the points along the unit direction d.
double width(std::span<const Vec3d> points, const Vec3d& d) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Vec3d& p : points) {
    const double s = dot(p, d);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  return hi - lo;
}

/// Two unit vectors completing d to a right-handed frame (u, w, d).
std::pair<Vec3d, Vec3d> tangent_frame(const Vec3d& d) {
  const Vec3d ref = std::abs(d.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  const Vec3d u = normalized(ref - d * dot(ref, d));
  return {u, cross(d, u)};
}

/// Rows x', y', z' = d with x' at angle yaw from u in the plane of (u, w): det = +1 always,
/// so the part is never mirrored (which would turn its faces inside out).
Rotation frame_rotation(const Vec3d& u, const Vec3d& w, const Vec3d& d, double yaw) {
  const Vec3d x = u * std::cos(yaw) + w * std::sin(yaw);
  const Vec3d y = cross(d, x);
  return {{{x.x, x.y, x.z}, {y.x, y.y, y.z}, {d.x, d.y, d.z}}};
}

/// Local pattern search on the sphere for the direction of least width: try the four
/// neighbours at the current step, move when one is better, halve the step otherwise.
Vec3d refine_direction(std::span<const Vec3d> points, Vec3d d, double step) {
  double best = width(points, d);
  while (step > 1e-5) {
    const auto [u, w] = tangent_frame(d);
    bool moved = false;
    for (const Vec3d& t : {u, -u, w, -w}) {
      const Vec3d candidate = normalized(d + t * std::tan(step));
      const double value = width(points, candidate);
      if (value < best * (1 - 1e-12)) {
        best = value, d = candidate, moved = true;
        break;
      }
    }
    if (!moved) step *= 0.5;
  }
  return d;
}

/// Directions in which the part is thinnest, best first: the principal axes, the coordinate
/// axes, and a Fibonacci set of 256 directions over the hemisphere, the best few of which
/// are refined by local search. The up axis comes first, so ties keep the part as it is.
std::vector<Vec3d> thin_directions(std::span<const Vec3d> points) {
  std::vector<Vec3d> seeds{{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};

  Vec3d mean;
  for (const Vec3d& p : points) mean += p;
  mean = mean / static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vec3d& p : points) {
    const Eigen::Vector3d q(p.x - mean.x, p.y - mean.y, p.z - mean.z);
    covariance += q * q.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(covariance);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d axis = pca.eigenvectors().col(i);
    seeds.push_back(normalized(Vec3d{axis.x(), axis.y(), axis.z()}));
  }

  constexpr int sampled = 256;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < sampled; ++i) {
    const double z = 1.0 - (i + 0.5) / sampled;  // upper hemisphere: d and -d are one width
    const double r = std::sqrt(1.0 - z * z);
    seeds.push_back({r * std::cos(golden * i), r * std::sin(golden * i), z});
  }

  std::vector<std::pair<double, Vec3d>> scored;
  scored.reserve(seeds.size());
  for (const Vec3d& d : seeds) scored.emplace_back(width(points, d), d);
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) {
    return a.first < b.first * (1 - kImprovement);
  });

  // Spacing of the Fibonacci set: each direction covers 2 pi / sampled steradians.
  const double spacing = std::sqrt(2.0 * std::numbers::pi / sampled);
  std::vector<std::pair<double, Vec3d>> refined;
  for (std::size_t i = 0; i < std::min<std::size_t>(6, scored.size()); ++i) {
    Vec3d d = refine_direction(points, scored[i].second, spacing);
    if (d.z < 0) d = -d;  // prefer keeping the part's up side up
    refined.emplace_back(width(points, d), d);
  }
  std::stable_sort(refined.begin(), refined.end(), [](const auto& a, const auto& b) {
    return a.first < b.first * (1 - kImprovement);
  });
  std::vector<Vec3d> result;
  result.reserve(refined.size());
  for (const auto& [w, d] : refined) result.push_back(d);
  return result;
}

double fit_scale(const Vec3d& extent, const BuildVolume& volume) {
  const double limit[3] = {volume.x_mm, volume.y_mm, volume.z_mm};
  double s = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i)
    if (extent[i] > 0) s = std::min(s, limit[i] / extent[i]);
  return s * (1.0 - kFitMargin);
}

/// The yaw about the up axis d that maximises score(yaw): 1 degree steps over half a turn,
/// then a local refinement. Yaw 0 wins ties.
template <typename Score>
double search_yaw(Score score) {
  double best_yaw = 0.0, best = score(0.0);
  for (int step = 1; step < 180; ++step) {
    const double yaw = step * std::numbers::pi / 180.0;
    const double value = score(yaw);
    if (value > best + kImprovement * std::abs(best)) best = value, best_yaw = yaw;
  }
  for (double delta = std::numbers::pi / 360.0; delta > 1e-5; delta *= 0.5)
    for (const double yaw : {best_yaw - delta, best_yaw + delta}) {
      const double value = score(yaw);
      if (value > best + 1e-12 * std::abs(best)) best = value, best_yaw = yaw;
    }
  return best_yaw;
}

/// Footprint orientations about the up axis d, in order of preference: the tidy one (the
/// footprint's thin side along X, so its long side runs along the longer Y axis), then the
/// one that leaves the largest fit scale (often diagonal). An upright part is offered
/// unturned first.
std::vector<Rotation> footprint_options(std::span<const Vec3d> points, const Vec3d& d,
                                        const BuildVolume& volume) {
  const bool upright = d.z > 1 - 1e-12;
  // A named pair, not a structured binding: lambdas capture bindings only from C++20 compilers
  // newer than clang 14 (which the fuzz build and clang-tidy use).
  const auto frame = upright ? std::pair{Vec3d{1, 0, 0}, Vec3d{0, 1, 0}} : tangent_frame(d);
  auto at = [&](double yaw) { return frame_rotation(frame.first, frame.second, d, yaw); };
  std::vector<Rotation> options;
  if (upright) options.push_back(kIdentity);
  options.push_back(
      at(search_yaw([&](double yaw) { return -rotated_box(points, at(yaw)).size().x; })));
  options.push_back(at(search_yaw(
      [&](double yaw) { return fit_scale(rotated_box(points, at(yaw)).size(), volume); })));
  return options;
}

/// The search runs on at most this many points (every k-th vertex); the final box is
/// always measured on all of them, so sampling can only cost optimality, never a misfit.
constexpr std::size_t kSearchPoints = 40000;

std::vector<Vec3d> search_sample(std::span<const Vec3f> positions) {
  const std::size_t stride = std::max<std::size_t>(1, positions.size() / kSearchPoints);
  std::vector<Vec3d> sample;
  for (std::size_t i = 0; i < positions.size(); i += stride) sample.emplace_back(positions[i]);
  return sample;
}

struct Sizing {
  double scale = 1.0;
  bool shrunk = false;
};

Sizing choose_scale(const Vec3d& extent, const SizeRequest& request, const BuildVolume& volume) {
  const double max_fit = fit_scale(extent, volume);
  if (request.height_mm) {
    if (!(extent.z > 0))
      throw ParamError("height_mm", "the part has no height in Z; give scale or fit instead");
    return {*request.height_mm / extent.z, false};
  }
  if (request.scale) return {*request.scale, false};
  if (request.fit) return {max_fit, false};
  if (!(extent.z > 0)) return {max_fit, false};
  const double s = request.default_height_mm / extent.z;
  return s > max_fit ? Sizing{max_fit, true} : Sizing{s, false};
}

/// The axis that overflows most, if any.
std::optional<DoesNotFitError> overflow(const Vec3d& size_mm, const BuildVolume& volume) {
  const double limit[3] = {volume.x_mm, volume.y_mm, volume.z_mm};
  int worst = -1;
  for (int i = 0; i < 3; ++i)
    if (size_mm[i] > limit[i] * (1 + 1e-9) &&
        (worst < 0 || size_mm[i] - limit[i] > size_mm[worst] - limit[worst]))
      worst = i;
  if (worst < 0) return std::nullopt;
  return DoesNotFitError("XYZ"[worst], size_mm[worst], limit[worst]);
}

void check_request(const SizeRequest& request, const BuildVolume& volume) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (request.height_mm && !positive(*request.height_mm))
    throw ParamError("height_mm", "must be a positive number of millimetres");
  if (request.scale && !positive(*request.scale))
    throw ParamError("scale", "must be a positive number of millimetres per input unit");
  if (request.height_mm && request.scale)
    throw ParamError("scale", "height_mm and scale are exclusive; give one");
  if (request.fit && (request.height_mm || request.scale))
    throw ParamError("fit", std::string("fit and ") + (request.height_mm ? "height_mm" : "scale") +
                                " are exclusive; give one");
  if (!positive(request.default_height_mm))
    throw ParamError("height_mm", "the default height must be positive");
  if (!positive(volume.x_mm) || !positive(volume.y_mm) || !positive(volume.z_mm))
    throw ParamError("volume", "build volume dimensions must be positive");
}

}  // namespace

Vec3f Placement::apply(const Vec3f& p) const {
  const Vec3d q = rotate(rotation, Vec3d(p)) * scale + translation;
  return Vec3f(q);
}

Vec3f Placement::apply_to_normal(const Vec3f& n) const {
  return Vec3f(rotate(rotation, Vec3d(n)));
}

BoundingBox bounding_box(std::span<const Vec3f> positions) {
  if (positions.empty()) return {};
  BoundingBox box{Vec3d(positions[0]), Vec3d(positions[0])};
  for (const Vec3f& p : positions)
    for (int i = 0; i < 3; ++i) {
      box.min[i] = std::min(box.min[i], static_cast<double>(p[i]));
      box.max[i] = std::max(box.max[i], static_cast<double>(p[i]));
    }
  return box;
}

Placement place_for_print(std::span<const Vec3f> positions, const SizeRequest& request,
                          const BuildVolume& volume) {
  check_request(request, volume);
  if (positions.empty()) throw InvalidMeshError("place_for_print: the mesh has no vertices");
  for (const Vec3f& p : positions)
    if (!is_finite(p)) throw InvalidMeshError("place_for_print: non-finite vertex coordinates");
  std::vector<Vec3d> all(positions.begin(), positions.end());

  // Candidate orientations, best first; with keep or y_up there is only the one.
  std::vector<std::vector<Rotation>> candidates;  // per up direction, its footprint options
  if (request.orient == Orientation::min_height) {
    const std::vector<Vec3d> sample = search_sample(positions);
    for (const Vec3d& d : thin_directions(sample))
      candidates.push_back(footprint_options(sample, d, volume));
  } else if (request.orient == Orientation::y_up) {
    candidates.push_back({kYUpToZUp});
  } else {
    candidates.push_back({kIdentity});
  }

  struct Option {
    Rotation rotation;
    BoundingBox box;
    Sizing sizing;
  };
  // The thinnest up direction in which the sized part fits, in its first fitting footprint;
  // when the size itself comes from the volume (fit, or the default shrunk to fit), the
  // footprint that allows the largest size. If nothing fits, the thinnest one reports.
  std::optional<DoesNotFitError> first_failure;
  for (const std::vector<Rotation>& footprints : candidates) {
    std::optional<Option> chosen;
    for (const Rotation& r : footprints) {
      Option option{r, rotated_box(all, r), {}};
      option.sizing = choose_scale(option.box.size(), request, volume);
      if (auto error = overflow(option.box.size() * option.sizing.scale, volume)) {
        if (!first_failure) first_failure = *error;
        continue;
      }
      const bool volume_sized = request.fit || option.sizing.shrunk;
      if (!chosen) {
        chosen = option;
        if (!volume_sized) break;
      } else if (option.sizing.scale > chosen->sizing.scale * (1 + kImprovement)) {
        chosen = option;
      }
    }
    if (!chosen) continue;
    Placement placement;
    placement.rotation = chosen->rotation;
    placement.scale = chosen->sizing.scale;
    placement.translation = -(chosen->box.min * chosen->sizing.scale);
    placement.box_mm = {Vec3d{}, chosen->box.size() * chosen->sizing.scale};
    placement.shrunk_to_fit = chosen->sizing.shrunk;
    return placement;
  }
  throw *first_failure;
}

}  // namespace countershade
