#pragma once
// Sample directions for ambient occlusion. A spiral (Fibonacci) lattice in the unit square,
// {((j + c) / k, frac(j / phi))}, is mapped to the disk by r = max_sin * sqrt(u), angle 2 pi v,
// and lifted to the unit sphere: k directions cosine-weighted over the cone of half-angle
// asin(max_sin) around the local +Z axis (the whole hemisphere for max_sin = 1).
//
// Each vertex gets its own Cranley-Patterson shift (s1, s2) of the lattice, drawn from a hash
// of the seed and the vertex index. Shifting u by s1 moves every point by a whole number m of
// strata plus a fraction c of one; shifting v by s2 is a rotation about the axis. So a shift
// costs no trigonometry per ray: radii and heights are tabulated for kSubStrata values of c,
// m becomes an index offset into the azimuth table, and s2 a rotation of the vertex's frame.

#include <cstdint>
#include <vector>

#include "engine/base/vec3.h"

namespace countershade {

/// Right-handed orthonormal frame (t, b, n) around the unit vector n.
struct Frame {
  Vec3f t, b, n;
  Vec3f to_world(float x, float y, float z) const { return t * x + b * y + n * z; }
};

/// A frame around a unit n, continuous except at n = -Z (Duff et al. 2017, branch-free).
Frame frame_around(const Vec3f& n);
/// The frame turned about n by the angle with the given cosine and sine.
Frame rotated(const Frame& frame, float cos_angle, float sin_angle);

/// A 64-bit mixing function (the splitmix64 finaliser): nearby inputs give unrelated outputs.
std::uint64_t mix_bits(std::uint64_t x);
/// The hash that seeds a vertex's samples: a function of the seed and the index only, so
/// results do not depend on which thread handles which vertex.
std::uint64_t vertex_hash(std::uint64_t seed, std::uint64_t vertex);
/// A uniform float in [0, 1) from the top 24 bits of x.
inline float unit_float(std::uint64_t x) {
  return static_cast<float>(x >> 40) * (1.0f / 16777216.0f);
}

/// A vertex's Cranley-Patterson shift in table form.
struct LatticeShift {
  std::uint32_t sub_stratum = 0;   // which radius/height table: the shift within a stratum
  std::uint32_t azimuth_base = 0;  // azimuth index of stratum 0 (k minus the whole strata m)
  float cos_turn = 1.0f, sin_turn = 0.0f;  // the shift in v, as a turn of the frame
};

class LatticeDirections {
 public:
  /// The shift within a stratum is quantised to this many values, midpoints of equal steps.
  static constexpr int kSubStrata = 16;

  /// count >= 1 directions; max_sin in [0, 1] is the sine of the cone's half-angle.
  LatticeDirections(int count, float max_sin);

  int count() const { return count_; }
  /// Tables are padded so that a packet of 16 may read past count: padded entries have
  /// radius 0, height 1.
  int padded_count() const { return padded_; }

  LatticeShift shift(std::uint64_t hash) const;

  /// Disk radius and height (cosine to the axis) of each stratum, for one sub-stratum.
  const float* radius(std::uint32_t sub_stratum) const { return &radius_[sub_stratum * padded_]; }
  const float* height(std::uint32_t sub_stratum) const { return &height_[sub_stratum * padded_]; }
  /// Cosine and sine of the lattice angle of point i, for i in [0, 2 count + 16): stratum j
  /// of a shifted lattice reads index azimuth_base + j, so no wrap-around is needed.
  const float* azimuth_cos() const { return cos_.data(); }
  const float* azimuth_sin() const { return sin_.data(); }
  /// Sum of the heights of one sub-stratum's table (what a surface facing the axis collects
  /// when each ray is weighted by its height).
  float height_sum(std::uint32_t sub_stratum) const { return height_sum_[sub_stratum]; }

  /// Stratum j's direction in the local frame (axis +Z) under a shift (before its turn).
  Vec3f local(const LatticeShift& s, int j) const;

 private:
  int count_, padded_;
  std::vector<float> radius_, height_, cos_, sin_, height_sum_;
};

/// An independent cosine-weighted direction in the cone of sine max_sin around +Z, from two
/// uniform numbers in [0, 1): the plain random baseline.
Vec3f random_cone_direction(float u1, float u2, float max_sin);

}  // namespace countershade
