#pragma once
// Runs engine work inside a TBB arena limited to a run's thread budget (RunControl::threads),
// so that concurrent jobs in one process each keep to their own share.

#include <utility>

#include <tbb/task_arena.h>

namespace countershade {

/// Calls f() with at most `threads` worker threads; 0 (or less) means all hardware threads.
template <typename F>
auto with_thread_budget(int threads, F&& f) {
  if (threads <= 0) return std::forward<F>(f)();
  tbb::task_arena arena(threads);
  return arena.execute(std::forward<F>(f));
}

}  // namespace countershade
