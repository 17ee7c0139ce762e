#pragma once
// Internal to the mesh readers: what each format's parser receives, and the small pieces they
// share (progress counted in bytes, polygon fans, bounded reservations). Each reader's entry
// points are in its own detail header (ply_reader.h, obj_reader.h, ...); mesh_reader.cpp
// recognises the format and dispatches to them.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/io/mesh_reader.h"

namespace countershade::detail {

struct ParseInput {
  /// The whole file when reading; when probing, possibly only its head.
  std::span<const std::byte> bytes;
  /// Size of the whole file (equals bytes.size() when reading).
  std::uint64_t file_size;
  std::string_view name;
  const RunControl& control;

  std::string_view text() const {
    return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
  }
};

/// Stage::read progress measured in bytes parsed; at() is cheap enough to call per element.
/// Cancellation is checked every 256 KiB of input (well under a millisecond of parsing) and
/// once more before the result is handed back.
class ReadProgress {
 public:
  ReadProgress(const RunControl& control, std::size_t total_bytes)
      : control_(control), progress_(control, Stage::read, total_bytes) {}

  void at(std::size_t offset) {
    if (offset >= reported_ + kStepBytes) {
      progress_.advance(offset - reported_);
      reported_ = offset;
    }
  }
  void finish() {
    control_.checkpoint();
    progress_.finish();
  }

 private:
  static constexpr std::size_t kStepBytes = std::size_t{256} << 10;
  const RunControl& control_;
  StageProgress progress_;
  std::size_t reported_ = 0;
};

/// Appends the triangle fan (p0, pi, pi+1) of a polygon; returns the triangles added (none for
/// fewer than three corners).
inline std::size_t append_fan(std::vector<Triangle>& triangles,
                              std::span<const std::uint32_t> polygon) {
  if (polygon.size() < 3) return 0;
  for (std::size_t i = 1; i + 1 < polygon.size(); ++i) {
    triangles.push_back({polygon[0], polygon[i], polygon[i + 1]});
  }
  return polygon.size() - 2;
}

/// A reservation for `declared` items that the remaining input can really hold, when each
/// item needs at least min_bytes_each: a lying header never drives a large allocation.
inline std::size_t bounded_count(std::uint64_t declared, std::size_t bytes_left,
                                 std::size_t min_bytes_each) {
  const std::uint64_t fits = bytes_left / std::max<std::size_t>(min_bytes_each, 1);
  return static_cast<std::size_t>(std::min(declared, fits));
}

}  // namespace countershade::detail
