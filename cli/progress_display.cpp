#include "cli/progress_display.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace countershade::cli {

ProgressDisplay::ProgressDisplay(Mode mode)
    : mode_(mode), started_(std::chrono::steady_clock::now()) {}

ProgressDisplay::Mode ProgressDisplay::mode_for(std::FILE* stream, bool quiet) {
  if (quiet) return Mode::quiet;
  return isatty(fileno(stream)) ? Mode::bar : Mode::lines;
}

void ProgressDisplay::update(Stage stage, double fraction) {
  if (mode_ == Mode::quiet) return;
  const int percent = static_cast<int>(std::floor(std::clamp(fraction, 0.0, 1.0) * 100.0));
  const bool new_stage = stage != last_stage_ || last_percent_ < 0;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  if (mode_ == Mode::lines) {
    // A line at each stage start, each 25 %, and the end: enough for a log, never a flood.
    if (new_stage || percent / 25 != last_percent_ / 25 || (percent == 100 && last_percent_ != 100))
      std::fprintf(stderr, "[%7.1f s] %-18s %3d%%\n", elapsed,
                   std::string(stage_name(stage)).c_str(), percent);
  } else if (new_stage || percent != last_percent_) {
    if (new_stage && drawn_) std::fputc('\n', stderr);
    constexpr int kWidth = 30;
    const int filled = percent * kWidth / 100;
    std::fprintf(stderr, "\r%-18s [%s%s] %3d%%  %6.1f s", std::string(stage_name(stage)).c_str(),
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(kWidth - filled), ' ').c_str(), percent,
                 elapsed);
    drawn_ = true;
  }
  std::fflush(stderr);
  last_stage_ = stage;
  last_percent_ = percent;
}

void ProgressDisplay::close() {
  if (mode_ == Mode::bar && drawn_) std::fputc('\n', stderr);
  drawn_ = false;
}

}  // namespace countershade::cli
