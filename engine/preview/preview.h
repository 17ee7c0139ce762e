#pragma once
// Pictures of the print before it is printed: the placed part rendered with Embree primary
// rays through an orthographic camera, per-vertex appearance interpolated barycentrically,
// on a neutral background with a scale bar. The appearance is baked on the vertices (no light
// at render time, as the paper renders fig. 3), so a preview shows exactly what the model
// predicts:
//   plain:    base albedo x print shading       - the uniform-colour print, scattering included
//   enhanced: counter-shaded colour x print shading - the enhanced print
//   opaque:   base albedo x irradiance          - the ideal, no scattering: the target
//   color:    the counter-shaded colour alone, unlit (the paper's fig. 3 right)
// Irradiance is the accessibility field (1 = fully lit) of the job's lighting environment.
// The print shading is the model the fidelity benchmark validated against a path tracer
// (tests/fidelity/README.md): the irradiance blurred by the scattering simulation at the
// printed size, times 1 + the material's convexity glow (engine/shading/convexity_glow.h;
// blurred alone for a job without a glow field). The base albedo is the job's base colour, or
// the scan's colours when the job used them.
//
// A textured result (Result::textured_mm) is rendered texel by texel instead
// (engine/preview/textured_appearance.h): plain and opaque show the scan's own texture, enhanced
// and color the counter-shaded one, under the same light as above, interpolated from the
// vertices to each hit.
//
// Views (Z up, the part placed with its bounding box's minimum corner at the origin):
//   front: looks along +Y (camera on the -Y side), +X to the right, +Z up
//   back:  looks along -Y, -X to the right;   left: looks along +X, -Y to the right
//   right: looks along -X, +Y to the right;   top: looks down along -Z, +X right, +Y up
//   any direction d: the camera looks along d, +Z projected up (+Y when d is vertical).
// The part's bounding box is framed in the image; the scale bar is 10 mm long at the view's
// scale (1 mm or 50 mm when 10 mm would be too long or too short to read) and labelled.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/ao/ray_scene.h"
#include "engine/base/color.h"
#include "engine/base/image.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/pipeline/enhance.h"
#include "engine/preview/textured_appearance.h"

namespace countershade {

enum class PreviewKind { plain, enhanced, opaque, color };

/// "plain", "enhanced", "opaque", "color"; throws ParamError("kind") for anything else.
PreviewKind preview_kind_from_string(std::string_view name);
std::string_view preview_kind_name(PreviewKind kind);

struct PreviewView {
  Vec3f direction{0.0f, 1.0f, 0.0f};  // the camera looks along it; need not be unit

  static PreviewView front() { return {{0.0f, 1.0f, 0.0f}}; }
  static PreviewView back() { return {{0.0f, -1.0f, 0.0f}}; }
  static PreviewView left() { return {{1.0f, 0.0f, 0.0f}}; }
  static PreviewView right() { return {{-1.0f, 0.0f, 0.0f}}; }
  static PreviewView top() { return {{0.0f, 0.0f, -1.0f}}; }
};

/// "front", "back", "left", "right", "top" or "x,y,z" (the viewing direction); throws
/// ParamError("view") for anything else or a zero or non-finite direction.
PreviewView preview_view_from_string(std::string_view text);

struct PreviewOptions {
  PreviewKind kind = PreviewKind::enhanced;
  PreviewView view;
  int size_px = 512;  // square image side, kMinSizePx .. kMaxSizePx
  /// Rays per pixel along each axis (1, 2 or 4): 2 gives 4 rays per pixel, smooth edges.
  int supersampling = 2;

  static constexpr int kMinSizePx = 64;
  static constexpr int kMaxSizePx = 2048;
};

/// How a view maps the part onto the image; the renderer and its tests share it.
struct PreviewFraming {
  Vec3d right, up, forward;  // unit camera axes in mm space; forward = viewing direction
  Vec3d center_mm;           // bounding box centre, lands on (center_px_x, center_px_y)
  double center_px_x = 0, center_px_y = 0;
  double pixels_per_mm = 0;
  double scale_bar_mm = 10;  // 10, or 1 / 50 when 10 mm does not read well at this scale
  int scale_bar_px = 0;      // round(scale_bar_mm * pixels_per_mm), ticks included
  int scale_bar_x = 0;       // leftmost column of the bar
  int scale_bar_y = 0;       // first row of the bar's horizontal stroke
  int scale_bar_thickness_px = 0;
};

/// The framing of a part's bounding box (mm) for a view and image size. Throws ParamError
/// ("view", "size") for a zero direction or a size outside the limits.
PreviewFraming preview_framing(const BoundingBox& box_mm, const PreviewView& view, int size_px);

/// The colour of the background and of the scale bar, for tests and pages.
inline constexpr Rgb8 kPreviewBackground{178, 178, 178};
inline constexpr Rgb8 kPreviewInk{24, 24, 24};

/// The per-vertex appearance that a preview of this kind shows (see the top of this file).
/// base_colors: one per vertex, or empty to use base_color everywhere.
/// print_shading: blurred irradiance x (1 + glow), what the print shows per unit of albedo.
std::vector<Color3f> preview_appearance(PreviewKind kind, std::span<const float> ao,
                                        std::span<const float> print_shading,
                                        std::span<const Color3f> colors, Color3f base_color,
                                        std::span<const Color3f> base_colors = {});
/// The same from a job's result (its base colour or the scan's colours, by its params).
std::vector<Color3f> preview_appearance(const Result& result, PreviewKind kind);

/// The per-pixel appearance of a textured preview of this kind: the images of `shaded`
/// (counter-shaded) for enhanced and color, scan_images (one per image of shaded, as read) for
/// plain and opaque, under the light of the kind; vertex_colors is preview_appearance's, for
/// triangles without an image. Keeps references to shaded and scan_images.
TexturedAppearance textured_appearance(PreviewKind kind, const TexturedMesh& shaded,
                                       std::span<const TextureImage> scan_images,
                                       std::span<const float> ao,
                                       std::span<const float> print_shading,
                                       std::vector<Color3f> vertex_colors);
/// The same from a textured result (result.textured_mm set), which it keeps references to.
TexturedAppearance textured_appearance(const Result& result, PreviewKind kind);

/// Renders many previews of one mesh: builds the ray scene once. Keeps a reference to the
/// mesh, which must outlive it. render() is const and safe to call from several threads.
class PreviewRenderer {
 public:
  explicit PreviewRenderer(const TriangleMesh& mesh_mm);

  /// vertex_colors: one per vertex (preview_appearance). Parallel over pixels with TBB,
  /// within control.threads; checks cancellation between rows of pixels.
  Image render(std::span<const Color3f> vertex_colors, const PreviewView& view, int size_px,
               int supersampling = 2, const RunControl& control = {}) const;
  /// The same, each hit coloured from the texture (textured_appearance.h).
  Image render(const TexturedAppearance& appearance, const PreviewView& view, int size_px,
               int supersampling = 2, const RunControl& control = {}) const;
  PreviewFraming framing(const PreviewView& view, int size_px) const;

 private:
  const TriangleMesh& mesh_;
  RayScene scene_;
  BoundingBox box_;
};

/// Renders options.kind of a job's result with a renderer of its mesh: per vertex, or from
/// its texture for a textured result.
Image render_preview(const PreviewRenderer& renderer, const Result& result,
                     const PreviewOptions& options, const RunControl& control = {});

/// One-off front door: renders options.kind of a job's result.
Image render_preview(const Result& result, const PreviewOptions& options,
                     const RunControl& control = {});

}  // namespace countershade
