#pragma once
// Shows engine progress on stderr: a redrawn bar on a terminal, plain lines otherwise (logs,
// CI), or nothing with --quiet.

#include <chrono>
#include <cstdio>
#include <string>

#include "engine/base/run_control.h"

namespace countershade::cli {

class ProgressDisplay {
 public:
  enum class Mode { bar, lines, quiet };
  explicit ProgressDisplay(Mode mode);
  /// Bar on a terminal, lines otherwise; quiet wins.
  static Mode mode_for(std::FILE* stream, bool quiet);

  void update(Stage stage, double fraction);
  /// Ends the bar's line so later output starts on a fresh line.
  void close();

 private:
  Mode mode_;
  Stage last_stage_ = Stage::read;
  int last_percent_ = -1;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace countershade::cli
