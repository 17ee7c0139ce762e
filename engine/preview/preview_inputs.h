#pragma once
// What a preview of a finished job needs, kept beside its results so that previews can be
// rendered later, by another process, without running the pipeline again: the placed mesh
// (mm), its accessibility, blurred accessibility, convexity glow and thin light, the colours
// to print and the base albedo per vertex. Stored as binary PLY (positions, faces, uchar
// colours = the printed colours, float properties ao, blurred, base_r, base_g, base_b, glow,
// thin), written atomically. Glow and thin light are there only when the job modelled them;
// files written before either existed still read.
//
// A textured job's previews need its texture too: its texture coordinates, materials and both
// images (the scan's and the counter-shaded) go into a second file beside the PLY
// (preview_texture_file.h, STEM.texture), written before the PLY, whose header names it
// (`comment preview_texture NAME`): a PLY that names one is textured, and the texture file
// must be there and belong to it. PLYs written before textured previews name none and read as
// before.
//
// The colours go through 8 bits as in the printed files, so a preview rendered from these
// inputs shows what is printed; one rendered from the in-memory Result may differ from it by
// under half an 8-bit step of colour.

#include <filesystem>
#include <optional>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/image.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/pipeline/enhance.h"
#include "engine/preview/preview.h"
#include "engine/preview/preview_texture_file.h"

namespace countershade {

struct PreviewInputs {
  TriangleMesh mesh_mm;
  std::vector<float> ao;                  // accessibility, 1 = fully lit
  std::vector<float> blurred;             // ao after the scattering simulation
  std::vector<float> glow;                // the convexity glow, or empty (none modelled)
  std::vector<float> thin;                // the thin light, or empty (none modelled)
  std::vector<Color3f> colors;            // the colours to print
  std::vector<Color3f> base_colors;       // the base albedo (the job's base colour, or the scan's)
  std::optional<PreviewTexture> texture;  // a textured job's texture, else none
};

/// Writes a job's preview inputs; IoError when the file cannot be written.
void write_preview_inputs(const std::filesystem::path& path, const Result& result);
/// Reads them back; MeshFormatError naming the file and the missing property for a file that
/// is not one write_preview_inputs wrote (or a texture file that is not one, or not of this
/// mesh), IoError when one of them cannot be opened.
PreviewInputs read_preview_inputs(const std::filesystem::path& path,
                                  const RunControl& control = {});

/// The per-vertex appearance of a preview kind (preview.h) from stored inputs.
std::vector<Color3f> preview_appearance(const PreviewInputs& inputs, PreviewKind kind);
/// The per-pixel appearance of a textured job's preview (inputs.texture set), which keeps
/// references to inputs.
TexturedAppearance textured_appearance(const PreviewInputs& inputs, PreviewKind kind);

/// Renders options.kind from stored inputs with a renderer of inputs.mesh_mm: from the texture
/// when the job had one.
Image render_preview(const PreviewRenderer& renderer, const PreviewInputs& inputs,
                     const PreviewOptions& options, const RunControl& control = {});

}  // namespace countershade
