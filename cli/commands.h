#pragma once
// Subcommands of the `countershade` command line. Each takes its own arguments (after the
// subcommand name) and returns the process exit code, to_int(ExitCode::...) of
// cli/exit_code.h.

#include <span>
#include <string_view>

namespace countershade::cli {

using Args = std::span<const std::string_view>;

int run_enhance(Args args);
int run_info(Args args);
int run_preview(Args args);    // render a preview PNG of the print
int run_printers(Args args);   // list configured printers and USB devices
int run_print(Args args);      // send a result to a printer
int run_pack(Args args);       // pack finished parts into printer builds
int run_preview(Args args);    // render a preview PNG of the print
int run_printers(Args args);   // list configured printers and USB devices
int run_print(Args args);      // send a result to a printer
int run_calibrate(Args args);  // the calibration plate and the fit of a material's radius

}  // namespace countershade::cli
