#pragma once
// What a long-running subcommand needs around the engine: Ctrl-C as cancellation, a progress
// display, and a RunControl wired to both with the --threads budget.

#include <filesystem>
#include <optional>
#include <string>

#include "cli/progress_display.h"
#include "cli/signal_cancellation.h"
#include "engine/pipeline/enhance.h"

namespace countershade::cli {

class CliRun {
 public:
  /// threads_flag: the value of --threads, if given (0 = all hardware threads).
  CliRun(bool quiet, const std::optional<std::string>& threads_flag);
  CliRun(const CliRun&) = delete;
  CliRun& operator=(const CliRun&) = delete;

  const RunControl& control() const { return control_; }
  ProgressDisplay& display() { return display_; }
  /// enhance_file, with the progress line closed before an error is printed.
  Result enhance(const std::filesystem::path& input, const Params& params);

 private:
  SignalCancellation cancellation_;
  ProgressDisplay display_;
  RunControl control_;
};

}  // namespace countershade::cli
