#include "evtraj/emulator/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "evtraj/core/util/error.h"
#include "evtraj/emulator/analytic_renderer.h"
#include "evtraj/emulator/osmesa_renderer.h"
#include "evtraj/sim/simulator.h"
#include "test_scene.h"

namespace evtraj::emulator {
namespace {

using testing::BallAt;
using testing::TableScene;

std::vector<float> RenderWith(Renderer& r, const scene::SceneSnapshot& snap) {
  std::vector<float> out(static_cast<size_t>(r.width()) * r.height());
  r.Render(snap, out);
  return out;
}

float At(const std::vector<float>& img, const scene::CameraModel& cam, double u, double v) {
  return img[static_cast<size_t>(std::lround(v)) * cam.width_px + std::lround(u)];
}

TEST(AnalyticRendererTest, BallDiscHasTheProjectedAreaAndCentre) {
  auto s = TableScene();
  s.lighting.directional_intensity = 0;  // shadows vanish: only the ball changes pixels
  AnalyticRenderer r(s);
  const auto empty = RenderWith(r, BallAt({0, 0, -5}));  // under the floor: invisible
  for (const Eigen::Vector3d& c :
       {Eigen::Vector3d(0.1, 0.05, 0.85), Eigen::Vector3d(-0.3, 0.2, 0.9)}) {
    const auto img = RenderWith(r, BallAt(c));
    double n = 0, su = 0, sv = 0;
    for (int v = 0; v < s.camera.height_px; ++v)
      for (int u = 0; u < s.camera.width_px; ++u)
        if (img[v * s.camera.width_px + u] != empty[v * s.camera.width_px + u]) {
          ++n;
          su += u;
          sv += v;
        }
    const auto proj = scene::Project(s.camera, c);
    const double radius = scene::ApparentRadiusPx(s.camera, c, s.balls[0].radius_m);
    EXPECT_NEAR(n, M_PI * radius * radius, 0.12 * M_PI * radius * radius);
    EXPECT_NEAR(su / n, proj.u_px, 0.3);
    EXPECT_NEAR(sv / n, proj.v_px, 0.3);
    // the ball's luminance: exposure * albedo * ambient
    EXPECT_FLOAT_EQ(At(img, s.camera, proj.u_px, proj.v_px), 100 * 0.9 * 0.3);
  }
}

TEST(AnalyticRendererTest, TableCheckerAndLambertShadingMatchHandComputedValues) {
  const auto s = TableScene();
  AnalyticRenderer r(s);
  const auto img = RenderWith(r, BallAt({0, 0, -5}));
  const Eigen::Vector3d l = -s.lighting.direction.normalized();
  const double lit = s.lighting.ambient + s.lighting.directional_intensity * l.z();
  // centres of table cells (0.05 m) around the middle of the table
  for (int i = -4; i <= 4; ++i) {
    for (int j = -3; j <= 3; ++j) {
      const Eigen::Vector3d p((i + 0.5) * 0.05, (j + 0.5) * 0.05, 0.75);
      const double checker = ((i + j) & 1) ? 0.5 : 1.0;
      const auto proj = scene::Project(s.camera, p);
      ASSERT_TRUE(proj.in_view);
      EXPECT_NEAR(At(img, s.camera, proj.u_px, proj.v_px), 100 * 0.6 * checker * lit, 1e-3)
          << i << "," << j;
    }
  }
}

TEST(AnalyticRendererTest, BallShadowFallsWhereTheLightRayMeetsTheBall) {
  auto s = TableScene();
  s.lighting.direction = {0, 0, -1};  // straight down: the shadow is the disc under the ball
  AnalyticRenderer r(s);
  const Eigen::Vector3d c(0.11, 0.12, 0.95);
  const auto img = RenderWith(r, BallAt(c));
  // under the ball: table cell (2, 2), checker 1; beside it (x = 0.155): cell (3, 2), checker 0.5
  const auto under = scene::Project(s.camera, Eigen::Vector3d(c.x(), c.y(), 0.75));
  const auto beside = scene::Project(s.camera, Eigen::Vector3d(c.x() + 0.045, c.y(), 0.75));
  EXPECT_NEAR(At(img, s.camera, under.u_px, under.v_px), 100 * 0.6 * 1.0 * 0.3, 1e-3);
  EXPECT_NEAR(At(img, s.camera, beside.u_px, beside.v_px), 100 * 0.6 * 0.5 * 1.0, 1e-3);
  // without the ball the point under it is lit
  const auto no_ball = RenderWith(r, BallAt({0, 0, -5}));
  EXPECT_NEAR(At(no_ball, s.camera, under.u_px, under.v_px), 100 * 0.6 * 1.0, 1e-3);
}

TEST(OsmesaRendererTest, ProjectionMatrixMapsPixelCentresToWindowCentres) {
  const auto s = TableScene();
  const auto m = OsmesaRenderer::ProjectionMatrix(s.camera, 0.01, 100);
  Eigen::Matrix4d p = Eigen::Map<const Eigen::Matrix4d>(m.data());
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.row(1) *= -1;
  view.row(2) *= -1;
  view = view * s.camera.T_world_camera.inverse().matrix();
  for (const Eigen::Vector3d& w :
       {Eigen::Vector3d(0.1, 0.05, 0.85), Eigen::Vector3d(-0.5, 0.3, 0.75),
        Eigen::Vector3d(0.4, -0.2, 0.0)}) {
    const Eigen::Vector4d clip = p * view * w.homogeneous();
    const double x_win = (clip.x() / clip.w() + 1) * 0.5 * s.camera.width_px;
    const double y_win = (clip.y() / clip.w() + 1) * 0.5 * s.camera.height_px;
    const auto proj = scene::Project(s.camera, w);
    EXPECT_NEAR(x_win, proj.u_px + 0.5, 1e-9);
    EXPECT_NEAR(y_win, s.camera.height_px - (proj.v_px + 0.5), 1e-9);
    EXPECT_GT(clip.w(), 0);
  }
}

// The OSMesa renderer against the analytic oracle, pixel by pixel: both cast the same ray through
// each pixel centre at the ball, its shadows and the floor and the table top, so a pixel agrees
// to float rounding and the 16-bit colour buffer (1e-4 of the exposure), except:
//   - near the ball's rim, where the analytic renderer's float discriminant (|oc . d|^2 - |oc|^2
//     + r^2, cancelling ~2 m^2 down to ~r^2 = 1e-3 m^2) loses ~1e-4 of the normal: up to 2e-3
//     of the exposure there, on no more pixels than the rim has (2 pi times the image radius);
//   - a pixel whose centre lies within rounding (~1e-6 px) of a silhouette, shadow outline,
//     checker border or table edge, which the two classify differently: of the ~10^3 such
//     pixels per image, ~10^-3 are expected to tie, so kMaxTiedPixels allows for a rare one.
constexpr int kMaxTiedPixels = 2;

struct Agreement {
  int rim = 0;      // pixels off by more than 1e-4 and at most 2e-3 of the exposure
  int tied = 0;     // pixels off by more
  int changed = 0;  // pixels the ball changes in the analytic image
  double rim_px = 0;
};

// Pixels in `skip` are not compared.
Agreement Compare(AnalyticRenderer& analytic, OsmesaRenderer& osmesa,
                  const scene::SceneSnapshot& snap, const std::vector<float>& none,
                  const std::vector<bool>& skip = {}) {
  const auto& s = analytic.scene();
  const double tolerance = 1e-4 * s.lighting.exposure, rim_tolerance = 2e-3 * s.lighting.exposure;
  const auto a = RenderWith(analytic, snap);
  const auto o = RenderWith(osmesa, snap);
  Agreement out;
  for (size_t i = 0; i < a.size(); ++i) {
    if (!skip.empty() && skip[i]) continue;
    const double d = std::abs(a[i] - o[i]);
    out.rim += d > tolerance && d <= rim_tolerance;
    out.tied += d > rim_tolerance;
    out.changed += a[i] != none[i];
  }
  out.rim_px =
      2 * M_PI * scene::ApparentRadiusPx(s.camera, snap.balls[0].position_m, s.balls[0].radius_m);
  return out;
}

TEST(OsmesaRendererTest, AgreesWithTheAnalyticRendererPixelByPixel) {
  auto s = TableScene();
  // TableScene's camera puts a row of pixel centres on a checker border of the table top (a
  // tie, which double and float arithmetic break differently); 1 mm off, no row is
  s.camera.T_world_camera =
      scene::LookAt(Eigen::Vector3d(0.001, -1.0, 1.35), Eigen::Vector3d(0, 0.05, 0.75));
  AnalyticRenderer analytic(s);
  OsmesaRenderer osmesa(s);
  const auto none = RenderWith(analytic, BallAt({0, 0, -5}));
  // on the table, above it (shadow on the top), over its edge (shadow cut by the edge), in
  // front of it, and behind its far edge (hidden in part); TableScene's camera sees no floor
  for (const Eigen::Vector3d& c :
       {Eigen::Vector3d(0.1, 0.05, 0.78), Eigen::Vector3d(-0.3, 0.2, 0.95),
        Eigen::Vector3d(0.25, -0.1, 0.85), Eigen::Vector3d(0.58, 0.0, 0.9),
        Eigen::Vector3d(-0.2, -0.45, 0.6), Eigen::Vector3d(0.1, 0.43, 0.76)}) {
    const Agreement g = Compare(analytic, osmesa, BallAt(c), none);
    std::printf(
        "osmesa vs analytic, ball at (%.2f, %.2f, %.2f): %d rim pixels (of %.0f) and %d others "
        "differ; the ball changes %d pixels\n",
        c.x(), c.y(), c.z(), g.rim, g.rim_px, g.tied, g.changed);
    EXPECT_LE(g.tied, kMaxTiedPixels) << "ball at " << c.transpose();
    EXPECT_LE(g.rim, g.rim_px) << "ball at " << c.transpose();
    // the comparison is not vacuous: the ball and its shadow cover many pixels
    EXPECT_GT(g.changed, 50) << "ball at " << c.transpose();
  }
}

// The same on the default scene along throw 0 every 10 ms (the ball over the table, its shadows
// on the table top and, around the first bounce, on the floor).
TEST(OsmesaRendererTest, AgreesWithTheAnalyticRendererAlongADefaultThrow) {
  const auto s = scene::LoadScene(EVTRAJ_SOURCE_DIR "/scenes/icub_table.json");
  const auto truth = sim::SimulateTrajectory(s, 1, 0).result.truth;
  AnalyticRenderer analytic(s);
  OsmesaRenderer osmesa(s);
  scene::SceneSnapshot away = scene::SnapshotAt(truth, 0);
  away.balls[0].position_m = {0, 0, -5};
  const auto none = RenderWith(analytic, away);
  // the floor beyond GL's far plane (1 km; the floor quad is 800 m wide), which the analytic
  // renderer sees to infinity: here the row at the horizon, where nothing moves
  const auto none_gl = RenderWith(osmesa, away);
  std::vector<bool> far(none.size());
  for (size_t i = 0; i < none.size(); ++i) far[i] = none_gl[i] == 0 && none[i] != 0;
  ASSERT_LE(std::count(far.begin(), far.end(), true), s.camera.width_px);
  int frames = 0, rim = 0, tied = 0;
  long changed = 0;
  for (int64_t t = 0; t <= truth.rows.back().t_us; t += 10'000, ++frames) {
    const Agreement g = Compare(analytic, osmesa, scene::SnapshotAt(truth, t), none, far);
    EXPECT_LE(g.tied, kMaxTiedPixels) << "t=" << t << " us";
    EXPECT_LE(g.rim, g.rim_px) << "t=" << t << " us";
    rim += g.rim;
    tied += g.tied;
    changed += g.changed;
  }
  std::printf("default throw 0, %d frames: %d rim pixels and %d others differ, of %ld changed\n",
              frames, rim, tied, changed);
  EXPECT_GT(changed, 50L * frames);
}

// Region rendering: a ball flying over the table and off it, drawn frame by frame with
// RenderChanged into one buffer, gives exactly the whole-frame images, and every pixel that
// changed lies in the returned region.
void ExpectRenderChangedEqualsRender(Renderer& incremental, Renderer& whole) {
  const auto& cam = incremental.scene().camera;
  std::vector<float> frame(static_cast<size_t>(cam.width_px) * cam.height_px);
  std::vector<float> previous;
  long redrawn = 0;
  for (int k = 0; k <= 60; ++k) {
    const double s = k / 60.0;
    const Eigen::Vector3d c(-0.5 + 1.3 * s, 0.1 - 0.2 * s, 0.78 + 0.6 * s * (1.2 - s));
    const scene::SceneSnapshot snap = BallAt(c, k * 1000);
    const PixelRect region = incremental.RenderChanged(snap, frame);
    const auto reference = RenderWith(whole, snap);
    if (k > 0) {
      redrawn += region.area();
      for (int v = 0; v < cam.height_px; ++v) {
        for (int u = 0; u < cam.width_px; ++u) {
          const size_t i = static_cast<size_t>(v) * cam.width_px + u;
          if (frame[i] != previous[i]) {
            ASSERT_TRUE(u >= region.x0 && u < region.x1 && v >= region.y0 && v < region.y1)
                << "frame " << k << ": pixel (" << u << ", " << v << ") changed outside the region";
          }
        }
      }
    }
    for (size_t i = 0; i < frame.size(); ++i) {
      ASSERT_EQ(frame[i], reference[i]) << "frame " << k << " pixel " << i;
    }
    previous = frame;
  }
  // the regions are a small part of the frames
  EXPECT_LT(redrawn, 60L * cam.width_px * cam.height_px / 5);
}

TEST(RendererTest, AnalyticRenderChangedEqualsRender) {
  const auto s = TableScene();
  AnalyticRenderer incremental(s), whole(s);
  ExpectRenderChangedEqualsRender(incremental, whole);
}

TEST(RendererTest, OsmesaRenderChangedEqualsRender) {
  const auto s = TableScene();
  OsmesaRenderer incremental(s), whole(s);
  ExpectRenderChangedEqualsRender(incremental, whole);
}

TEST(RendererTest, BadInputIsAnError) {
  auto s = TableScene();
  AnalyticRenderer r(s);
  std::vector<float> small(10);
  EXPECT_THROW(r.Render(BallAt({0, 0, 1}), small), Error);
  std::vector<float> ok(static_cast<size_t>(s.camera.width_px) * s.camera.height_px);
  scene::SceneSnapshot two = BallAt({0, 0, 1});
  two.balls.push_back(two.balls[0]);
  EXPECT_THROW(r.Render(two, ok), Error);
  EXPECT_THROW(ParseRendererName("vulkan"), Error);
  s.camera.distortion[0] = 0.1;
  EXPECT_THROW(OsmesaRenderer{s}, Error);
}

}  // namespace
}  // namespace evtraj::emulator
