#pragma once
// Helpers for the preview tests: a PNG decoder (libpng's simplified API, independent of the
// engine's encoder) and results built by hand with known fields.

#include <png.h>

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "engine/base/image.h"
#include "engine/geometry/print_size.h"
#include "engine/pipeline/enhance.h"
#include "support/test_meshes.h"

namespace countershade::testing {

/// Decodes an 8-bit RGB PNG; nullopt when libpng refuses it.
inline std::optional<Image> decode_png(std::span<const std::byte> bytes) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size())) return std::nullopt;
  png.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> buffer(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, buffer.data(), 0, nullptr)) {
    png_image_free(&png);
    return std::nullopt;
  }
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  for (std::size_t i = 0; i < image.pixels().size(); ++i)
    image.pixels()[i] = {buffer[3 * i], buffer[3 * i + 1], buffer[3 * i + 2]};
  return image;
}

/// Moves the mesh so that its bounding box's minimum corner is the origin, as placed parts are.
inline void place_at_origin(TriangleMesh& mesh) {
  const BoundingBox box = bounding_box(mesh.positions);
  const Vec3f shift(box.min);
  for (auto& p : mesh.positions) p -= shift;
}

/// A result with uniform fields: ao = blurred = irradiance, every colour the same.
inline Result uniform_result(TriangleMesh mesh_mm, float irradiance = 1.0f,
                             Color3f color = {0.5f, 0.5f, 0.5f}) {
  place_at_origin(mesh_mm);
  Result r;
  const std::size_t n = mesh_mm.vertex_count();
  r.ao.assign(n, irradiance);
  r.blurred.assign(n, irradiance);
  r.difference.assign(n, 0.0f);
  r.colors.assign(n, color);
  r.params.base_color = color;
  r.mesh_mm = std::move(mesh_mm);
  return r;
}

}  // namespace countershade::testing
