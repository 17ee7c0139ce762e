#pragma once
// What a preview of a finished job needs, kept beside its results so that previews can be
// rendered later, by another process, without running the pipeline again: the placed mesh
// (mm), its accessibility, blurred accessibility, convexity glow and thin light, the colours
// to print and the base albedo per vertex. Stored as binary PLY (positions, faces, uchar
// colours = the printed colours, float properties ao, blurred, base_r, base_g, base_b, glow,
// thin), written atomically. Glow and thin light are there only when the job modelled them;
// files written before either existed still read.
//
// The colours go through 8 bits as in the printed files, so a preview rendered from these
// inputs shows what is printed; one rendered from the in-memory Result may differ from it by
// under half an 8-bit step of colour.

#include <filesystem>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/image.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/pipeline/enhance.h"
#include "engine/preview/preview.h"

namespace countershade {

struct PreviewInputs {
  TriangleMesh mesh_mm;
  std::vector<float> ao;             // accessibility, 1 = fully lit
  std::vector<float> blurred;        // ao after the scattering simulation
  std::vector<float> glow;           // the convexity glow, or empty (none modelled)
  std::vector<float> thin;           // the thin light, or empty (none modelled)
  std::vector<Color3f> colors;       // the colours to print
  std::vector<Color3f> base_colors;  // the base albedo (the job's base colour, or the scan's)
};

/// Writes a job's preview inputs; IoError when the file cannot be written.
void write_preview_inputs(const std::filesystem::path& path, const Result& result);
/// Reads them back; MeshFormatError naming the file and the missing property for a file that
/// is not one write_preview_inputs wrote, IoError when it cannot be opened.
PreviewInputs read_preview_inputs(const std::filesystem::path& path,
                                  const RunControl& control = {});

/// The per-vertex appearance of a preview kind (preview.h) from stored inputs.
std::vector<Color3f> preview_appearance(const PreviewInputs& inputs, PreviewKind kind);

}  // namespace countershade
