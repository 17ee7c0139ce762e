#include "engine/base/backoff.h"

#include <algorithm>
#include <cstdint>

namespace countershade {

std::chrono::milliseconds backoff_delay(const Backoff& backoff, int failed_attempts) {
  const auto cap = std::max(backoff.max, std::chrono::milliseconds(0));
  // Multiplied step by step and stopped at the cap, so a large attempt count cannot overflow
  // (a pow() of it would, and a cast of an infinite double is undefined).
  double ms = std::max(0.0, static_cast<double>(backoff.initial.count()));
  const auto cap_ms = static_cast<double>(cap.count());
  for (int n = 1; n < failed_attempts && ms < cap_ms && backoff.factor > 1.0; ++n) {
    ms *= backoff.factor;
  }
  return std::min(cap, std::chrono::milliseconds(static_cast<std::int64_t>(std::min(ms, cap_ms))));
}

}  // namespace countershade
