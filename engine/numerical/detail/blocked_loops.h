#pragma once
// Internal to engine/numerical: parallel loops over vertex rows in fixed blocks. Reductions sum
// each block in row order and then the blocks in block order, so results do not depend on the
// thread count or on scheduling.

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace countershade::numerical_detail {

/// Rows per parallel block.
inline constexpr std::size_t kBlockRows = 4096;

/// The sum of partial_sum(begin, end) over the blocks of [0, n).
template <typename F>
double blocked_sum(std::size_t n, F&& partial_sum) {
  const std::size_t blocks = (n + kBlockRows - 1) / kBlockRows;
  std::vector<double> partial(blocks, 0.0);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    partial[b] = partial_sum(b * kBlockRows, std::min(n, (b + 1) * kBlockRows));
  });
  return std::accumulate(partial.begin(), partial.end(), 0.0);
}

/// body(begin, end) over blocks of [0, n), in parallel.
template <typename F>
void blocked_for(std::size_t n, F&& body) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kBlockRows),
                    [&](const auto& r) { body(r.begin(), r.end()); });
}

}  // namespace countershade::numerical_detail
