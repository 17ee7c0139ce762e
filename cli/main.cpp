// countershade: the command line over the engine. Maps the engine's typed errors to exit
// codes once, here: 0 done, 2 usage, 3 unreadable or malformed input, 4 does not fit the
// build volume, 5 cancelled, 1 anything else.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string_view>
#include <vector>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "engine/base/errors.h"

namespace {

constexpr const char* kUsage = R"(usage:
  countershade enhance INPUT -o OUTPUT.wrl|.ply [options]
      sizing:    --height-mm H | --scale S | --fit     [--orient keep|y-up|min-height]
      occlusion: --rays K  --lighting uniform|top|directional  --light-dir x,y,z  --spread-deg D
      scatter:   --sss heat --radius-mm R | --sss laplacian --iterations N
      colour:    --strength S  --amplitude percentile|balanced  --base-color r,g,b|scan
      print:     --layer-mm 0.102|0.089
      outputs:   --report FILE.json  --fields FILE.ply
      other:     --params FILE.json  --seed N  --threads N  --quiet
  countershade info INPUT [--height-mm H] [--layer-mm L] [--json]
  countershade preview INPUT -o FILE.png --kind plain|enhanced|opaque|color [--view front|back|left|right|top|x,y,z] [--size 512] [--score] [enhance options]
  countershade printers [--config FILE] [--printer NAME=URI]
  countershade print RESULT.wrl --printer NAME [--config FILE]

INPUT: .ply (ascii/binary, tristrips), .obj, .off, .stl, .drc. Sizes are in millimetres.
exit codes: 0 done, 2 usage, 3 unreadable input, 4 does not fit the build volume, 5 cancelled.
)";

int usage_error(const char* message) {
  std::fprintf(stderr, "countershade: %s\n\n%s", message, kUsage);
  return 2;
}

int dispatch(std::string_view command, countershade::cli::Args rest) {
  using namespace countershade::cli;
  if (command == "enhance") return run_enhance(rest);
  if (command == "info") return run_info(rest);
  if (command == "preview") return run_preview(rest);
  if (command == "printers") return run_printers(rest);
  if (command == "print") return run_print(rest);
  if (command == "help" || command == "--help" || command == "-h") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  throw UsageError("unknown command '" + std::string(command) + "'");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace countershade;
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  if (args.empty()) return usage_error("no command given");
  try {
    return dispatch(args[0], cli::Args(args).subspan(1));
  } catch (const cli::UsageError& e) {
    return usage_error(e.what());
  } catch (const ParamError& e) {
    std::fprintf(stderr, "countershade: %s\n", e.what());
    return 2;
  } catch (const MeshFormatError& e) {
    std::fprintf(stderr, "countershade: %s\n", e.what());
    return 3;
  } catch (const DoesNotFitError& e) {
    std::fprintf(stderr, "countershade: %s\n", e.what());
    return 4;
  } catch (const Cancelled&) {
    std::fprintf(stderr, "countershade: cancelled, no output written\n");
    return 5;
  } catch (const IoError& e) {
    std::fprintf(stderr, "countershade: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "countershade: error: %s\n", e.what());
    return 1;
  }
}
