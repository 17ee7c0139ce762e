#include "engine/packing/voxel_grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/geometry/print_size.h"

namespace countershade {
namespace {

constexpr double kMaxVoxels = 2147483648.0;  // 2^31: 2 GiB of one byte per voxel

// Whether a triangle (already relative to the box centre) overlaps the box [-h, h]^3: the
// separating axis test of Akenine-Moeller (2001): the three box normals, the triangle's normal
// and the nine cross products of the triangle's edges with the box normals.
bool triangle_overlaps_box(const std::array<Vec3d, 3>& v, double h) {
  for (int axis = 0; axis < 3; ++axis) {
    const double lo = std::min({v[0][axis], v[1][axis], v[2][axis]});
    const double hi = std::max({v[0][axis], v[1][axis], v[2][axis]});
    if (lo > h || hi < -h) return false;
  }
  const std::array<Vec3d, 3> edges = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  for (const Vec3d& e : edges) {
    for (int axis = 0; axis < 3; ++axis) {
      Vec3d unit{0, 0, 0};
      unit[axis] = 1;
      const Vec3d a = cross(unit, e);
      const double p0 = dot(a, v[0]), p1 = dot(a, v[1]), p2 = dot(a, v[2]);
      const double radius = h * (std::abs(a.x) + std::abs(a.y) + std::abs(a.z));
      if (std::min({p0, p1, p2}) > radius || std::max({p0, p1, p2}) < -radius) return false;
    }
  }
  const Vec3d normal = cross(edges[0], edges[1]);
  const double distance = dot(normal, v[0]);
  const double radius = h * (std::abs(normal.x) + std::abs(normal.y) + std::abs(normal.z));
  return std::abs(distance) <= radius;
}

int cells(double extent_mm, double voxel_mm) {
  return std::max(1, static_cast<int>(std::ceil(extent_mm / voxel_mm - 1e-9)));
}

// Marks the voxels each triangle touches.
void mark_surface(const TriangleMesh& mesh, VoxelGrid& grid) {
  const double v = grid.voxel_mm, h = v / 2;
  const auto clamp_cell = [](double c, int n) {
    return std::clamp(static_cast<int>(std::floor(c)), 0, n - 1);
  };
  for (const Triangle& t : mesh.triangles) {
    const std::array<Vec3d, 3> p = {Vec3d(mesh.positions[t[0]]), Vec3d(mesh.positions[t[1]]),
                                    Vec3d(mesh.positions[t[2]])};
    std::array<int, 3> lo{}, hi{};
    const std::array<int, 3> n = {grid.nx, grid.ny, grid.nz};
    for (int axis = 0; axis < 3; ++axis) {
      lo[axis] = clamp_cell(std::min({p[0][axis], p[1][axis], p[2][axis]}) / v - 1e-6, n[axis]);
      hi[axis] = clamp_cell(std::max({p[0][axis], p[1][axis], p[2][axis]}) / v + 1e-6, n[axis]);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          std::uint8_t& cell = grid.filled[grid.index(x, y, z)];
          if (cell) continue;
          const Vec3d centre{(x + 0.5) * v, (y + 0.5) * v, (z + 0.5) * v};
          if (triangle_overlaps_box({p[0] - centre, p[1] - centre, p[2] - centre}, h)) cell = 1;
        }
  }
}

// Fills every empty voxel that the outside cannot reach through empty voxels (6-connected):
// the grid's border voxels that are empty are outside, and so is all they reach.
void fill_inside(VoxelGrid& grid) {
  constexpr std::uint8_t kOutside = 2;
  std::deque<std::size_t> queue;
  const auto visit = [&](int x, int y, int z) {
    std::uint8_t& cell = grid.filled[grid.index(x, y, z)];
    if (cell == 0) {
      cell = kOutside;
      queue.push_back(grid.index(x, y, z));
    }
  };
  for (int z = 0; z < grid.nz; ++z)
    for (int y = 0; y < grid.ny; ++y)
      for (int x = 0; x < grid.nx; ++x)
        if (x == 0 || y == 0 || z == 0 || x == grid.nx - 1 || y == grid.ny - 1 || z == grid.nz - 1)
          visit(x, y, z);
  const std::size_t row = static_cast<std::size_t>(grid.nx);
  const std::size_t slab = row * static_cast<std::size_t>(grid.ny);
  while (!queue.empty()) {
    const std::size_t i = queue.front();
    queue.pop_front();
    const int x = static_cast<int>(i % row), y = static_cast<int>((i / row) % grid.ny),
              z = static_cast<int>(i / slab);
    if (x > 0) visit(x - 1, y, z);
    if (x + 1 < grid.nx) visit(x + 1, y, z);
    if (y > 0) visit(x, y - 1, z);
    if (y + 1 < grid.ny) visit(x, y + 1, z);
    if (z > 0) visit(x, y, z - 1);
    if (z + 1 < grid.nz) visit(x, y, z + 1);
  }
  for (std::uint8_t& cell : grid.filled) cell = cell == kOutside ? 0 : 1;
}

// One pass of the exact squared Euclidean distance transform of Felzenszwalb and Huttenlocher
// (2012): f holds squared distances along the other axes; afterwards, the minimum over the line
// of f[q] + (p - q)^2.
void distance_pass(std::vector<double>& f, std::vector<double>& out, std::vector<int>& hull,
                   std::vector<double>& bounds) {
  const int n = static_cast<int>(f.size());
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;
    double s = -kInf;
    while (k >= 0) {
      const int r = hull[k];
      s = ((f[q] + double(q) * q) - (f[r] + double(r) * r)) / (2.0 * (q - r));
      if (s > bounds[k]) break;
      --k;
    }
    ++k;
    hull[k] = q;
    bounds[k] = k == 0 ? -kInf : s;
  }
  if (k < 0) {
    std::fill(out.begin(), out.end(), kInf);
    return;
  }
  int j = 0;
  for (int p = 0; p < n; ++p) {
    while (j < k && bounds[j + 1] < p) ++j;
    const double d = p - hull[j];
    out[p] = d * d + f[hull[j]];
  }
}

// Scans are rarely closed (the Stanford bunny's base has holes a tenth of its size), and the
// flood fill then leaks inside. An empty voxel that still finds the surface along five of the
// six axis directions (all but the one through a hole) is taken as inside. Open pockets such as
// a cup's inside are then counted full: the solid comes out larger, never smaller, which is the
// safe side for packing.
void fill_enclosed_from_five_sides(const VoxelGrid& surface, VoxelGrid& solid) {
  std::vector<std::uint8_t> sides(surface.filled.size(), 0);
  const std::array<int, 3> n = {surface.nx, surface.ny, surface.nz};
  const std::array<std::size_t, 3> stride = {1, static_cast<std::size_t>(surface.nx),
                                             static_cast<std::size_t>(surface.nx) * surface.ny};
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    for (int j = 0; j < n[b]; ++j)
      for (int i = 0; i < n[a]; ++i) {
        const std::size_t start = i * stride[a] + j * stride[b];
        bool seen = false;  // surface met on the way from the low end
        for (int p = 0; p < n[axis]; ++p) {
          const std::size_t at = start + p * stride[axis];
          if (seen) ++sides[at];
          seen = seen || surface.filled[at];
        }
        seen = false;  // from the high end
        for (int p = n[axis] - 1; p >= 0; --p) {
          const std::size_t at = start + p * stride[axis];
          if (seen) ++sides[at];
          seen = seen || surface.filled[at];
        }
      }
  }
  for (std::size_t i = 0; i < sides.size(); ++i)
    if (sides[i] >= 5) solid.filled[i] = 1;
}

}  // namespace

