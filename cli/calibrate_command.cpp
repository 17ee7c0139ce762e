// `countershade calibrate make|fit`: the material calibration plate and the fit of the
// material's scattering radius from a photo of it (engine/calibration/, issue 11).
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include <tbb/task_arena.h>

#include "cli/arguments.h"
#include "cli/cli_run.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "engine/calibration/calibration_plate.h"
#include "engine/calibration/plate_photo.h"
#include "engine/calibration/radius_fit.h"
#include "engine/io/mesh_writer.h"
#include "engine/io/png_reader.h"

namespace countershade::cli {
namespace {

std::string lower_extension(const std::filesystem::path& p) {
  auto ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

PlateOptions plate_options(Arguments& a) {
  PlateOptions options;
  if (auto v = a.value("--size-mm")) options.width_mm = Arguments::to_number(*v, "--size-mm");
  return options;
}

int run_make(Arguments& a) {
  std::optional<std::string> out = a.value("-o");
  if (!out) out = a.value("--output");
  const bool quiet = a.flag("--quiet");
  const PlateOptions options = plate_options(a);
  if (!a.positionals().empty()) throw UsageError("calibrate make takes no positional argument");
  if (!out) throw UsageError("calibrate make needs -o PLATE.wrl or PLATE.ply");
  const std::string ext = lower_extension(*out);
  if (ext != ".wrl" && ext != ".ply")
    throw UsageError("-o " + *out + ": the output must end in .wrl or .ply");
  const CalibrationPlate plate = calibration_plate(options);
  const PlateMesh mesh = plate_mesh(plate);
  try {
    if (ext == ".wrl")
      write_vrml(*out, mesh.mesh, mesh.colors);
    else
      write_ply(*out, mesh.mesh, mesh.colors);
  } catch (const IoError& e) {
    throw std::runtime_error(std::string("cannot write the plate: ") + e.what());
  }
  if (!quiet) {
    std::printf("wrote %s: calibration plate %.0f x %.0f x %.0f mm, %zu vertices\n", out->c_str(),
                plate.width_mm, plate.depth_mm, plate.thickness_mm, mesh.mesh.vertex_count());
    std::printf("features (x of the axis, width, depth in mm):\n");
    for (const PlateFeature& f : plate.features) {
      std::printf("  %-6s x %6.2f  width %.2f  depth %.2f\n",
                  f.kind == PlateFeature::Kind::groove ? "groove" : "bump", f.centre_x_mm,
                  f.width_mm, f.depth_mm);
    }
    std::printf(
        "photograph it from above, wedge at the bottom, and run: countershade calibrate "
        "fit PHOTO.png%s\n",
        options.width_mm == PlateOptions{}.width_mm ? "" : " --size-mm <the same size>");
  }
  return to_int(ExitCode::ok);
}

Lighting photo_light(const std::string& name) {
  if (name == "uniform") return Lighting{.model = Lighting::Model::uniform};
  if (name == "top") return Lighting{.model = Lighting::Model::top};
  throw UsageError("--light must be uniform or top, not '" + name + "'");
}

int run_fit(Arguments& a) {
  const auto json_path = a.value("--json");
  const auto threads = a.value("--threads");
  RadiusFitOptions options;
  options.model.lighting = photo_light(a.value("--light").value_or("uniform"));
  if (auto v = a.value("--rays")) {
    options.model.rays = static_cast<int>(Arguments::to_integer(*v, "--rays"));
    if (options.model.rays < 16 || options.model.rays > 65536)
      throw UsageError("--rays must be 16 .. 65536");
  }
  options.model.glow = !a.flag("--no-glow");
  options.free_amplitude = !a.flag("--fixed-amplitude");
  if (auto v = a.value("--min-radius-mm"))
    options.min_radius_mm = Arguments::to_number(*v, "--min-radius-mm");
  if (auto v = a.value("--max-radius-mm"))
    options.max_radius_mm = Arguments::to_number(*v, "--max-radius-mm");
  const bool quiet = a.flag("--quiet");
  const PlateOptions plate_opts = plate_options(a);
  const auto photos = a.positionals();
  if (photos.size() != 1) throw UsageError("calibrate fit takes exactly one PHOTO.png");
  const CalibrationPlate plate = calibration_plate(plate_opts);
  const PlatePhoto photo = register_plate_photo(read_png(photos[0]), plate, photos[0]);

  // Progress is not shown: the fit runs many short blurs, which a bar would only flicker.
  CliRun run(true, threads);
  RadiusFit fit;
  const auto work = [&] { fit = fit_radius(photo, plate, options, run.control()); };
  if (run.control().threads > 0)
    tbb::task_arena(run.control().threads).execute(work);
  else
    work();
  if (json_path) {
    try {
      write_file_atomically(*json_path, to_json(fit).dump(2) + "\n");
    } catch (const IoError& e) {
      throw std::runtime_error(std::string("cannot write the fit: ") + e.what());
    }
  }
  if (!quiet) std::fputs(to_text(fit).c_str(), stdout);
  return to_int(ExitCode::ok);
}

}  // namespace

int run_calibrate(Args args) {
  if (args.empty()) throw UsageError("calibrate needs a subcommand: make or fit");
  Arguments a(args.subspan(1));
  if (args[0] == "make") return run_make(a);
  if (args[0] == "fit") return run_fit(a);
  throw UsageError("calibrate: unknown subcommand '" + std::string(args[0]) + "' (make or fit)");
}

}  // namespace countershade::cli
