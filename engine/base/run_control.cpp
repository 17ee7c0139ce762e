#include "engine/base/run_control.h"

#include <algorithm>

#include "engine/base/errors.h"

namespace countershade {

std::string_view stage_name(Stage stage) {
  switch (stage) {
    case Stage::read:
      return "read";
    case Stage::prepare:
      return "prepare";
    case Stage::size:
      return "size";
    case Stage::ambient_occlusion:
      return "ambient_occlusion";
    case Stage::scattering:
      return "scattering";
    case Stage::shading:
      return "shading";
    case Stage::texture:
      return "texture";
    case Stage::write:
      return "write";
    case Stage::packing:
      return "packing";
  }
  return "unknown";
}

void RunControl::checkpoint() const {
  if (stop_requested()) throw Canceled();
}

RunControl progress_within(const RunControl& control, Stage stage, double from, double to) {
  RunControl inner;
  inner.stop = control.stop;
  inner.threads = control.threads;
  if (control.on_progress)
    inner.on_progress = [outer = control.on_progress, stage, from, to](Stage, double fraction) {
      outer(stage, from + (to - from) * fraction);
    };
  return inner;
}

StageProgress::StageProgress(const RunControl& control, Stage stage, std::size_t total_work)
    : control_(control),
      stage_(stage),
      total_(std::max<std::size_t>(total_work, 1)),
      step_(std::max<std::size_t>(total_ / 100, 1)),
      next_report_(0) {
  report(0.0);
}

void StageProgress::advance(std::size_t done) {
  const std::size_t now = done_.fetch_add(done, std::memory_order_relaxed) + done;
  control_.checkpoint();
  std::size_t due = next_report_.load(std::memory_order_relaxed);
  // Only the thread that moves the threshold reports, so callbacks stay rare and ordered.
  if (now >= due && next_report_.compare_exchange_strong(due, now + step_)) {
    report(std::min(1.0, static_cast<double>(now) / static_cast<double>(total_)));
  }
}

void StageProgress::finish() {
  report(1.0);
}

void StageProgress::report(double fraction) {
  if (!control_.on_progress) return;
  std::lock_guard lock(callback_mutex_);
  // Two threads may pass thresholds in one order and reach the lock in the other.
  if (fraction < last_reported_) return;
  last_reported_ = fraction;
  control_.on_progress(stage_, fraction);
}

}  // namespace countershade
