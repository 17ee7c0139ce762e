#pragma once
// How a caller steers a long engine run: a progress callback, a stop token for cancellation,
// and a thread budget. Shared by every stage; the engine keeps no global mutable state, so
// concurrent runs in one process each bring their own RunControl.

#include <atomic>
#include <cstddef>
#include <functional>
#include <mutex>
#include <stop_token>
#include <string_view>

namespace countershade {

/// texture: a textured run's texture counter-shaded (at the texel resolution, its own occlusion,
/// blur and rasterisation: engine/pipeline/texel_stage.h).
enum class Stage {
  read,
  prepare,
  size,
  ambient_occlusion,
  scattering,
  shading,
  texture,
  write,
  packing
};

/// Stable lower-case name of a stage ("ambient_occlusion"), used in reports, logs and the API.
std::string_view stage_name(Stage stage);

struct RunControl {
  /// Called with the stage and its completed fraction in [0, 1]. It may be called from any
  /// engine thread but never concurrently with itself; keep it short.
  std::function<void(Stage, double fraction)> on_progress;
  /// Cancellation: when stop is requested, the run throws Canceled at its next checkpoint
  /// (long loops check at least every few milliseconds of work).
  std::stop_token stop;
  /// Worker threads for this run; 0 means all hardware threads.
  int threads = 0;

  bool stop_requested() const { return stop.stop_requested(); }
  /// Throws Canceled when a stop was requested.
  void checkpoint() const;
};

/// control with its progress reported as `stage`, a step's fraction f mapped to
/// from + (to - from) f: for a step that runs inside a larger stage (the texel stage's
/// occlusion reports Stage::ambient_occlusion from 0 to 1, and shows as 5 to 90 % of
/// Stage::texture). The stop and the thread count are control's.
RunControl progress_within(const RunControl& control, Stage stage, double from, double to);

/// Progress of one stage with a known amount of work, safe to advance from many threads.
/// Reports at most about every 1 % and checks for cancellation as work advances.
class StageProgress {
 public:
  StageProgress(const RunControl& control, Stage stage, std::size_t total_work);
  StageProgress(const StageProgress&) = delete;
  StageProgress& operator=(const StageProgress&) = delete;

  /// Adds done units of work; may throw Canceled.
  void advance(std::size_t done);
  /// Reports the stage complete.
  void finish();

 private:
  void report(double fraction);

  const RunControl& control_;
  Stage stage_;
  std::size_t total_;
  std::size_t step_;
  std::atomic<std::size_t> done_{0};
  std::atomic<std::size_t> next_report_;
  std::mutex callback_mutex_;
  double last_reported_ = -1.0;  // guarded by callback_mutex_: reports never go backwards
};

}  // namespace countershade
