#include "engine/ao/ray_scene.h"

#include <embree3/rtcore.h>

#if defined(__SSE__) || defined(_M_X64)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>

#include "engine/ao/detail/embree_ray.h"
#include "engine/base/errors.h"

namespace countershade {

// What Embree's error callback saw, per calling thread (Embree reports an error on the thread
// whose API call failed, and concurrent jobs share the device), so that one job's failure is
// not thrown at another. The callback only records; check() turns the record into an
// exception on the caller's side of the C boundary.
struct RayDevice::ErrorState {
  struct Record {
    RTCError code = RTC_ERROR_NONE;
    std::string message;
  };
  std::mutex mutex;
  std::unordered_map<std::thread::id, Record> by_thread;
};

namespace {

const char* error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unrecognised error";
}

}  // namespace

RayDevice::RayDevice(int threads) : error_(std::make_unique<ErrorState>()) {
  // The thread count only steers Embree's BVH builders; ray queries run on the caller's threads.
  const std::string config = threads > 0 ? "threads=" + std::to_string(threads) : std::string();
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_) {
    throw Error(std::string("rtcNewDevice: ") + error_name(rtcGetDeviceError(nullptr)));
  }
  // Declared here because ErrorState is private; the callback only records, never throws.
  RTCErrorFunction record = [](void* user, RTCError code, const char* message) noexcept {
    auto* state = static_cast<ErrorState*>(user);
    try {
      std::lock_guard lock(state->mutex);
      auto& record = state->by_thread[std::this_thread::get_id()];
      record.code = code;
      record.message = message ? message : "";
    } catch (...) {
      // Out of memory while recording: rtcGetDeviceError still has the code for check().
    }
  };
  rtcSetDeviceErrorFunction(device_, record, error_.get());
}

RayDevice::~RayDevice() {
  if (device_) rtcReleaseDevice(device_);
}

void RayDevice::check(const char* what) const {
  ErrorState::Record record;
  {
    std::lock_guard lock(error_->mutex);
    if (auto it = error_->by_thread.find(std::this_thread::get_id());
        it != error_->by_thread.end()) {
      record = std::move(it->second);
      error_->by_thread.erase(it);
    }
  }
  // Reading Embree's own per-thread code also clears it for the next check.
  const RTCError pending = rtcGetDeviceError(device_);
  if (record.code == RTC_ERROR_NONE) record.code = pending;
  if (record.code == RTC_ERROR_NONE) return;
  std::string message = std::string(what) + ": Embree " + error_name(record.code);
  if (!record.message.empty()) message += " (" + record.message + ")";
  throw Error(message);
}

RayDevice& shared_ray_device() {
  static RayDevice device;
  return device;
}

#if defined(__SSE__) || defined(_M_X64)
// Bits 15 (flush to zero) and 6 (denormals are zero) of MXCSR.
constexpr unsigned kFlushDenormalBits = 0x8040;
FlushDenormals::FlushDenormals() : saved_(_mm_getcsr()) {
  _mm_setcsr(saved_ | kFlushDenormalBits);
}
FlushDenormals::~FlushDenormals() {
  _mm_setcsr(saved_);
}
#else
FlushDenormals::FlushDenormals() = default;
FlushDenormals::~FlushDenormals() = default;
#endif

RayScene::RayScene(const RayDevice& device, std::span<const Vec3f> positions,
                   std::span<const Triangle> triangles)
    : RayScene(device, positions, triangles, RaySceneOptions{}) {}

RayScene::RayScene(const RayDevice& device, std::span<const Vec3f> positions,
                   std::span<const Triangle> triangles, const RaySceneOptions& options) {
  const auto vertex_count = positions.size();
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    for (const auto index : triangles[f]) {
      if (index >= vertex_count) {
        throw Error("RayScene: triangle " + std::to_string(f) + " refers to vertex " +
                    std::to_string(index) + " of " + std::to_string(vertex_count));
      }
    }
  }

  // Bounding box in double: its diagonal scales every ray offset.
  Vec3d lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
           std::numeric_limits<double>::max()};
  Vec3d hi = -lo;
  for (const auto& p : positions) {
    if (!is_finite(p)) continue;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], static_cast<double>(p[a]));
      hi[a] = std::max(hi[a], static_cast<double>(p[a]));
    }
  }
  extent_ = hi.x >= lo.x ? norm(hi - lo) : 0.0;

  RTCDevice dev = device.handle();
  scene_ = rtcNewScene(dev);
  if (!scene_) {
    device.check("RayScene: rtcNewScene");
    throw Error("RayScene: rtcNewScene failed");
  }
  rtcSetSceneBuildQuality(scene_, options.quality == RaySceneOptions::Quality::high
                                      ? RTC_BUILD_QUALITY_HIGH
                                      : RTC_BUILD_QUALITY_MEDIUM);
  rtcSetSceneFlags(scene_, options.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);

  if (!triangles.empty()) {
    RTCGeometry geometry = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertex_count));
    auto* indices = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), triangles.size()));
    if (vertices && indices) {
      static_assert(sizeof(Vec3f) == 3 * sizeof(float) && sizeof(Triangle) == 3 * sizeof(unsigned));
      std::memcpy(vertices, positions.data(), vertex_count * sizeof(Vec3f));
      std::memcpy(indices, triangles.data(), triangles.size() * sizeof(Triangle));
      rtcCommitGeometry(geometry);
      rtcAttachGeometry(scene_, geometry);
    }
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(scene_);
  try {
    device.check("RayScene: building the scene");
  } catch (...) {
    rtcReleaseScene(scene_);
    scene_ = nullptr;
    throw;
  }
}

RayScene::~RayScene() {
  if (scene_) rtcReleaseScene(scene_);
}

RayScene::RayScene(RayScene&& other) noexcept
    : scene_(std::exchange(other.scene_, nullptr)), extent_(std::exchange(other.extent_, 0.0)) {}

RayScene& RayScene::operator=(RayScene&& other) noexcept {
  if (this != &other) {
    if (scene_) rtcReleaseScene(scene_);
    scene_ = std::exchange(other.scene_, nullptr);
    extent_ = std::exchange(other.extent_, 0.0);
  }
  return *this;
}

bool RayScene::occluded(const Vec3f& origin, const Vec3f& direction, float tnear,
                        float tfar) const {
  if (!scene_) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = make_occlusion_ray(origin, direction, tnear, tfar);
  rtcOccluded1(scene_, &context, &ray);
  // Embree marks a hit by setting tfar to -inf.
  return ray.tfar < 0.0f;
}

std::optional<RayHit> RayScene::first_hit(const Vec3f& origin, const Vec3f& direction, float tnear,
                                          float tfar) const {
  if (!scene_) return std::nullopt;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit query;
  query.ray = make_occlusion_ray(origin, direction, tnear, tfar);
  query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  query.hit.primID = RTC_INVALID_GEOMETRY_ID;
  query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &context, &query);
  if (query.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return RayHit{query.ray.tfar * norm(direction), query.hit.primID, query.hit.u, query.hit.v};
}

}  // namespace countershade
