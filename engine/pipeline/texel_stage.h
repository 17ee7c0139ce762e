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
// scale whatever detail the occlusion has. It is computed on a blur mesh, from the fine
// occlusion projected onto its vertices (the mean over each vertex's hat function, weighted by
// the shading vertices' areas: the same area-weighted mean as the fine field, so grooves
// between vertices darken the blur as they should), and interpolated back to the shading
// vertices. The blur mesh is the input refined until no edge is longer than the radius (the
// input itself where it is that fine already), and the shading mesh is the blur mesh refined to
// the texel size, so every shading vertex lies in one blur-mesh triangle.
// Why: a mesh cannot carry a Gaussian much narrower than its edges, and projecting onto hat
// functions and interpolating back blurs by their width too, so a blur on the input where its
// edges are longer than the radius (a coarse scan, or parts of the bunny at 50 mm with
// R = 0.5 mm: a quarter of its edges are over 0.56 mm) is too wide by up to h / R. Measured on
// a step across a plate of two triangles 20 mm wide, R = 1 mm (texel_stage_test.cpp), the
// largest difference from the analytic erf profile: 0.48 blurred on the plate's four vertices,
// 0.18 with 2.5 mm edges, 0.06 with 1.25 mm, 0.036 with edges up to R and 0.037 on the shading
// mesh itself (the heat scheme's own error, scattering.h, is the floor). The blur mesh is never
// finer than the shading mesh (the fine field is only known at its vertices): where the texels
// are coarser than the radius, the blur is as wide as they are.
//
// Occlusion at the shading vertices that are input vertices (the first ones) is the vertex
// path's, already traced with the same options. The others are traced coarse to fine, pass by
// pass of the refinement, and only where the occlusion is not linear: a midpoint of an input
// edge is always traced, a finer one only where a traced end of the edge it splits came out
// off the mean of its own edge's ends by more than twice the sampling noise (1 / sqrt(rays));
// elsewhere it is that mean. Detail finer than an input edge is traced where it shows at the
// first split, and flat or evenly curved parts cost three points per input vertex instead of
// tens. (Tracing everywhere, TexelShadingInputs::adaptive = false, also prints the estimate's
// own noise at every shading point: speckle the vertex path does not have.)
//
// Progress: Stage::texture, the refinement to 5 %, the occlusion from 5 to 90 %, the blur to
// 93 %, the detail scores (when asked) to 97 %; the rasterisation (texture_stage.h) ends it.
// Every step checks for cancellation, and the result is only returned whole.
//
// The gain per shading vertex then comes out of the same amplitude code as the vertex path
// (shading_gain), and is rasterised into the texels by shade_textures.

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/ray_scene.h"
#include "engine/base/run_control.h"
#include "engine/base/textured_mesh.h"
#include "engine/geometry/edge_refinement.h"
#include "engine/shading/counter_shading.h"
#include "engine/shading/detail_score.h"

namespace countershade {

/// The blur mesh's longest edge over the scattering radius (above, "Why").
inline constexpr double kBlurEdgePerRadius = 1.0;

struct TexelShadingInputs {
  const TexturedMesh* mesh_mm = nullptr;  // placed, with UVs and materials (images unused)
  std::span<const Vec3f> normals;         // unit, per vertex of mesh_mm
  const RayScene* scene = nullptr;        // of mesh_mm
  AoOptions ao;
  /// The vertex path's occlusion, traced with the options `ao`: reused at the shading points
  /// that are input vertices, and the value of vertices on no face.
  std::span<const float> vertex_ao;
  /// The scattering blur of a field per vertex of mesh_mm, as the vertex path does it.
  std::function<std::vector<float>(std::span<const float>)> blur;
  /// The heat model's radius (mm): where mesh_mm's edges are longer than it the blur
  /// runs on a refined mesh with a heat solver of its own. 0 (the laplacian model, whose
  /// iterations count mesh_mm's edges): always `blur` on mesh_mm.
  double blur_radius_mm = 0;
  std::span<const float> glow, thin;  // per vertex of mesh_mm, or empty
  bool print_with_glow = false;       // the amplitude compares with blurred x (1 + glow) + thin
  /// The share of the occlusion difference the gain restores (params.h, occlusion_share).
  double occlusion_share = 1.0;
  ShadingOptions shading;  // base colours play no part
  double texel_mm = 0.1;
  std::size_t max_vertices = 2000000;
  /// The vertex path's gain per vertex of mesh_mm, or empty. Given, the stage also scores
  /// both outputs at the shading points (texture_detail_score): this texture's gain and
  /// vertex_gain interpolated, against the occlusion traced there, the band's blur through a
  /// heat solver on the blur mesh.
  std::span<const float> vertex_gain;
  /// Trace occlusion only where it is not linear between coarser points (above); false traces
  /// every shading point.
  bool adaptive = true;
};

/// The stage's two meshes: the blur mesh (mesh_mm refined to blur_edge_mm, its blends over
/// mesh_mm's vertices) and the shading mesh (the blur mesh refined to texel_mm, its blends over
/// the blur mesh's vertices).
struct TexelMeshes {
  RefinedMesh blur, shading;
};

/// blur_edge_mm <= 0: the blur mesh is mesh_mm. max_vertices bounds the shading mesh.
TexelMeshes texel_meshes(const TexturedMesh& mesh_mm, double texel_mm, double blur_edge_mm,
                         std::size_t max_vertices, const RunControl& control = {});

/// The blur of a field given per shading vertex: projected onto the blur mesh's vertices
/// (`fallback`, per blur-mesh vertex, where no shading vertex touches one), blurred there by
/// `blur`, and interpolated back to the shading vertices.
std::vector<float> blur_at_shading_points(
    const TexelMeshes& meshes, std::span<const float> fine, std::span<const float> fallback,
    const std::function<std::vector<float>(std::span<const float>)>& blur);

struct TexelShading {
  RefinedMesh refined;  // the shading mesh, its blends over mesh_mm's vertices
  // Per vertex of refined.mesh: occlusion, its blur, what the print shows (the blur with the
  // glow and thin light given, as the detail score predicts it) and the gain.
  std::vector<float> ao, blurred, shading, gain;
  double texel_mm = 0;            // the edge limit used
  std::size_t blur_vertices = 0;  // of the blur mesh
  std::size_t traced_points = 0;  // shading points whose occlusion was traced
  std::size_t rays = 0;           // occlusion rays traced
  double ao_seconds = 0;
  /// With TexelShadingInputs::vertex_gain: the scores of the texture and of the vertex output.
  std::optional<DetailScore> detail_score, vertex_detail_score;
  double detail_score_seconds = 0;
};

/// The finest mm per texel among the images (0 for none), as shade_texture reports them.
double finest_texel_mm(std::span<const double> mm_per_texel);

TexelShading texel_shading(const TexelShadingInputs& in, const RunControl& control = {});

}  // namespace countershade
