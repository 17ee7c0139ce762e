#pragma once
// Reading colours out of a textured mesh's images: the 8-bit sRGB <-> linear conversions, and
// per-vertex colours sampled from the texture (the scan's colours as base colours for the
// per-vertex shading, and the enhanced texture baked into a PLY's vertex colours).

#include <cstdint>
#include <span>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/image.h"
#include "engine/base/textured_mesh.h"

namespace countershade {

/// Linear value of an 8-bit channel in `encoding` (sRGB's piecewise curve, or v / 255).
float decode_channel(std::uint8_t value, ColorEncoding encoding);
/// Nearest 8-bit code of a linear value in [0, 1] (clamped). encode(decode(b)) == b for all b.
std::uint8_t encode_channel(float linear, ColorEncoding encoding);

/// Bilinear sample (wrapping, as UVs outside [0, 1] repeat) of `image` at uv, linear RGB.
Color3f sample_linear(const Image& image, ColorEncoding encoding, TexCoord uv);

/// What the values of sampled vertex colours are: linear light, or the image's own 8-bit codes
/// / 255 (sRGB for photos: what a viewer of vertex colours shows like the texture, and how the
/// engine reads a PLY's vertex colours).
enum class SampledValues { linear, encoded };

/// Per vertex of textured.mesh, the mean over the corners that use it of its material's
/// colour there: factor x image(uv), averaged in linear light. `images` replaces
/// textured.images when given (the counter-shaded ones). Vertices of no triangle get the first
/// material's factor.
std::vector<Color3f> vertex_colors_from_texture(const TexturedMesh& textured,
                                                std::span<const Image> images = {},
                                                SampledValues values = SampledValues::linear);

}  // namespace countershade
