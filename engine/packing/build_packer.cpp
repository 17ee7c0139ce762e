#include "engine/packing/build_packer.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <deque>
#include <exception>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <tuple>

#include "engine/base/thread_budget.h"
#include "engine/packing/voxel_grid.h"

namespace countershade {
namespace {

// One turn of one part, as the search needs it.
struct PartShape {
  int rotation_deg = 0;
  Vec3d size_mm;
  int nx = 0, ny = 0;                // footprint of the solid, in voxels
  int margin_nx = 0, margin_ny = 0;  // and of its margin (2 r more)
  struct Column {
    int i, j, z;
  };
  std::vector<Column> margin_bottoms;  // per column of the grown grid (origin -r): lowest voxel
  std::vector<Column> solid_tops;      // per column of the solid: one past its highest voxel
  std::vector<std::uint8_t> solid;     // the voxels, to tell turns that look the same
  long long underside_waste = 0;       // waste_under on the empty bed, at z = 0

  bool same_solid(const PartShape& o) const {
    return nx == o.nx && ny == o.ny && norm(size_mm - o.size_mm) < 1e-9 && solid == o.solid;
  }
};

PartShape shape_of(const TriangleMesh& turned_mesh, int rotation_deg, double voxel_mm,
                   double gap_voxels, double* volume_mm3) {
  const VoxelGrid solid = voxelize_solid(turned_mesh, voxel_mm);
  const VoxelGrid margin = gap_margin(solid, gap_voxels);
  PartShape shape;
  shape.rotation_deg = rotation_deg;
  shape.size_mm = bounding_box(turned_mesh.positions).size();
  shape.nx = solid.nx;
  shape.ny = solid.ny;
  shape.margin_nx = margin.nx;
  shape.margin_ny = margin.ny;
  shape.solid = solid.filled;
  for (int j = 0; j < solid.ny; ++j)
    for (int i = 0; i < solid.nx; ++i)
      for (int z = solid.nz - 1; z >= 0; --z)
        if (solid.at(i, j, z)) {
          shape.solid_tops.push_back({i, j, z + 1});
          break;
        }
  for (int j = 0; j < margin.ny; ++j)
    for (int i = 0; i < margin.nx; ++i)
      for (int z = 0; z < margin.nz; ++z)
        if (margin.at(i, j, z)) {
          shape.margin_bottoms.push_back({i, j, z});
          shape.underside_waste += z;
          break;
        }
  if (volume_mm3) *volume_mm3 = static_cast<double>(solid.count()) * std::pow(voxel_mm, 3);
  return shape;
}

struct Candidate {
  double top_mm;    // of the part
  long long waste;  // empty voxels closed off under the part's margin (waste_under)
  double bed_area_mm2;
  int z, y, x;
  const PartShape* shape;
  auto key() const { return std::tie(top_mm, waste, bed_area_mm2, z, y, x); }
};

// A build being filled: the heightmap of its bed and what it holds so far.
class BuildState {
 public:
  BuildState(const PackOptions& options, int margin_voxels)
      : voxel_mm_(options.voxel_mm),
        height_limit_mm_(options.printer.volume.z_mm),
        bed_x_(static_cast<int>(std::floor(options.printer.volume.x_mm / options.voxel_mm + 1e-9))),
        bed_y_(static_cast<int>(std::floor(options.printer.volume.y_mm / options.voxel_mm + 1e-9))),
        wall_(static_cast<int>(std::ceil(options.gap_mm / options.voxel_mm - 1e-9))),
        margin_(margin_voxels),
        heights_(static_cast<std::size_t>(bed_x_) * static_cast<std::size_t>(bed_y_),
                 -margin_voxels) {}

