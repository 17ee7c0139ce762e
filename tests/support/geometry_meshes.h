#pragma once
// Small generated meshes for the geometry tests, beside the shared ones in
// support/test_meshes.h. Header-only: the test glob compiles *_test.cpp files only.

#include <array>
#include <cmath>
#include <filesystem>
#include <optional>
#include <stop_token>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/io/mesh_reader.h"

namespace countershade::testing {

/// Closed axis-aligned box [0, sx] x [0, sy] x [0, sz], each face split into n x n quads,
/// outward winding, welded along its edges.
inline TriangleMesh make_box(double sx, double sy, double sz, int n = 1) {
  TriangleMesh m;
  // Vertices on the box's surface lattice, indexed by lattice coordinates.
  const int side = n + 1;
  std::vector<std::int64_t> index(static_cast<std::size_t>(side * side * side), -1);
  auto vertex = [&](int i, int j, int k) {
    auto& slot = index[static_cast<std::size_t>((k * side + j) * side + i)];
    if (slot < 0) {
      slot = static_cast<std::int64_t>(m.positions.size());
      m.positions.push_back(Vec3f{static_cast<float>(sx * i / n), static_cast<float>(sy * j / n),
                                  static_cast<float>(sz * k / n)});
    }
    return static_cast<std::uint32_t>(slot);
  };
  // For each of the six faces: the fixed axis, its lattice value, and the two running axes
  // ordered so that (a, b, outward) is right-handed.
  struct Side {
    int axis, value, a, b;
  };
  const std::array<Side, 6> sides{
      {{0, n, 1, 2}, {0, 0, 2, 1}, {1, n, 2, 0}, {1, 0, 0, 2}, {2, n, 0, 1}, {2, 0, 1, 0}}};
  for (const Side& s : sides)
    for (int u = 0; u < n; ++u)
      for (int v = 0; v < n; ++v) {
        auto at = [&](int du, int dv) {
          int c[3];
          c[s.axis] = s.value;
          c[s.a] = u + du;
          c[s.b] = v + dv;
          return vertex(c[0], c[1], c[2]);
        };
        m.triangles.push_back({at(0, 0), at(1, 0), at(1, 1)});
        m.triangles.push_back({at(0, 0), at(1, 1), at(0, 1)});
      }
  return m;
}

/// The mesh turned by the rotation R (row-major).
inline TriangleMesh rotated(TriangleMesh m, const std::array<std::array<double, 3>, 3>& r) {
  for (Vec3f& p : m.positions) {
    const Vec3d q(p);
    p = Vec3f(Vec3d{r[0][0] * q.x + r[0][1] * q.y + r[0][2] * q.z,
                    r[1][0] * q.x + r[1][1] * q.y + r[1][2] * q.z,
                    r[2][0] * q.x + r[2][1] * q.y + r[2][2] * q.z});
  }
  return m;
}

/// Rotation by angle (radians) about the unit axis (Rodrigues).
inline std::array<std::array<double, 3>, 3> axis_angle(Vec3d axis, double angle) {
  axis = normalized(axis);
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const double x = axis.x, y = axis.y, z = axis.z;
  return {{{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
           {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
           {t * x * z - s * y, t * y * z + s * x, t * z * z + c}}};
}

}  // namespace countershade::testing

namespace countershade::testing {

/// Closed torus (major radius big_r, tube radius small_r) as an nu x nv periodic grid, with
/// bumps of amplitude amp_mm on the tube: nu * nv vertices, no seam to weld. Big grids of it
/// stand in for dense scans in timings.
inline TriangleMesh make_bumpy_torus(double big_r, double small_r, int nu, int nv, double amp_mm) {
  TriangleMesh m;
  const double two_pi = 2 * 3.14159265358979323846;
  m.positions.reserve(static_cast<std::size_t>(nu) * nv);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = two_pi * i / nu, v = two_pi * j / nv;
      const double r = small_r + amp_mm * std::sin(37 * u) * std::sin(11 * v);
      m.positions.push_back(Vec3f(Vec3d{(big_r + r * std::cos(v)) * std::cos(u),
                                        (big_r + r * std::cos(v)) * std::sin(u), r * std::sin(v)}));
    }
  auto at = [&](int i, int j) { return static_cast<std::uint32_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

}  // namespace countershade::testing

namespace countershade::testing {

/// The shared Stanford bunny scan (input units: metres), or nothing when ../shared is absent.
inline std::optional<TriangleMesh> load_bunny() {
#ifdef COUNTERSHADE_SHARED_MESHES
  const std::filesystem::path path =
      std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  if (std::filesystem::exists(path)) return read_mesh(path).mesh;
#endif
  return std::nullopt;
}

/// A RunControl whose stop was already requested: the next checkpoint throws Canceled.
inline RunControl cancelled_control() {
  std::stop_source stop;
  stop.request_stop();
  RunControl control;
  control.stop = stop.get_token();
  return control;
}

}  // namespace countershade::testing
