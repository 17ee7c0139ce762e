#pragma once
// Linear RGB colour, each channel in [0, 1]. Converted to 8-bit only at the file edge.

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace countershade {

struct Color3f {
  float r{}, g{}, b{};
  constexpr bool operator==(const Color3f&) const = default;
};

/// Nearest 8-bit value of a [0, 1] channel, clamped.
inline std::uint8_t to_byte(float channel) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(channel, 0.0f, 1.0f) * 255.0f));
}

}  // namespace countershade
