#pragma once
// Internal to the mesh writers: a colour channel as each file wants it. Every writer writes the
// pipeline's colours as they are (the same numbers in VRML, PLY, OBJ and 3MF), clamped to the
// channel's range, NaN as 0 like any value below it.

#include <algorithm>
#include <cstdint>

#include "engine/base/color.h"

namespace countershade::detail {

/// A channel in [0, 1] (VRML, OBJ).
inline float unit_channel(float channel) {
  return channel >= 0.0f ? std::min(channel, 1.0f) : 0.0f;
}

/// The nearest 8-bit value (PLY, 3MF's #RRGGBB).
inline std::uint8_t channel_byte(float channel) {
  return to_byte(channel >= 0.0f ? channel : 0.0f);
}

}  // namespace countershade::detail
