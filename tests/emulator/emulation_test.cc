#include "evtraj/emulator/emulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "../shared_data.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/sim/simulator.h"
#include "test_scene.h"

namespace evtraj::emulator {
namespace {
namespace fs = std::filesystem;

using testing::StraightFlight;

TEST(EmulationTest, EventCentroidFollowsTheProjectedBall) {
  auto s = testing::TableScene();
  // no shadow and a uniform background (table = floor): every event comes from the ball
  s.lighting.directional_intensity = 0;
  s.table.appearance = {0.6, 0, 1};
  s.floor.appearance = s.table.appearance;
  const auto truth = StraightFlight(s, 400'000);
  for (const bool clean : {true, false}) {
    EmulationOptions o;
    o.renderer = RendererKind::kAnalytic;
    o.pixel = clean ? CleanPixelOptions() : PixelModelOptions{};
    o.pixel.leak_rate_hz = 0;
    o.pixel.shot_noise_rate_hz = 0;
    const EmulatedTrajectory r = EmulateTrajectory(s, truth, o);
    EXPECT_EQ(r.frames, 401);
    int windows = 0;
    for (int64_t t = 20'000; t + 10'000 <= 400'000; t += 10'000) {
      const auto slice = r.events.Slice(t, t + 10'000);
      ASSERT_GT(slice.size(), 20u) << "t=" << t;
      double u = 0, v = 0;
      for (const Event& e : slice) {
        u += e.x;
        v += e.y;
      }
      const auto p =
          scene::Project(s.camera, Eigen::Vector3d(-0.25 + (t + 5000) * 1e-6, 0.05, 0.9));
      EXPECT_NEAR(u / slice.size(), p.u_px, clean ? 1.5 : 3.0) << "t=" << t << " clean=" << clean;
      EXPECT_NEAR(v / slice.size(), p.v_px, clean ? 1.5 : 3.0) << "t=" << t << " clean=" << clean;
      ++windows;
    }
    EXPECT_GT(windows, 30);
  }
}

// Fixed-rate and adaptive frame timing, judged against an 8 kHz reference by the total event
// count; prints the frames each needed (docs/emulator.md).
TEST(EmulationTest, AdaptiveAndFixedTimingAgreeWithTheReference) {
  auto s = testing::TableScene();
  const auto truth = StraightFlight(s, 300'000);
  auto run = [&](bool adaptive, double rate_hz) {
    EmulationOptions o;
    o.renderer = RendererKind::kAnalytic;
    o.pixel = CleanPixelOptions();
    o.timing.adaptive = adaptive;
    o.timing.frame_rate_hz = rate_hz;
    return EmulateTrajectory(s, truth, o);
  };
  const auto reference = run(false, 8'000);
  auto error = [&](const EmulatedTrajectory& r) {
    return std::abs(static_cast<double>(r.events.size()) - reference.events.size()) /
           reference.events.size();
  };
  const auto adaptive = run(true, 1000);
  const auto fixed_1k = run(false, 1000);
  const auto fixed_250 = run(false, 250);
  std::printf(
      "frames: reference %lld, adaptive %lld (count error %.2f%%), fixed 1 kHz %lld "
      "(%.2f%%), fixed 250 Hz %lld (%.2f%%)\n",
      static_cast<long long>(reference.frames), static_cast<long long>(adaptive.frames),
      100 * error(adaptive), static_cast<long long>(fixed_1k.frames), 100 * error(fixed_1k),
      static_cast<long long>(fixed_250.frames), 100 * error(fixed_250));
  EXPECT_LT(error(adaptive), 0.03);
  EXPECT_LT(error(fixed_1k), 0.03);
  EXPECT_LT(adaptive.frames, reference.frames / 2);
  EXPECT_EQ(fixed_1k.frames, 301);
}

class EmulateDirectoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("evtraj_emulate_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    sim_ = root_ / "sim";
    fs::create_directories(sim_);
    const fs::path scene_file = evtraj::testing::SourceDir() / "scenes" / "icub_table.json";
    fs::copy_file(scene_file, sim_ / "scene.json");
    const auto scene = scene::LoadScene(scene_file);
    // two short trajectories: 120 ms of each throw
    for (int i = 0; i < 2; ++i) {
      auto truth = sim::SimulateTrajectory(scene, 5, i).result.truth;
      std::erase_if(truth.rows, [](const scene::BallState& r) { return r.t_us > 120'000; });
      scene::WriteGroundTruth(sim_ / ("trajectory_00000" + std::to_string(i) + ".csv"), truth);
    }
  }
  void TearDown() override { fs::remove_all(root_); }

  EmulateDirectoryOptions Options(const fs::path& out, int threads) {
    EmulateDirectoryOptions o;
    o.in_dir = sim_;
    o.out_dir = out;
    o.threads = threads;
    o.quiet = true;
    o.emulation.renderer = RendererKind::kAnalytic;
    o.emulation.pixel.shot_noise_rate_hz = 0.5;  // noise, so determinism is tested
    return o;
  }

  fs::path root_, sim_;
};

TEST_F(EmulateDirectoryTest, ThreadsDoNotChangeBytesAndRerunsResume) {
  const auto a = EmulateDirectory(Options(root_ / "a", 1));
  const auto b = EmulateDirectory(Options(root_ / "b", 2));
  EXPECT_EQ(b.events, a.events);
  EXPECT_EQ(a.trajectories, 2);
  EXPECT_EQ(a.written, 2);
  EXPECT_GT(a.events, 100);
  for (const std::string stem : {"trajectory_000000", "trajectory_000001"}) {
    for (const std::string ext : {".dat", ".csv", ".png", ".json"}) {
      ASSERT_TRUE(fs::exists(root_ / "a" / (stem + ext))) << stem + ext;
      EXPECT_EQ(ReadFile(root_ / "a" / (stem + ext)), ReadFile(root_ / "b" / (stem + ext)))
          << stem + ext;
    }
  }
  // the events read back as written, on the ground truth's clock
  const EventPacket events = ReadEvents(root_ / "a" / "trajectory_000000.dat");
  EXPECT_GT(events.size(), 0u);
  EXPECT_LE(events.events().back().t_us, 120'000);

  // resume: a removed trajectory is redone to the same bytes, the other is skipped
  const std::string dat = ReadFile(root_ / "a" / "trajectory_000001.dat");
  fs::remove(root_ / "a" / "trajectory_000001.json");
  fs::remove(root_ / "a" / "trajectory_000001.dat");
  const auto again = EmulateDirectory(Options(root_ / "a", 2));
  EXPECT_EQ(again.skipped, 1);
  EXPECT_EQ(again.written, 1);
  EXPECT_EQ(again.events, a.events);
  EXPECT_EQ(ReadFile(root_ / "a" / "trajectory_000001.dat"), dat);

  // other options into the same DIR are refused
  auto other = Options(root_ / "a", 1);
  other.seed = 2;
  EXPECT_THROW(EmulateDirectory(other), Error);
}

TEST_F(EmulateDirectoryTest, ResumeRedoesAFileCutAtAnEventOrLineBoundary) {
  const auto a = EmulateDirectory(Options(root_ / "a", 1));
  const std::string dat = ReadFile(root_ / "a" / "trajectory_000000.dat");
  const std::string csv = ReadFile(root_ / "a" / "trajectory_000001.csv");
  // one event (8 bytes) off the .dat, one line off the ground truth: both still read cleanly
  WriteFileAtomic(root_ / "a" / "trajectory_000000.dat", dat.substr(0, dat.size() - 8));
  const std::string cut = csv.substr(0, csv.rfind('\n', csv.size() - 2) + 1);
  ASSERT_LT(cut.size(), csv.size());
  WriteFileAtomic(root_ / "a" / "trajectory_000001.csv", cut);
  const auto again = EmulateDirectory(Options(root_ / "a", 1));
  EXPECT_EQ(again.written, 2);
  EXPECT_EQ(again.skipped, 0);
  EXPECT_EQ(ReadFile(root_ / "a" / "trajectory_000000.dat"), dat);
  EXPECT_EQ(ReadFile(root_ / "a" / "trajectory_000001.csv"), csv);
  EXPECT_EQ(again.events, a.events);
}

TEST_F(EmulateDirectoryTest, BadInputsAreErrors) {
  auto o = Options(root_ / "c", 1);
  o.in_dir = root_ / "missing";
  EXPECT_THROW(EmulateDirectory(o), Error);
  o = Options(root_ / "c", 0);
  EXPECT_THROW(EmulateDirectory(o), Error);
  // a corrupt trajectory CSV names the file
  WriteFileAtomic(sim_ / "trajectory_000002.csv", "t_us,u_px\n1,2\n");
  try {
    EmulateDirectory(Options(root_ / "d", 1));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory_000002.csv"), std::string::npos) << e.what();
  }
}

// A trajectory that fails on a worker thread is an evtraj::Error naming its file (never an abort),
// and with several bad files it is always the lowest one, whatever the thread count.
TEST_F(EmulateDirectoryTest, WorkerThreadFailuresNameTheLowestBadFile) {
  WriteFileAtomic(sim_ / "trajectory_000002.csv", "t_us,u_px\n1,2\n");
  WriteFileAtomic(sim_ / "trajectory_000003.csv", "not a csv at all");
  WriteFileAtomic(sim_ / "trajectory_000004.csv", "t_us,u_px,v_px\n1,2\n");
  for (int threads : {2, 3, 5}) {
    try {
      EmulateDirectory(Options(root_ / ("w" + std::to_string(threads)), threads));
      FAIL() << "expected an error";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("emulate: trajectory_000002.csv"), std::string::npos) << what;
      EXPECT_EQ(what.find("trajectory_000003"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace evtraj::emulator
