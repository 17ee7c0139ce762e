// Sample directions: frames, the shifted lattice, and its cosine weighting.

#include "engine/ao/hemisphere_sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace countershade {
namespace {

TEST(HemisphereSampling, FramesAreOrthonormalAndRightHanded) {
  for (const Vec3f n : {Vec3f{0, 0, 1}, Vec3f{0, 0, -1}, Vec3f{1, 0, 0}, Vec3f{0.6f, 0, -0.8f},
                        normalized(Vec3f{1e-7f, 0, -1}), normalized(Vec3f{1, 2, 3})}) {
    for (const Frame f : {frame_around(n), rotated(frame_around(n), 0.6f, 0.8f)}) {
      EXPECT_NEAR(dot(f.t, f.t), 1.0f, 1e-5f);
      EXPECT_NEAR(dot(f.b, f.b), 1.0f, 1e-5f);
      EXPECT_NEAR(dot(f.t, f.b), 0.0f, 1e-5f);
      EXPECT_NEAR(dot(f.t, n), 0.0f, 1e-5f);
      EXPECT_NEAR(dot(f.b, n), 0.0f, 1e-5f);
      const Vec3f c = cross(f.t, f.b);
      EXPECT_NEAR(dot(c, n), 1.0f, 1e-5f);
    }
  }
}

TEST(HemisphereSampling, LatticeIsCosineWeightedOverTheHemisphere) {
  constexpr int k = 1000;
  const LatticeDirections lattice(k, 1.0f);
  for (std::uint64_t v = 0; v < 20; ++v) {
    const LatticeShift s = lattice.shift(vertex_hash(5, v));
    ASSERT_LT(s.sub_stratum, static_cast<unsigned>(LatticeDirections::kSubStrata));
    ASSERT_GE(s.azimuth_base, 1u);
    ASSERT_LE(s.azimuth_base, static_cast<unsigned>(k));
    double z = 0, z2 = 0, x = 0, y = 0;
    for (int j = 0; j < k; ++j) {
      const Vec3f d = lattice.local(s, j);
      ASSERT_NEAR(dot(d, d), 1.0f, 1e-5f);
      ASSERT_GT(d.z, 0.0f);
      x += d.x, y += d.y, z += d.z, z2 += d.z * d.z;
    }
    // Moments of the cosine-weighted hemisphere: E[z] = 2/3, E[z^2] = 1/2, E[x] = E[y] = 0,
    // up to the shift within a stratum, which moves every u = 1 - z^2 by under 1 / (2 k).
    EXPECT_NEAR(z / k, 2.0 / 3.0, 1.0 / k);
    EXPECT_NEAR(z2 / k, 0.5, 0.5 / k);
    EXPECT_NEAR(x / k, 0.0, 2e-3);
    EXPECT_NEAR(y / k, 0.0, 2e-3);
  }
}

TEST(HemisphereSampling, ConeSamplesStayInTheCone) {
  const float max_sin = std::sin(0.3f);
  const LatticeDirections lattice(64, max_sin);
  const LatticeShift s = lattice.shift(vertex_hash(1, 2));
  for (int j = 0; j < 64; ++j) EXPECT_GE(lattice.local(s, j).z, std::cos(0.3f) - 1e-6f);
  for (int j = 64; j < lattice.padded_count(); ++j) EXPECT_EQ(lattice.radius(0)[j], 0.0f);
  const Vec3f r = random_cone_direction(0.999f, 0.25f, max_sin);
  EXPECT_GE(r.z, std::cos(0.3f) - 1e-6f);
  EXPECT_NEAR(dot(r, r), 1.0f, 1e-6f);
}

TEST(HemisphereSampling, ShiftsDependOnSeedAndVertexOnly) {
  const LatticeDirections lattice(256, 1.0f);
  std::set<std::uint32_t> bases;
  for (std::uint64_t v = 0; v < 64; ++v) {
    const LatticeShift a = lattice.shift(vertex_hash(9, v));
    const LatticeShift b = lattice.shift(vertex_hash(9, v));
    EXPECT_EQ(a.azimuth_base, b.azimuth_base);
    EXPECT_EQ(a.cos_turn, b.cos_turn);
    bases.insert(a.azimuth_base);
  }
  EXPECT_GT(bases.size(), 40u);  // neighbouring vertices get unrelated shifts
  EXPECT_NE(vertex_hash(1, 0), vertex_hash(2, 0));
}

}  // namespace
}  // namespace countershade