  /// The best place for this shape in this build, if any.
  std::optional<Candidate> best_place(const PartShape& shape) const {
    // Where the margin's whole footprint is empty bed the part stands on the bed; the window
    // maximum of the heightmap tells that at once for every position.
    if (shape.nx + 2 * wall_ > bed_x_ || shape.ny + 2 * wall_ > bed_y_) return std::nullopt;
    const int span_x = bed_x_ + 2 * margin_ - shape.margin_nx + 1;
    const std::vector<int> highest = window_max(shape.margin_nx, shape.margin_ny);
    std::optional<Candidate> best;
    for (int y = wall_; y + shape.ny + wall_ <= bed_y_; ++y)
      for (int x = wall_; x + shape.nx + wall_ <= bed_x_; ++x) {
        std::optional<int> z = 0;
        long long waste = shape.underside_waste;
        if (highest[static_cast<std::size_t>(y) * span_x + x] > -margin_) {
          z = lowest_z(shape, x, y, best ? best->top_mm : height_limit_mm_);
          if (!z) continue;
          waste = waste_under(shape, x, y, *z);
        }
        const double top_mm = *z * voxel_mm_ + shape.size_mm.z;
        if (top_mm > height_limit_mm_ + 1e-9) continue;
        Candidate c{top_mm, waste, bed_area_with(shape, x, y), *z, y, x, &shape};
        if (!best || c.key() < best->key()) best = c;
      }
    return best;
  }

  void place(std::size_t part, const Candidate& c, double volume_mm3) {
    const PartShape& shape = *c.shape;
    for (const PartShape::Column& col : shape.solid_tops) {
      int& h = heights_[cell(c.x + col.i, c.y + col.j)];
      h = std::max(h, c.z + col.z);
    }
    build_.placements.push_back({.part = part,
                                 .rotation_deg = shape.rotation_deg,
                                 .offset_mm = {c.x * voxel_mm_, c.y * voxel_mm_, c.z * voxel_mm_},
                                 .size_mm = shape.size_mm});
    build_.height_mm = std::max(build_.height_mm, c.top_mm);
    build_.parts_volume_mm3 += volume_mm3;
    const Vec3d lo{c.x * voxel_mm_, c.y * voxel_mm_, 0};
    const Vec3d hi = lo + Vec3d{shape.size_mm.x, shape.size_mm.y, 0};
    footprint_lo_ = build_.placements.size() == 1 ? lo
                                                  : Vec3d{std::min(footprint_lo_.x, lo.x),
                                                          std::min(footprint_lo_.y, lo.y), 0};
    footprint_hi_ = build_.placements.size() == 1 ? hi
                                                  : Vec3d{std::max(footprint_hi_.x, hi.x),
                                                          std::max(footprint_hi_.y, hi.y), 0};
    build_.bed_x_mm = footprint_hi_.x - footprint_lo_.x;
    build_.bed_y_mm = footprint_hi_.y - footprint_lo_.y;
  }

  const PackedBuild& build() const { return build_; }

 private:
  std::size_t cell(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(bed_x_) +
           static_cast<std::size_t>(x);
  }

  // The lowest voxel layer for the solid's origin at column (x, y) at which the margin clears
  // everything placed; nothing when that would already put the top above limit_mm.
  std::optional<int> lowest_z(const PartShape& shape, int x, int y, double limit_mm) const {
    const int limit_z =
        static_cast<int>(std::floor((limit_mm - shape.size_mm.z) / voxel_mm_ + 1e-9));
    int z = 0;
    for (const PartShape::Column& col : shape.margin_bottoms) {
      const int bx = x - margin_ + col.i, by = y - margin_ + col.j;
      if (bx < 0 || by < 0 || bx >= bed_x_ || by >= bed_y_) continue;
      z = std::max(z, heights_[cell(bx, by)] + margin_ - col.z);
      if (z > limit_z) return std::nullopt;
    }
    return z;
  }

  // The empty voxels between what is placed (or the bed) and the margin's underside, with the
  // solid's origin at (x, y, z): space that nothing can use once the part is there, since
  // nothing goes under a part. Columns of the margin beyond the bed's edge do not count.
  long long waste_under(const PartShape& shape, int x, int y, int z) const {
    long long waste = 0;
    for (const PartShape::Column& col : shape.margin_bottoms) {
      const int bx = x - margin_ + col.i, by = y - margin_ + col.j;
      if (bx < 0 || by < 0 || bx >= bed_x_ || by >= bed_y_) continue;
      waste += z + col.z - margin_ - heights_[cell(bx, by)];
    }
    return waste;
  }