std::size_t VoxelGrid::count() const {
  return static_cast<std::size_t>(std::count(filled.begin(), filled.end(), std::uint8_t{1}));
}

VoxelGrid voxelize_solid(const TriangleMesh& mesh_mm, double voxel_mm) {
  if (!(voxel_mm > 0) || !std::isfinite(voxel_mm))
    throw ParamError("voxel_mm", "must be a positive number of millimetres");
  VoxelGrid grid;
  grid.voxel_mm = voxel_mm;
  if (mesh_mm.positions.empty() || mesh_mm.triangles.empty()) return grid;
  const BoundingBox box = bounding_box(mesh_mm.positions);
  const Vec3d size = box.size();
  const double voxels =
      std::ceil(size.x / voxel_mm) * std::ceil(size.y / voxel_mm) * std::ceil(size.z / voxel_mm);
  if (voxels > kMaxVoxels)
    throw ParamError("voxel_mm", "a grid of " + std::to_string(voxel_mm) +
                                     " mm over this part would exceed 2^31 voxels");
  grid.nx = cells(size.x, voxel_mm);
  grid.ny = cells(size.y, voxel_mm);
  grid.nz = cells(size.z, voxel_mm);
  grid.filled.assign(static_cast<std::size_t>(grid.nx) * grid.ny * grid.nz, 0);
  if (box.min.x == 0 && box.min.y == 0 && box.min.z == 0) {
    mark_surface(mesh_mm, grid);
  } else {
    TriangleMesh at_origin;
    at_origin.positions = mesh_mm.positions;
    at_origin.triangles = mesh_mm.triangles;
    for (Vec3f& p : at_origin.positions) p = Vec3f(Vec3d(p) - box.min);
    mark_surface(at_origin, grid);
  }
  VoxelGrid solid = grid;
  fill_inside(solid);
  fill_enclosed_from_five_sides(grid, solid);
  return solid;
}

