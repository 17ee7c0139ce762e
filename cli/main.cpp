// countershade: the command line over the engine. Maps the engine's typed errors to exit
// codes (cli/exit_code.h) once, here: 0 done, 2 usage, 3 unreadable or malformed input, 4 does
// not fit the build volume, 5 canceled, 1 anything else.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string_view>
#include <vector>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "engine/base/errors.h"
#include "engine/calibration/plate_photo.h"
#include "engine/packing/build_packer.h"

namespace {

constexpr const char* kUsage = R"(usage:
  countershade enhance INPUT -o OUTPUT.wrl|.ply|.3mf|.obj [--format vrml|ply|3mf|obj] [options]
      sizing:    --height-mm H | --scale S | --fit     [--orient keep|y-up|min-height]
      occlusion: --rays K  --lighting mixed|uniform|top|directional  --top-share S  --light-dir x,y,z  --spread-deg D
                 --max-ray-mm L (occluders farther away ignored)  --sampling fixed|adaptive
                 --first-rays K1 --ray-error E (adaptive: K1 rays, then up to --rays where needed)
      scatter:   --sss heat --radius-mm R [--thin-light on|off] | --sss laplacian --iterations N
      colour:    --strength S  --amplitude optimised|balanced|percentile  --occlusion-share K  --glow-gain G  --base-color r,g,b|scan
      print:     --printer-model z450|projet-cjp-660pro|projet-cjp-860pro|hp-jet-fusion-580|FILE.json
                 --layer-mm (one of the printer's; 0.102|0.089 on the z450)
      texture:   --texture-resolution texel|vertex (texel: shading --texel-mm apart, 0.1 by default)
      outputs:   --report FILE.json  --fields FILE.ply
      other:     --params FILE.json  --seed N  --threads N  --quiet
  countershade info INPUT [--height-mm H | --scale S | --fit] [--orient keep|y-up|min-height]
                    [--printer-model NAME|FILE.json] [--layer-mm L] [--json]
  countershade preview INPUT -o FILE.png --kind plain|enhanced|opaque|color [--view front|back|left|right|top|x,y,z] [--size 512] [--score] [enhance options]
  countershade printers [--config FILE] [--printer NAME=URI]
  countershade print RESULT.wrl --printer NAME [--config FILE]
  countershade pack PART.ply|PART.wrl ... -o BUILD.wrl|.3mf [--gap-mm 2] [--rotate quarter|none|free]
                    [--rotate-step-deg 15] [--voxel-mm 1]
                    [--printer-model NAME|FILE.json] [--layer-mm L] [--report BUILD.json] [--preview TOP.png]
                    [--preview-side SIDE.png] [--quiet]
  countershade calibrate make -o PLATE.wrl|.ply [--size-mm 70]
  countershade calibrate fit PHOTO.png [--light uniform|top] [--size-mm 70] [--json FILE.json]
                    [--no-glow] [--fixed-amplitude] [--rays K] [--min-radius-mm 0.02] [--max-radius-mm 3]
                    [--threads N] [--quiet]

INPUT: .ply (ascii/binary, tristrips), .obj, .off, .stl, .drc, .wrl (VRML 2.0). Sizes are in millimetres.
exit codes: 0 done, 2 usage, 3 unreadable input, 4 does not fit the build volume, 5 canceled.
)";

using countershade::cli::ExitCode;
using countershade::cli::to_int;

int usage_error(const char* message) {
  std::fprintf(stderr, "countershade: %s\n\n%s", message, kUsage);
  return to_int(ExitCode::usage);
}

/// The error's message on stderr; the exit code for its kind.
int failed(ExitCode code, const std::exception& e) {
  std::fprintf(stderr, "countershade: %s\n", e.what());
  return to_int(code);
}

int dispatch(std::string_view command, countershade::cli::Args rest) {
  using namespace countershade::cli;
  if (command == "enhance") return run_enhance(rest);
  if (command == "info") return run_info(rest);
  if (command == "preview") return run_preview(rest);
  if (command == "printers") return run_printers(rest);
  if (command == "print") return run_print(rest);
  if (command == "pack") return run_pack(rest);
  if (command == "calibrate") return run_calibrate(rest);
  if (command == "help" || command == "--help" || command == "-h") {
    std::fputs(kUsage, stdout);
    return to_int(ExitCode::ok);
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
    return failed(ExitCode::usage, e);
  } catch (const MeshFormatError& e) {
    return failed(ExitCode::bad_input, e);
  } catch (const InvalidMeshError& e) {
    return failed(ExitCode::bad_input, e);
  } catch (const ReportError& e) {
    // A --report file that is JSON but not a report: unreadable input, like a broken mesh.
    return failed(ExitCode::bad_input, e);
  } catch (const PhotoError& e) {
    // A calibration photo that cannot be registered or linearised: unusable input.
    return failed(ExitCode::bad_input, e);
  } catch (const DoesNotFitError& e) {
    return failed(ExitCode::does_not_fit, e);
  } catch (const PartDoesNotFitError& e) {
    return failed(ExitCode::does_not_fit, e);
  } catch (const Canceled&) {
    std::fprintf(stderr, "countershade: canceled, no output written\n");
    return to_int(ExitCode::canceled);
  } catch (const IoError& e) {
    return failed(ExitCode::bad_input, e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "countershade: error: %s\n", e.what());
    return to_int(ExitCode::other);
  }
}