  // The maximum of the heightmap over every w x h window of the bed padded by the margin (the
  // padding is empty bed), indexed by the window's corner in padded columns, which is the
  // solid's origin in bed columns. Sliding maxima along rows, then along columns.
  std::vector<int> window_max(int w, int h) const {
    const int px = bed_x_ + 2 * margin_, py = bed_y_ + 2 * margin_;
    const int sx = px - w + 1, sy = py - h + 1;
    std::vector<int> rows(static_cast<std::size_t>(sx) * py, -margin_);
    std::vector<int> line(std::max(px, py));
    std::vector<int> out(line.size());
    for (int y = 0; y < py; ++y) {
      for (int x = 0; x < px; ++x) {
        const int bx = x - margin_, by = y - margin_;
        line[x] =
            (bx < 0 || by < 0 || bx >= bed_x_ || by >= bed_y_) ? -margin_ : heights_[cell(bx, by)];
      }
      sliding_max(line, px, w, out);
      std::copy_n(out.begin(), sx, rows.begin() + static_cast<std::ptrdiff_t>(y) * sx);
    }
    std::vector<int> result(static_cast<std::size_t>(sx) * sy);
    for (int x = 0; x < sx; ++x) {
      for (int y = 0; y < py; ++y) line[y] = rows[static_cast<std::size_t>(y) * sx + x];
      sliding_max(line, py, h, out);
      for (int y = 0; y < sy; ++y) result[static_cast<std::size_t>(y) * sx + x] = out[y];
    }
    return result;
  }

  // out[i] = max(in[i .. i + w)) for i in [0, n - w], with a monotone queue of indices.
  static void sliding_max(const std::vector<int>& in, int n, int w, std::vector<int>& out) {
    std::deque<int> queue;
    for (int i = 0; i < n; ++i) {
      while (!queue.empty() && in[queue.back()] <= in[i]) queue.pop_back();
      queue.push_back(i);
      if (queue.front() <= i - w) queue.pop_front();
      if (i >= w - 1) out[i - w + 1] = in[queue.front()];
    }
  }

  double bed_area_with(const PartShape& shape, int x, int y) const {
    const Vec3d lo{x * voxel_mm_, y * voxel_mm_, 0};
    const Vec3d hi = lo + Vec3d{shape.size_mm.x, shape.size_mm.y, 0};
    if (build_.placements.empty()) return (hi.x - lo.x) * (hi.y - lo.y);
    return (std::max(hi.x, footprint_hi_.x) - std::min(lo.x, footprint_lo_.x)) *
           (std::max(hi.y, footprint_hi_.y) - std::min(lo.y, footprint_lo_.y));
  }

