#include "cli/cli_run.h"

#include <cstdio>

#include "cli/arguments.h"

namespace countershade::cli {

CliRun::CliRun(bool quiet, const std::optional<std::string>& threads_flag)
    : display_(ProgressDisplay::mode_for(stderr, quiet)) {
  control_.stop = cancellation_.token();
  control_.threads =
      threads_flag ? static_cast<int>(Arguments::to_integer(*threads_flag, "--threads")) : 0;
  if (control_.threads < 0) throw UsageError("--threads must be 0 (all) or more");
  control_.on_progress = [this](Stage stage, double fraction) { display_.update(stage, fraction); };
}

Result CliRun::enhance(const std::filesystem::path& input, const Params& params) {
  try {
    return enhance_file(input, params, control_);
  } catch (...) {
    display_.close();
    throw;
  }
}

}  // namespace countershade::cli
