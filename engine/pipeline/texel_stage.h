#pragma once
// Counter-shading a texture at the resolution the print can show, not the scan's vertices'.
//
// The texel size: Params::texture.texel_mm at the printed size (0.1 mm by default, a little
// coarser than the Z450's 0.085 x 0.056 mm dot pitch), never finer than the texture's own
// texels (finer shading than the image can hold is traced for nothing), and stopped by a
// vertex budget (memory: about 300 bytes a shading vertex, so 2M vertices stay near 600 MB).
//
// The shading points: the placed mesh with its edges split until none is longer than the
// texel size (engine/geometry/edge_refinement.h). Ambient occlusion is traced at their
// vertices against the input's own ray scene (they lie on its faces), with the normals of the
// input vertices interpolated. Shading points, not texel centres: a point on a UV seam is one
// vertex for both sides, so both sides get the same value, where two texel centres would get
// two independent Monte-Carlo estimates that differ by the sampling noise (a few 8-bit steps).
//
// The blur: the scattering is a Gaussian of sigma = radius_mm, so its output is smooth at that
// scale whatever detail the occlusion has. It is computed on the input mesh, from the fine
// occlusion projected onto the input vertices (the mean over each vertex's hat function,
// weighted by the shading vertices' areas: the same area-weighted mean as the fine field, so
// grooves between vertices darken the blur as they should), and interpolated back to the
// shading vertices. Blurring on the refined mesh would give the same field to within the
// interpolation error, about (h / radius)^2 / 8 of its contrast for input edges h, for ten to a
// hundred times the vertices. Where the input's edges are longer than the radius the
// interpolated blur is too smooth; the report gives the input's mean edge so that it shows.
//
// The gain per shading vertex then comes out of the same amplitude code as the vertex path
// (shading_gain), and is rasterised into the texels by shade_textures.

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/ray_scene.h"
#include "engine/base/run_control.h"
#include "engine/base/textured_mesh.h"
#include "engine/geometry/edge_refinement.h"
#include "engine/shading/counter_shading.h"

namespace countershade {

struct TexelShadingInputs {
  const TexturedMesh* mesh_mm = nullptr;  // placed, with UVs and materials (images unused)
  std::span<const Vec3f> normals;         // unit, per vertex of mesh_mm
  const RayScene* scene = nullptr;        // of mesh_mm
  AoOptions ao;
  std::span<const float> vertex_ao;  // fallback for vertices on no face
  /// The scattering blur of a field per vertex of mesh_mm, as the vertex path does it.
  std::function<std::vector<float>(std::span<const float>)> blur;
  std::span<const float> glow, thin;  // per vertex of mesh_mm, or empty
  bool print_with_glow = false;       // the amplitude compares with blurred x (1 + glow) + thin
  /// The share of the occlusion difference the gain restores (params.h, occlusion_share).
  double occlusion_share = 1.0;
  ShadingOptions shading;  // base colours play no part
  double texel_mm = 0.1;
  std::size_t max_vertices = 2000000;
};

struct TexelShading {
  RefinedMesh refined;
  std::vector<float> ao, blurred, gain;  // per vertex of refined.mesh
  double texel_mm = 0;                   // the edge limit used
  std::size_t rays = 0;                  // occlusion rays traced
  double ao_seconds = 0;
};

/// The finest mm per texel among the images (0 for none), as shade_texture reports them.
double finest_texel_mm(std::span<const double> mm_per_texel);

TexelShading texel_shading(const TexelShadingInputs& in, const RunControl& control = {});

}  // namespace countershade
