// The Embree wrappers: building, querying and moving scenes, and error reporting.

#include "engine/ao/ray_scene.h"

#include <embree3/rtcore.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "engine/base/errors.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(RayScene, OccludedFindsAnyHitInTheSegment) {
  const TriangleMesh plane = testing::make_plane(2.0, 2);
  const RayScene scene(shared_ray_device(), plane.positions, plane.triangles);
  const Vec3f down{0.0f, 0.0f, -1.0f};
  EXPECT_TRUE(scene.occluded({0.2f, 0.3f, 1.0f}, down, 0.0f, kInf));
  EXPECT_FALSE(scene.occluded({0.2f, 0.3f, 1.0f}, -down, 0.0f, kInf));
  EXPECT_FALSE(scene.occluded({0.2f, 0.3f, 1.0f}, down, 0.0f, 0.5f));  // stops short
  EXPECT_FALSE(scene.occluded({5.0f, 0.0f, 1.0f}, down, 0.0f, kInf));  // beside the plane
  EXPECT_NEAR(scene.extent(), std::sqrt(8.0), 1e-6);
}

TEST(RayScene, FirstHitGivesTheNearestSurfaceAndWhereOnIt) {
  // Two planes 1 and 3 below the origin: the nearer one is hit, at its distance, and the
  // barycentric coordinates put the hit back at the ray's foot.
  TriangleMesh planes = testing::make_plane(2.0, 2);
  const std::size_t n = planes.positions.size();
  for (std::size_t v = 0; v < n; ++v) {
    planes.positions[v].z = -1.0f;
    planes.positions.push_back(planes.positions[v] + Vec3f{0.0f, 0.0f, -2.0f});
  }
  for (std::size_t f = 0, m = planes.triangles.size(); f < m; ++f) {
    Triangle t = planes.triangles[f];
    for (auto& i : t) i += static_cast<std::uint32_t>(n);
    planes.triangles.push_back(t);
  }
  const RayScene scene(shared_ray_device(), planes.positions, planes.triangles);
  const Vec3f origin{0.2f, 0.3f, 0.0f};
  const auto hit = scene.first_hit(origin, {0.0f, 0.0f, -2.0f}, 0.0f, kInf);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.0f, 1e-6f);  // in length, not in units of the direction
  ASSERT_LT(hit->triangle, planes.triangles.size() / 2);
  const Triangle& t = planes.triangles[hit->triangle];
  const Vec3f p = planes.positions[t[0]] * (1.0f - hit->u - hit->v) +
                  planes.positions[t[1]] * hit->u + planes.positions[t[2]] * hit->v;
  EXPECT_NEAR(p.x, origin.x, 1e-6f);
  EXPECT_NEAR(p.y, origin.y, 1e-6f);
  EXPECT_FALSE(scene.first_hit(origin, {0.0f, 0.0f, 1.0f}, 0.0f, kInf));
  EXPECT_FALSE(scene.first_hit(origin, {0.0f, 0.0f, -1.0f}, 0.0f, 0.5f));  // stops short
  EXPECT_FALSE(RayScene(shared_ray_device(), {}, {}).first_hit(origin, {0, 0, -1}, 0.0f, kInf));
}

TEST(RayScene, MovesLeaveAnEmptySource) {
  const TriangleMesh plane = testing::make_plane(2.0, 2);
  RayScene a(shared_ray_device(), plane.positions, plane.triangles);
  RayScene b(std::move(a));
  EXPECT_EQ(a.handle(), nullptr);  // NOLINT(bugprone-use-after-move): documented state
  EXPECT_FALSE(a.occluded({0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, -1.0f}, 0.0f, kInf));
  EXPECT_TRUE(b.occluded({0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, -1.0f}, 0.0f, kInf));
  RayScene c(shared_ray_device(), {}, {});
  c = std::move(b);
  EXPECT_TRUE(c.occluded({0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, -1.0f}, 0.0f, kInf));
}

TEST(RayScene, EmptySceneHitsNothing) {
  const RayScene scene(shared_ray_device(), {}, {});
  EXPECT_FALSE(scene.occluded({0.0f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f}, 0.0f, kInf));
  EXPECT_EQ(scene.extent(), 0.0);
}

TEST(RayScene, RejectsIndicesOutOfRange) {
  const std::vector<Vec3f> p{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<Triangle> t{{0, 1, 3}};
  try {
    RayScene scene(shared_ray_device(), p, t);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 0"), std::string::npos) << e.what();
  }
}

TEST(RayDevice, ReportsEmbreeErrorsAsExceptions) {
  RayDevice device(1);
  EXPECT_NO_THROW(device.check("nothing yet"));
  // An invalid call reaches the recorded-error path: the callback records, check() throws
  // once and the record is cleared.
  RTCGeometry g = rtcNewGeometry(device.handle(), static_cast<RTCGeometryType>(12345));
  EXPECT_EQ(g, nullptr);
  try {
    device.check("making a geometry");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("making a geometry: Embree"), std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(device.check("after the error"));
  EXPECT_EQ(&shared_ray_device(), &shared_ray_device());
}

}  // namespace
}  // namespace countershade
