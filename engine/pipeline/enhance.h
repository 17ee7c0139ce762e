#pragma once
// The engine's front door: counter-shade a scanned mesh for printing. read -> prepare ->
// size -> ambient occlusion -> scattering -> shading, with progress and cancellation through
// RunControl. Thread-safe: concurrent calls share nothing but the process's Embree device.

#include <filesystem>
#include <optional>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/base/textured_mesh.h"
#include "engine/geometry/prepare.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/print_size.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/output_format.h"
#include "engine/pipeline/enhance_report.h"
#include "engine/pipeline/params.h"
#include "engine/shading/detail_score.h"

namespace countershade {

struct Result {
  TriangleMesh mesh_mm;  // cleaned and placed for printing, in mm; input vertex order
  std::vector<std::uint32_t> source_vertex;  // input index of each vertex
  std::vector<float> ao;                     // accessibility, 1 = fully lit
  std::size_t ao_rays_cast = 0;              // the rays traced for it
  std::vector<float> blurred;                // ao after the scattering simulation
  std::vector<float> glow;        // convexity glow (optimised amplitude, heat model), else empty
  std::vector<float> thin;        // thin light (scattering.thin_light, heat model), else empty
  std::vector<float> difference;  // ao - what the print shows: blurred x (1 + glow) + thin
  std::vector<Color3f> colors;    // the colours to print
  /// Textured input only: mesh_mm with each triangle's texture coordinates and material, and
  /// the counter-shaded images (engine/pipeline/texture_stage.h).
  std::optional<TexturedMesh> textured_mm;
  /// Textured input only: its images as read (textured_mm's are counter-shaded), what the
  /// plain and opaque previews show under the print's light (engine/preview/preview.h).
  std::vector<TextureImage> scan_images;
  Params params;  // as applied
  Placement placement;
  PrepareReport prepare_report;
  PrintEstimate estimate;
  PartMeasures measures;
  /// The whole report: parameters, counts, estimates, AO statistics, seconds per stage.
  EnhanceReport report;
};

/// Runs the pipeline on a mesh already in memory (input units).
Result enhance(TriangleMesh mesh, const Params& params, const RunControl& control = {});
/// Runs the pipeline on a textured scan in memory (input units), shaded in its texture unless
/// params set a base colour (as enhance_file does for a textured file).
Result enhance(const TexturedMesh& textured, const Params& params, const RunControl& control = {});
/// Reads the file and runs the pipeline; the report records the input file and format. A
/// textured scan (engine/io/textured_reader.h) is shaded in its texture, and its scan colours
/// are the base colour unless params set base_color.
Result enhance_file(const std::filesystem::path& input, const Params& params,
                    const RunControl& control = {});

/// Writes the result in `format` (engine/io/output_format.h). A textured result is written as
/// a VRML with ImageTextures, its PNGs beside it first (texture_files), as a 3MF with its
/// counter-shaded images inside, or as a PLY or OBJ with vertex colours baked from the
/// counter-shaded texture.
void write_result(const std::filesystem::path& output, const Result& result, OutputFormat format);
/// The same in the format of the path's extension; throws ParamError("output") for another.
void write_result(const std::filesystem::path& output, const Result& result);

/// Binary PLY with the float fields ao, blurred, difference and (when computed) glow and thin,
/// for inspection.
void write_fields(const std::filesystem::path& output, const Result& result);

/// The detail score of a finished run (its scattering options and base colours). heat: a
/// solver already built for result.mesh_mm, reused for the heat model (else one is built).
DetailScore detail_score(const Result& result, const RunControl& control = {},
                         const HeatDiffusion* heat = nullptr);

}  // namespace countershade