int gap_margin_extent(double gap_voxels) {
  // Offsets e with (|e| - 1)^2 < g^2 along an axis: |e| < g + 1.
  return gap_voxels > 0 ? static_cast<int>(std::ceil(gap_voxels + 1) - 1) : 0;
}

VoxelGrid gap_margin(const VoxelGrid& grid, double gap_voxels) {
  if (!(gap_voxels >= 0) || !std::isfinite(gap_voxels))
    throw ParamError("gap_mm", "must not be negative");
  const int r = gap_margin_extent(gap_voxels);
  if (r == 0 || grid.empty()) return grid;
  VoxelGrid out;
  out.voxel_mm = grid.voxel_mm;
  out.nx = grid.nx + 2 * r;
  out.ny = grid.ny + 2 * r;
  out.nz = grid.nz + 2 * r;
  // The box distance between voxels whose centres are e apart is |max(|e| - 1, 0)|, per axis,
  // which is the centre distance from the solid grown by one voxel in every axis (a 3^3 cube,
  // whose offsets take up the - 1): so the squared distance transform of that cube-grown solid.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> d(static_cast<std::size_t>(out.nx) * out.ny * out.nz, kInf);
  for (int z = 0; z < grid.nz; ++z)
    for (int y = 0; y < grid.ny; ++y)
      for (int x = 0; x < grid.nx; ++x) {
        if (!grid.at(x, y, z)) continue;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) d[out.index(x + r + dx, y + r + dy, z + r + dz)] = 0;
      }
  const int longest = std::max({out.nx, out.ny, out.nz});
  std::vector<double> f, line(longest), bounds(longest + 1);
  std::vector<int> hull(longest);
  const std::array<int, 3> n = {out.nx, out.ny, out.nz};
  const std::array<std::size_t, 3> stride = {1, static_cast<std::size_t>(out.nx),
                                             static_cast<std::size_t>(out.nx) * out.ny};
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    f.resize(n[axis]);
    line.resize(n[axis]);
    for (int j = 0; j < n[b]; ++j)
      for (int i = 0; i < n[a]; ++i) {
        const std::size_t start = i * stride[a] + j * stride[b];
        for (int p = 0; p < n[axis]; ++p) f[p] = d[start + p * stride[axis]];
        distance_pass(f, line, hull, bounds);
        for (int p = 0; p < n[axis]; ++p) d[start + p * stride[axis]] = line[p];
      }
  }
  out.filled.resize(d.size());
  const double g2 = gap_voxels * gap_voxels;
  for (std::size_t i = 0; i < d.size(); ++i) out.filled[i] = d[i] < g2 ? 1 : 0;
  return out;
}

TriangleMesh quarter_turn(const TriangleMesh& mesh_mm, int quarter_turns) {
  TriangleMesh out = mesh_mm;
  const int k = ((quarter_turns % 4) + 4) % 4;
  for (Vec3f& p : out.positions) {
    for (int i = 0; i < k; ++i) p = Vec3f(-p.y, p.x, p.z);  // 90 degrees counter-clockwise
  }
  if (out.positions.empty()) return out;
  const BoundingBox box = bounding_box(out.positions);
  for (Vec3f& p : out.positions) p = Vec3f(Vec3d(p) - box.min);
  return out;
}

TriangleMesh turn_about_z(const TriangleMesh& mesh_mm, int degrees) {
  if (degrees % 90 == 0) return quarter_turn(mesh_mm, degrees / 90);
  TriangleMesh out = mesh_mm;
  const double angle = degrees * std::numbers::pi / 180.0;
  const double c = std::cos(angle), s = std::sin(angle);
  // Turned and moved in double precision in one step, so that the bounding box's minimum is
  // taken from the turned values before they are rounded to float.
  std::vector<Vec3d> turned;
  turned.reserve(out.positions.size());
  Vec3d lo{INFINITY, INFINITY, INFINITY};
  for (const Vec3f& p : out.positions) {
    turned.emplace_back(c * p.x - s * p.y, s * p.x + c * p.y, double{p.z});
    lo = {std::min(lo.x, turned.back().x), std::min(lo.y, turned.back().y),
          std::min(lo.z, turned.back().z)};
  }
  for (std::size_t i = 0; i < turned.size(); ++i) out.positions[i] = Vec3f(turned[i] - lo);
  return out;
}

}  // namespace countershade