  double voxel_mm_, height_limit_mm_;
  int bed_x_, bed_y_, wall_, margin_;
  // Per bed column: one past the highest solid voxel placed there; the empty bed is -margin, so
  // a margin may reach below the bed while the solid stands on it.
  std::vector<int> heights_;
  PackedBuild build_;
  Vec3d footprint_lo_, footprint_hi_;
};

void check_options(const PackOptions& options) {
  if (!(options.gap_mm >= 0 && options.gap_mm <= 20))
    throw ParamError("gap_mm", "must be between 0 and 20 mm");
  if (!(options.voxel_mm > 0 && options.voxel_mm <= 1))
    throw ParamError("voxel_mm", "must be more than 0 and at most 1 mm");
  const int step = options.free_step_deg;
  if (options.rotation == PackOptions::Rotation::free &&
      !(step >= 1 && step <= 45 && 90 % step == 0))
    throw ParamError("rotate_step_deg", "must divide 90 degrees, from 1 to 45 (" +
                                            std::to_string(step) + " does not)");
  const BuildVolume& v = options.printer.volume;
  if (!(v.x_mm > 0 && v.y_mm > 0 && v.z_mm > 0))
    throw ParamError("volume", "every side of the build volume must be positive");
}

}  // namespace

std::string_view rotation_name(PackOptions::Rotation rotation) {
  switch (rotation) {
    case PackOptions::Rotation::none:
      return "none";
    case PackOptions::Rotation::quarter:
      return "quarter";
    case PackOptions::Rotation::free:
      return "free";
  }
  return "none";
}

std::optional<PackOptions::Rotation> rotation_from_name(std::string_view name) {
  for (const auto r :
       {PackOptions::Rotation::none, PackOptions::Rotation::quarter, PackOptions::Rotation::free})
    if (name == rotation_name(r)) return r;
  return std::nullopt;
}

std::vector<int> allowed_turns_deg(const PackOptions& options) {
  switch (options.rotation) {
    case PackOptions::Rotation::none:
      return {0};
    case PackOptions::Rotation::quarter:
      return {0, 90, 180, 270};
    case PackOptions::Rotation::free:
      break;
  }
  std::vector<int> turns;
  for (int deg = 0; deg < 360; deg += std::max(options.free_step_deg, 1)) turns.push_back(deg);
  return turns;
}

PartDoesNotFitError::PartDoesNotFitError(std::size_t part, const std::string& name,
                                         const Vec3d& size_mm, const BuildVolume& volume)
    : Error([&] {
        std::ostringstream out;
        out.precision(4);
        out << "part " << part + 1 << " (" << name << ", " << size_mm.x << " x " << size_mm.y
            << " x " << size_mm.z << " mm) does not fit the " << volume.x_mm << " x " << volume.y_mm
            << " x " << volume.z_mm << " mm build volume with its gap in any allowed turn";
        return out.str();
      }()),
      part_(part) {}

void require_box_fits(std::size_t part, const std::string& name, const Vec3d& size_mm,
                      const PackOptions& options) {
  const BuildVolume& v = options.printer.volume;
  const double wall_mm = 2 * options.gap_mm;
  const bool straight = size_mm.x + wall_mm <= v.x_mm && size_mm.y + wall_mm <= v.y_mm;
  const bool turned = options.rotation != PackOptions::Rotation::none &&
                      size_mm.y + wall_mm <= v.x_mm && size_mm.x + wall_mm <= v.y_mm;
  if ((straight || turned) && size_mm.z <= v.z_mm) return;
  throw PartDoesNotFitError(part, name, size_mm, v);
}

namespace {

// How many part orders pack_builds tries (see there).
constexpr std::size_t kOrders = 4;

// The parts placed one by one in the order given, each in the first build where it fits (a
// new build when none does).
std::vector<BuildState> place_in_order(std::span<const PackPart> parts,
                                       const std::vector<std::vector<PartShape>>& shapes,
                                       const std::vector<double>& volume_mm3,
                                       const std::vector<std::size_t>& order,
                                       const PackOptions& options, int margin_voxels,
                                       StageProgress& progress) {
  std::vector<BuildState> builds;
  for (const std::size_t p : order) {
    bool placed = false;
    for (std::size_t b = 0; b <= builds.size() && !placed; ++b) {
      if (b == builds.size()) builds.emplace_back(options, margin_voxels);
      std::optional<Candidate> best;
      for (const PartShape& shape : shapes[p]) {
        const std::optional<Candidate> c = builds[b].best_place(shape);
        if (c && (!best || c->key() < best->key())) best = c;
      }
      if (best) {
        builds[b].place(p, *best, volume_mm3[p]);
        placed = true;
      } else if (builds[b].build().placements.empty()) {
        throw PartDoesNotFitError(p, parts[p].name, shapes[p].front().size_mm,
                                  options.printer.volume);
      }
    }
    progress.advance(1);
  }
  return builds;
}

}  // namespace

PackResult pack_builds(std::span<const PackPart> parts, const PackOptions& options,
                       const RunControl& control) {
  check_options(options);
  PackResult result;
  result.voxel_mm = options.voxel_mm;
  // Each part keeps out of the others' margins: voxel boxes at least the gap apart, so the
  // surfaces inside them are too.
  const double gap_voxels = options.gap_mm / options.voxel_mm;
  const int margin_voxels = gap_margin_extent(gap_voxels);
  result.margin_mm = margin_voxels * options.voxel_mm;

  StageProgress progress(control, Stage::packing, parts.size() * (1 + kOrders));
  std::vector<std::vector<PartShape>> shapes(parts.size());
  std::vector<double> volume_mm3(parts.size(), 0);
  const std::vector<int> turns = allowed_turns_deg(options);
  for (std::size_t p = 0; p < parts.size(); ++p) {
    for (const int deg : turns) {
      PartShape shape = shape_of(turn_about_z(parts[p].mesh_mm, deg), deg, options.voxel_mm,
                                 gap_voxels, deg == 0 ? &volume_mm3[p] : nullptr);
      // A turn that gives a shape already tried (a cube's four, a box's two) is tried once.
      const bool seen = std::any_of(shapes[p].begin(), shapes[p].end(),
                                    [&](const PartShape& s) { return s.same_solid(shape); });
      if (!seen) shapes[p].push_back(std::move(shape));
    }
    progress.advance(1);
  }

  // Greedy placement depends on the order the parts come in, and no one order is best for
  // every mix, so a few are tried (in parallel) and the packing with the fewest builds, then
  // the lowest total height, is kept; the first order wins ties, so a run is reproducible and
  // never worse than with that order alone. Taller parts first, then larger ones: on the
  // benchmark's mixes 8 to 14 % lower than the largest by volume first (the tall ones stand
  // on the bed, the rest fill in beside and above them). Then the same by heights rounded to
  // 5, 8 and 10 mm, footprints first within a band: the parts of one band stand side by side
  // in a level layer. Each alone packs some mixes 2 to 6 % lower than tallest first and others
  // higher (pack_bench, README).
  const auto footprint = [&](std::size_t p) {
    const Vec3d s = shapes[p].front().size_mm;
    return s.x * s.y;
  };
  const auto height = [&](std::size_t p) { return shapes[p].front().size_mm.z; };
  std::vector<std::vector<std::size_t>> orders;
  const auto add_order = [&](auto key) {
    std::vector<std::size_t> order(parts.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return key(a) > key(b); });
    orders.push_back(std::move(order));
  };
  add_order([&](std::size_t p) { return std::pair(height(p), volume_mm3[p]); });
  for (const double band_mm : {5.0, 8.0, 10.0})
    add_order([&, band_mm](std::size_t p) {
      return std::pair(std::floor(height(p) / band_mm), footprint(p));
    });

