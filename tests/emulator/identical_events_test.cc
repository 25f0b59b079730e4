// Rendering and emulating only what changes must not change the events: with noise off, the
// region path (RenderChanged + sparse pixel model) writes the same event file, byte for byte, as
// the reference path (whole frames, full-frame model) — for OSMesa on the pinhole default scene
// and for the analytic renderer on the calibrated, distorted scene of the studies.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "evtraj/core/events/event_file.h"
#include "evtraj/emulator/analytic_renderer.h"
#include "evtraj/emulator/emulation.h"
#include "evtraj/sim/simulator.h"

namespace evtraj::emulator {
namespace {
namespace fs = std::filesystem;

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// `span_us` of throw `index` from `t0_us`: short, so the test stays fast.
scene::GroundTruth Piece(const scene::SceneModel& s, int index, int64_t t0_us, int64_t span_us) {
  auto truth = sim::SimulateTrajectory(s, 1, index).result.truth;
  std::erase_if(truth.rows, [&](const scene::BallState& r) {
    return r.t_us < t0_us || r.t_us > t0_us + span_us;
  });
  return truth;
}

// Emulates `truth` both ways and expects the same event file bytes; returns the event count.
size_t ExpectSameEventFile(const scene::SceneModel& s, const scene::GroundTruth& truth,
                           RendererKind kind) {
  EmulationOptions o;
  o.renderer = kind;
  // mismatch, low-pass and refractory period on; the noise processes off
  o.pixel.leak_rate_hz = 0;
  o.pixel.shot_noise_rate_hz = 0;
  o.pixel.seed = 7;
  const fs::path dir =
      fs::temp_directory_path() / ("evtraj_identical_events_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string bytes[2];
  size_t events = 0;
  for (const bool reference : {true, false}) {
    o.reference_full_frames = reference;
    const EmulatedTrajectory r = EmulateTrajectory(s, truth, o);
    const fs::path file = dir / (reference ? "reference.dat" : "region.dat");
    WriteEvents(file, r.events, EventFormat::kDat);
    bytes[reference ? 0 : 1] = FileBytes(file);
    events = r.events.size();
  }
  fs::remove_all(dir);
  EXPECT_EQ(bytes[0].size(), bytes[1].size());
  EXPECT_TRUE(bytes[0] == bytes[1])
      << RendererName(kind) << " on " << s.name << ": the region path wrote other events";
  return events;
}

TEST(IdenticalEventsTest, OsmesaRegionPathWritesTheReferenceEvents) {
  const auto s = scene::LoadScene(EVTRAJ_SOURCE_DIR "/scenes/icub_table.json");
  // 150 frames around the first table bounce of throw 0 (ball, table-top and floor shadows)
  const auto truth = Piece(s, 0, 150'000, 150'000);
  ASSERT_GT(truth.rows.size(), 100u);
  EXPECT_GT(ExpectSameEventFile(s, truth, RendererKind::kOsmesa), 1000u);
}

TEST(IdenticalEventsTest, AnalyticRegionPathWritesTheReferenceEventsWithDistortion) {
  const auto s = scene::LoadScene(EVTRAJ_SOURCE_DIR "/scenes/icub_table_calibrated.json");
  ASSERT_NE(s.camera.distortion[0], 0.0);
  const auto truth = Piece(s, 1, 0, 400'000);
  ASSERT_GT(truth.rows.size(), 300u);
  EXPECT_GT(ExpectSameEventFile(s, truth, RendererKind::kAnalytic), 1000u);
}

// With lens distortion the region comes from the rays' tiles (footprint.h): every changed pixel
// lies inside it, the pixels equal a whole render, and it is a small part of the frame (so the
// test above does not pass by redrawing everything; the image corners, where the undistortion
// does not converge, see the ball near the apex and widen some regions to the whole width).
TEST(IdenticalEventsTest, DistortedRegionsHoldEveryChangeAndAreSmall) {
  const auto s = scene::LoadScene(EVTRAJ_SOURCE_DIR "/scenes/icub_table_calibrated.json");
  const auto truth = sim::SimulateTrajectory(s, 1, 2).result.truth;
  AnalyticRenderer incremental(s), whole(s);
  const int w = s.camera.width_px, h = s.camera.height_px;
  std::vector<float> frame(static_cast<size_t>(w) * h), reference(frame.size()), previous;
  long redrawn = 0, frames = 0;
  for (int64_t t = 0; t <= truth.rows.back().t_us; t += 1000) {
    const auto snap = scene::SnapshotAt(truth, t);
    const PixelRect region = incremental.RenderChanged(snap, frame);
    whole.Render(snap, reference);
    if (!previous.empty()) {
      redrawn += region.area();
      ++frames;
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          const size_t i = static_cast<size_t>(v) * w + u;
          if (frame[i] != previous[i]) {
            ASSERT_TRUE(u >= region.x0 && u < region.x1 && v >= region.y0 && v < region.y1)
                << "t=" << t << " us: pixel (" << u << ", " << v << ") changed outside the region";
          }
        }
      }
    }
    ASSERT_TRUE(frame == reference) << "t=" << t << " us: region render differs from Render";
    previous = frame;
  }
  ASSERT_GT(frames, 100);
  std::printf("mean region: %.0f px of %d\n", static_cast<double>(redrawn) / frames, w * h);
  EXPECT_LT(static_cast<double>(redrawn) / frames, 0.25 * w * h);
}

}  // namespace
}  // namespace evtraj::emulator
