#pragma once
// Embree's single-ray struct from the engine's vectors. Engine-internal: it needs Embree's
// headers, which the public headers keep out (see ray_scene.h).

#include <embree3/rtcore.h>

#include "engine/base/vec3.h"

namespace countershade {

/// An occlusion ray on [tnear, tfar]: no motion blur time, every mask bit, no flags.
inline RTCRay make_occlusion_ray(const Vec3f& origin, const Vec3f& direction, float tnear,
                                 float tfar, unsigned id = 0) {
  RTCRay r;
  r.org_x = origin.x;
  r.org_y = origin.y;
  r.org_z = origin.z;
  r.tnear = tnear;
  r.dir_x = direction.x;
  r.dir_y = direction.y;
  r.dir_z = direction.z;
  r.time = 0.0f;
  r.tfar = tfar;
  r.mask = ~0u;
  r.id = id;
  r.flags = 0;
  return r;
}

}  // namespace countershade
