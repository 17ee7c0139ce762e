#include "engine/ao/hemisphere_sampling.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace countershade {

Frame frame_around(const Vec3f& n) {
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z);
  const float b = n.x * n.y * a;
  return {Vec3f{1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x},
          Vec3f{b, sign + n.y * n.y * a, -n.y}, n};
}

Frame rotated(const Frame& frame, float cos_angle, float sin_angle) {
  return {frame.t * cos_angle + frame.b * sin_angle, frame.b * cos_angle - frame.t * sin_angle,
          frame.n};
}

std::uint64_t mix_bits(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t vertex_hash(std::uint64_t seed, std::uint64_t vertex) {
  return mix_bits(mix_bits(seed) ^ vertex);
}

LatticeDirections::LatticeDirections(int count, float max_sin)
    : count_(count), padded_((count + 15) / 16 * 16) {
  if (count < 1) throw std::invalid_argument("LatticeDirections: count must be at least 1");
  max_sin = std::clamp(max_sin, 0.0f, 1.0f);
  const auto k = static_cast<std::size_t>(count);
  const auto padded = static_cast<std::size_t>(padded_);

  // Radii and heights per sub-stratum, in double so that 1 - r^2 keeps its digits near the rim.
  radius_.assign(kSubStrata * padded, 0.0f);
  height_.assign(kSubStrata * padded, 1.0f);
  height_sum_.assign(kSubStrata, 0.0f);
  for (std::size_t q = 0; q < kSubStrata; ++q) {
    const double c = (static_cast<double>(q) + 0.5) / kSubStrata;
    float sum = 0.0f;
    for (std::size_t j = 0; j < k; ++j) {
      const double r = max_sin * std::sqrt((static_cast<double>(j) + c) / count);
      radius_[q * padded + j] = static_cast<float>(r);
      height_[q * padded + j] = static_cast<float>(std::sqrt(std::max(0.0, 1.0 - r * r)));
      // Summed in float in stratum order, as the ray loop accumulates, so that a surface
      // facing the axis gets exactly its own normaliser.
      sum += height_[q * padded + j];
    }
    height_sum_[q] = sum;
  }

  // Lattice angles 2 pi frac(i / phi), repeated twice (plus a packet) for offset reads.
  const double inv_phi = (std::sqrt(5.0) - 1.0) / 2.0;
  cos_.resize(2 * k + 16);
  sin_.resize(2 * k + 16);
  for (std::size_t i = 0; i < cos_.size(); ++i) {
    const double v = std::fmod(static_cast<double>(i % k) * inv_phi, 1.0);
    cos_[i] = static_cast<float>(std::cos(2.0 * std::numbers::pi * v));
    sin_[i] = static_cast<float>(std::sin(2.0 * std::numbers::pi * v));
  }
}

LatticeShift LatticeDirections::shift(std::uint64_t hash) const {
  // Independent bit fields of one hash: whole strata, sub-stratum, turn.
  const auto whole = static_cast<std::uint32_t>(((hash & 0xffffffffull) * count_) >> 32);
  const auto sub = static_cast<std::uint32_t>((hash >> 32) & (kSubStrata - 1));
  const float turn = 2.0f * std::numbers::pi_v<float> * unit_float(hash);
  return {sub, static_cast<std::uint32_t>(count_) - whole, std::cos(turn), std::sin(turn)};
}

Vec3f LatticeDirections::local(const LatticeShift& s, int j) const {
  const float r = radius(s.sub_stratum)[j];
  const std::size_t a = s.azimuth_base + static_cast<std::size_t>(j);
  return {r * cos_[a], r * sin_[a], height(s.sub_stratum)[j]};
}

Vec3f random_cone_direction(float u1, float u2, float max_sin) {
  const float r = max_sin * std::sqrt(u1);
  const float angle = 2.0f * std::numbers::pi_v<float> * u2;
  return {r * std::cos(angle), r * std::sin(angle), std::sqrt(std::max(0.0f, 1.0f - r * r))};
}

}  // namespace countershade
