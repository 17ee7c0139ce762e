#pragma once
// The process exit codes of `countershade`, one per kind of outcome, so that scripts can tell
// a bad flag from a bad file from a model too large for the printer. The numbers are part of
// the command line's interface: never renumber them.

namespace countershade::cli {

enum class ExitCode : int {
  ok = 0,            // done
  other = 1,         // anything not listed below (a printer refused the job, an internal error)
  usage = 2,         // unknown command, bad flag or parameter value
  bad_input = 3,     // unreadable or malformed input file
  does_not_fit = 4,  // the model does not fit the build volume
  canceled = 5,      // stopped by Ctrl-C or SIGTERM; no output written
};

/// The value handed to the operating system.
constexpr int to_int(ExitCode code) {
  return static_cast<int>(code);
}

}  // namespace countershade::cli
