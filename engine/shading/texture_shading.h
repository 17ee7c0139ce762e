#pragma once
// Counter-shading a scan's own texture: colour = clamp(texel x g), where g is the factor that
// counter_shade (counter_shading.h) puts on the base colour of a vertex in every amplitude mode
// (for percentile 1 + s d / N). g is given per vertex and interpolated to each texel with the
// barycentric coordinates of the triangle whose UV image covers the texel's centre: the
// vertices of the scan (the vertex resolution), or of the scan refined to the texel size, where
// occlusion was traced at the printer's resolution (engine/pipeline/texel_stage.h).
//
// The product is taken in linear light (an sRGB image is decoded, multiplied, encoded again):
// g is a ratio of reflectances. A texel whose g is exactly 1 and whose material factor is 1 is
// left bit for bit as it was, so strength 0 returns the input images unchanged.

#include <cstddef>
#include <span>
#include <vector>

#include "engine/base/image.h"
#include "engine/base/run_control.h"
#include "engine/base/textured_mesh.h"
#include "engine/shading/counter_shading.h"

namespace countershade {

/// The factor on the base colour per vertex, before clamping, exactly as counter_shade applies
/// it for these ao, shading (what the print shows: blurred, or blurred x (1 + glow)) and
/// options; base colours in options play no part. Factors of 1024 and above are returned as
/// 1024 and negative ones as 0: any 8-bit colour they multiply clamps the same.
std::vector<float> shading_gain(std::span<const float> ao, std::span<const float> shading,
                                const ShadingOptions& options);

struct TextureShading {
  std::vector<Image> images;          // one per TexturedMesh::images, counter-shaded
  std::size_t texels_shaded = 0;      // texels under some triangle (or padded next to one)
  std::size_t texels_clamped = 0;     // texels with a channel clamped to 0 or 255
  std::size_t triangles_skipped = 0;  // zero UV area, or a UV image over four times the image
};

/// Texels within this many texels of a triangle's UV image get the gain of their covered
/// neighbours, so the printer software's bilinear filtering does not blend in unshaded texels.
inline constexpr int kTexturePaddingTexels = 2;

/// The images of `textured`, each texel multiplied by its material's factor and by the gain
/// interpolated from vertex_gain (one per vertex of textured.mesh). Texels that no triangle
/// covers keep their colour times the factor. Parallel over bands of image rows, the same
/// result for any thread count; throws Canceled between bands.
TextureShading shade_textures(const TexturedMesh& textured, std::span<const float> vertex_gain,
                              const RunControl& control = {});

}  // namespace countershade
