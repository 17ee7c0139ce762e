#pragma once
// RAII wrappers for Embree 3. A RayDevice per process (its error callback records the last
// error, it never throws through C); a move-only RayScene built and committed in its
// constructor, const afterwards. Queries on a committed scene are thread-safe.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "engine/base/mesh.h"

// Opaque Embree handles, so that users of the engine need no Embree headers.
struct RTCDeviceTy;
struct RTCSceneTy;

namespace countershade {

class RayDevice {
 public:
  /// threads > 0 goes into the device's config string ("threads=N"); 0 keeps Embree's
  /// default (all hardware threads). Embree's TBB tasking turns an explicit count into a
  /// process-wide TBB limit, so the shared device keeps the default and each run limits
  /// itself with a task arena (RunControl::threads) instead.
  explicit RayDevice(int threads = 0);
  ~RayDevice();
  RayDevice(const RayDevice&) = delete;
  RayDevice& operator=(const RayDevice&) = delete;

  RTCDeviceTy* handle() const { return device_; }
  /// Throws Error with the recorded Embree error, if any, prefixed by what.
  void check(const char* what) const;

 private:
  struct ErrorState;
  RTCDeviceTy* device_ = nullptr;
  std::unique_ptr<ErrorState> error_;
};

/// The process-wide device, created on first use (thread-safe), never destroyed before exit.
RayDevice& shared_ray_device();

/// Flush-to-zero and denormals-are-zero on this thread for the guard's lifetime, as Embree
/// asks of every thread that traces rays; the thread's previous mode comes back afterwards,
/// so pooled worker threads leave the guard as they entered it. No-op off x86.
class FlushDenormals {
 public:
  FlushDenormals();
  ~FlushDenormals();
  FlushDenormals(const FlushDenormals&) = delete;
  FlushDenormals& operator=(const FlushDenormals&) = delete;

 private:
  unsigned saved_ = 0;
};

/// The nearest surface a ray meets: its distance along the (unit) direction, the triangle and
/// the barycentric coordinates of the hit, p = (1 - u - v) p0 + u p1 + v p2.
struct RayHit {
  float distance = 0;
  std::uint32_t triangle = 0;
  float u = 0, v = 0;
};

/// How a scene is built. The defaults are what the AO benchmark measured best
/// (tests/benchmarks/ao_bench.cpp); the alternatives exist for that comparison.
struct RaySceneOptions {
  enum class Quality { medium, high };
  /// high: SAH with spatial splits. On AO rays it traced no faster than medium (within 2 %
  /// on the bunny and a 1M-vertex sphere) and took 3.4x the build time (3.0 against 0.9 CPU
  /// seconds for 2M triangles), so medium is the default.
  Quality quality = Quality::medium;
  /// Watertight edges (RTC_SCENE_FLAG_ROBUST): no occlusion ray slips between two faces.
  /// Off by default: it costs about a fifth of the ray throughput, and without it about one
  /// AO ray in a million leaks through a closed surface (19 of 21M on a bumpy sphere seen
  /// from inside), each worth 1/rays of one vertex's value: far below the sampling noise.
  bool robust = false;
};

class RayScene {
 public:
  /// Builds a triangle scene over positions (copied into Embree's buffers) and commits it.
  RayScene(const RayDevice& device, std::span<const Vec3f> positions,
           std::span<const Triangle> triangles);
  RayScene(const RayDevice& device, std::span<const Vec3f> positions,
           std::span<const Triangle> triangles, const RaySceneOptions& options);
  ~RayScene();
  RayScene(RayScene&& other) noexcept;
  RayScene& operator=(RayScene&& other) noexcept;
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  RTCSceneTy* handle() const { return scene_; }
  /// Diagonal of the scene's bounding box: the scale for ray offsets.
  double extent() const { return extent_; }

  /// Any-hit query of one ray on [tnear, tfar].
  bool occluded(const Vec3f& origin, const Vec3f& direction, float tnear, float tfar) const;
  /// Closest-hit query of one ray on [tnear, tfar]; nothing when it meets no surface.
  std::optional<RayHit> first_hit(const Vec3f& origin, const Vec3f& direction, float tnear,
                                  float tfar) const;

 private:
  RTCSceneTy* scene_ = nullptr;
  double extent_ = 0;
};

}  // namespace countershade
