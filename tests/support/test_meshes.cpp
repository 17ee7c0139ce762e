#include "support/test_meshes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <unordered_map>
#include <utility>

namespace countershade::testing {
namespace {

std::uint32_t add(TriangleMesh& m, double x, double y, double z) {
  m.positions.push_back(Vec3f{static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
  return static_cast<std::uint32_t>(m.positions.size() - 1);
}

/// Grid of (nu+1) x (nv+1) vertices from a parametrisation, two triangles per cell.
template <typename F>
void add_grid(TriangleMesh& m, int nu, int nv, F point, bool flip) {
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const Vec3d p = point(static_cast<double>(i) / nu, static_cast<double>(j) / nv);
      add(m, p.x, p.y, p.z);
    }
  auto at = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      Triangle a{at(i, j), at(i + 1, j), at(i + 1, j + 1)};
      Triangle b{at(i, j), at(i + 1, j + 1), at(i, j + 1)};
      if (flip) std::swap(a[1], a[2]), std::swap(b[1], b[2]);
      m.triangles.push_back(a);
      m.triangles.push_back(b);
    }
}

}  // namespace

TriangleMesh make_box(const Vec3f& lo, const Vec3f& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TriangleMesh make_plane(double side_mm, int n) {
  TriangleMesh m;
  add_grid(
      m, n, n,
      [&](double u, double v) {
        return Vec3d{(u - 0.5) * side_mm, (v - 0.5) * side_mm, 0.0};
      },
      false);
  return m;
}

TriangleMesh make_icosphere(double radius_mm, int subdivisions, bool inward) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3d> p{{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                       {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Triangle> f{{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                          {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                          {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                          {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& v : p) v = normalized(v);
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoint;
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, inserted] = midpoint.try_emplace(key, static_cast<std::uint32_t>(p.size()));
      if (inserted) p.push_back(normalized(p[a] + p[b]));
      return it->second;
    };
    std::vector<Triangle> next;
    next.reserve(f.size() * 4);
    for (const auto& tri : f) {
      const auto ab = mid(tri[0], tri[1]), bc = mid(tri[1], tri[2]), ca = mid(tri[2], tri[0]);
      next.push_back({tri[0], ab, ca});
      next.push_back({tri[1], bc, ab});
      next.push_back({tri[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  TriangleMesh m;
  for (const auto& v : p) add(m, v.x * radius_mm, v.y * radius_mm, v.z * radius_mm);
  m.triangles = std::move(f);
  if (inward)
    for (auto& tri : m.triangles) std::swap(tri[1], tri[2]);
  return m;
}

TriangleMesh make_plate_with_pit(double side_mm, double radius_mm, double depth_mm, int segments,
                                 int floor_rings) {
  TriangleMesh m;
  const double pi = std::numbers::pi;
  const double half = side_mm / 2;
  // Plate: polar grid from the pit's rim out to the square's edge (radial lines stretched to
  // the square), facing +Z.
  const int plate_rings = floor_rings;
  add_grid(
      m, segments, plate_rings,
      [&](double u, double v) {
        const double a = 2 * pi * u;
        const double c = std::cos(a), s = std::sin(a);
        const double to_edge = half / std::max(std::abs(c), std::abs(s));
        const double r = radius_mm + v * (to_edge - radius_mm);
        return Vec3d{r * c, r * s, 0.0};
      },
      true);
  // Wall: from the rim down to the floor, facing the axis.
  add_grid(
      m, segments, floor_rings,
      [&](double u, double v) {
        const double a = 2 * pi * u;
        return Vec3d{radius_mm * std::cos(a), radius_mm * std::sin(a), -v * depth_mm};
      },
      false);
  // Floor: polar grid from the centre to the wall, facing +Z, with the centre vertex exact.
  add_grid(
      m, segments, floor_rings,
      [&](double u, double v) {
        const double a = 2 * pi * u;
        const double r = v * radius_mm;
        return Vec3d{r * std::cos(a), r * std::sin(a), -depth_mm};
      },
      true);
  // One surface: the rim and the foot rings, the seam at angle 0 and the floor's centre.
  weld_vertices(m, 1e-9 * side_mm);
  return m;
}

TriangleMesh make_floor_and_wall(double side_mm, int n, double gap_fraction) {
  TriangleMesh m;
  const double gap = gap_fraction * side_mm;
  // Floor x in [-side, -gap], facing +Z.
  add_grid(
      m, n, n,
      [&](double u, double v) {
        return Vec3d{-side_mm + u * (side_mm - gap), (v - 0.5) * side_mm, 0.0};
      },
      false);
  // Wall in the plane x = 0, z in [0, side], facing -X (towards the floor).
  add_grid(
      m, n, n,
      [&](double u, double v) {
        return Vec3d{0.0, (u - 0.5) * side_mm, v * side_mm};
      },
      true);
  return m;
}

namespace {

void add_bumps(TriangleMesh& m, double radius_mm, double amp_mm, double frequency) {
  for (auto& p : m.positions) {
    const Vec3d u = normalized(Vec3d(p));
    const double bump =
        std::sin(frequency * u.x) * std::sin(frequency * u.y) * std::sin(frequency * u.z);
    p = Vec3f(u * (radius_mm + amp_mm * bump));
  }
}

}  // namespace

TriangleMesh make_bumpy_sphere(double radius_mm, int subdivisions, double amp_mm,
                               double frequency) {
  TriangleMesh m = make_icosphere(1.0, subdivisions);
  add_bumps(m, radius_mm, amp_mm, frequency);
  return m;
}

TriangleMesh make_bumpy_cube_sphere(double radius_mm, int n, double amp_mm, double frequency) {
  TriangleMesh m;
  // Each face of the cube [-1, 1]^3 as a grid over two axes, wound to face outwards.
  for (int axis = 0; axis < 3; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      add_grid(
          m, n, n,
          [&](double u, double v) {
            Vec3d p;
            p[axis] = side;
            // tan spacing makes the projected cells nearly equal in area.
            p[a] = std::tan((u - 0.5) * std::numbers::pi / 2);
            p[b] = std::tan((v - 0.5) * std::numbers::pi / 2);
            return p;
          },
          side < 0);
    }
  }
  weld_vertices(m, 1e-9);
  add_bumps(m, radius_mm, amp_mm, frequency);
  return m;
}

std::size_t weld_vertices(TriangleMesh& mesh, double tolerance_mm) {
  struct CellHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
      const auto u = [](std::int64_t x) { return static_cast<std::uint64_t>(x); };
      return static_cast<std::size_t>(u(c[0]) * 73856093u ^ u(c[1]) * 19349663u ^
                                      u(c[2]) * 83492791u);
    }
  };
  std::unordered_map<std::array<std::int64_t, 3>, std::uint32_t, CellHash> cells;
  cells.reserve(mesh.positions.size());
  std::vector<std::uint32_t> merged(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    const std::array<std::int64_t, 3> cell{std::llround(p.x / tolerance_mm),
                                           std::llround(p.y / tolerance_mm),
                                           std::llround(p.z / tolerance_mm)};
    merged[i] = cells.try_emplace(cell, static_cast<std::uint32_t>(i)).first->second;
  }
  // Keep the faces with three distinct corners, then renumber the vertices they use in order.
  std::vector<Triangle> kept;
  kept.reserve(mesh.triangles.size());
  for (auto tri : mesh.triangles) {
    for (auto& v : tri) v = merged[v];
    if (tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2]) kept.push_back(tri);
  }
  constexpr auto unused = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> index(mesh.positions.size(), unused);
  std::vector<Vec3f> positions;
  for (auto& tri : kept) {
    for (auto& v : tri) {
      if (index[v] == unused) {
        index[v] = static_cast<std::uint32_t>(positions.size());
        positions.push_back(mesh.positions[v]);
      }
      v = index[v];
    }
  }
  const std::size_t removed = mesh.positions.size() - positions.size();
  mesh.positions = std::move(positions);
  mesh.triangles = std::move(kept);
  mesh.colors.clear();
  return removed;
}

std::vector<Vec3f> area_weighted_normals(const TriangleMesh& mesh) {
  std::vector<Vec3d> sum(mesh.positions.size());
  for (const auto& tri : mesh.triangles) {
    const Vec3d a(mesh.positions[tri[0]]), b(mesh.positions[tri[1]]), c(mesh.positions[tri[2]]);
    // The cross product's length is twice the area: exactly the area weighting.
    const Vec3d n = cross(b - a, c - a);
    for (const auto v : tri) sum[v] += n;
  }
  std::vector<Vec3f> normals(sum.size());
  for (std::size_t i = 0; i < sum.size(); ++i) normals[i] = Vec3f(normalized(sum[i]));
  return normals;
}

std::size_t nearest_vertex(const TriangleMesh& mesh, const Vec3f& p) {
  std::size_t best = 0;
  float best_d = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f d = mesh.positions[i] - p;
    const float dd = dot(d, d);
    if (dd < best_d) best_d = dd, best = i;
  }
  return best;
}

}  // namespace countershade::testing