  assert(orders.size() == kOrders);
  std::vector<std::vector<BuildState>> packings(orders.size());
  std::vector<std::exception_ptr> failures(orders.size());
  with_thread_budget(control.threads, [&] {
    tbb::parallel_for(std::size_t{0}, orders.size(), [&](std::size_t k) {
      try {
        packings[k] =
            place_in_order(parts, shapes, volume_mm3, orders[k], options, margin_voxels, progress);
      } catch (...) {
        failures[k] = std::current_exception();
      }
    });
  });
  for (const std::exception_ptr& failure : failures)
    if (failure) std::rethrow_exception(failure);
  const auto score = [](const std::vector<BuildState>& builds) {
    double total_mm = 0;
    for (const BuildState& b : builds) total_mm += b.build().height_mm;
    return std::pair(builds.size(), total_mm);
  };
  std::size_t best = 0;
  for (std::size_t k = 1; k < packings.size(); ++k)
    if (score(packings[k]) < score(packings[best])) best = k;
  const std::vector<BuildState>& builds = packings[best];
  progress.finish();
  for (const BuildState& b : builds) result.builds.push_back(b.build());
  return result;
}

TriangleMesh placed_part(const TriangleMesh& mesh_mm, const PartPlacement& placement) {
  TriangleMesh out = turn_about_z(mesh_mm, placement.rotation_deg);
  for (Vec3f& p : out.positions) p = Vec3f(Vec3d(p) + placement.offset_mm);
  return out;
}

}  // namespace countershade
