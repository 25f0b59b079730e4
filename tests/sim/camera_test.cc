#include "evtraj/scene/camera.h"

#include <gtest/gtest.h>

#include <cmath>

namespace evtraj::scene {
namespace {

CameraModel TestCamera() {
  CameraModel cam;
  cam.fx_px = cam.fy_px = 240;
  cam.cx_px = 151.5;
  cam.cy_px = 119.5;
  return cam;
}

TEST(Camera, ProjectsKnownPointByHand) {
  CameraModel cam = TestCamera();
  // Camera at (0, -1, 1) looking along +y: camera x = world x, camera y = world -z.
  cam.T_world_camera = LookAt({0, -1, 1}, {0, 0, 1});
  // World point (0.1, 0, 0.95): camera coords (0.1, 0.05, 1) -> u = 240*0.1 + 151.5.
  const Projection p = Project(cam, {0.1, 0, 0.95});
  EXPECT_NEAR(p.u_px, 175.5, 1e-9);
  EXPECT_NEAR(p.v_px, 131.5, 1e-9);
  EXPECT_NEAR(p.depth_m, 1.0, 1e-12);
  EXPECT_TRUE(p.in_view);
  EXPECT_FALSE(Project(cam, {0, -2, 1}).in_view);  // behind the camera
  EXPECT_FALSE(Project(cam, {5, 0, 1}).in_view);   // far right, out of the image
}

TEST(Camera, DistortionMatchesOpenCvModel) {
  CameraModel cam = TestCamera();
  cam.distortion = {-0.2, 0.05, 0.001, -0.002, 0.01};
  cam.T_world_camera = Eigen::Isometry3d::Identity();
  const double x = 0.3, y = -0.2, r2 = x * x + y * y;
  const double radial = 1 - 0.2 * r2 + 0.05 * r2 * r2 + 0.01 * r2 * r2 * r2;
  const double xd = x * radial + 2 * 0.001 * x * y - 0.002 * (r2 + 2 * x * x);
  const double yd = y * radial + 0.001 * (r2 + 2 * y * y) + 2 * -0.002 * x * y;
  const Projection p = Project(cam, {x * 2, y * 2, 2});
  EXPECT_NEAR(p.u_px, 240 * xd + 151.5, 1e-9);
  EXPECT_NEAR(p.v_px, 240 * yd + 119.5, 1e-9);
}

TEST(Camera, ApparentRadiusOfSphereOnAxis) {
  CameraModel cam = TestCamera();
  // r = 0.05 m at 1 m on the axis: tan(asin(0.05)) * f.
  EXPECT_NEAR(ApparentRadiusPx(cam, {0, 0, 1}, 0.05), 240 * 0.05 / std::sqrt(1 - 0.0025), 1e-9);
}

}  // namespace
}  // namespace evtraj::scene
