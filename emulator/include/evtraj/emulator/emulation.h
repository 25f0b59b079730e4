// The emulation pipeline: a simulated trajectory (ground truth) -> rendered frames -> pixel
// model -> events, with the ground truth that travels with them. Called by `evtraj emulate`
// and directly by the bench driver.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "evtraj/core/events/event.h"
#include "evtraj/core/events/event_file.h"
#include "evtraj/emulator/clock_jitter.h"
#include "evtraj/emulator/pixel_model.h"
#include "evtraj/emulator/renderer.h"
#include "evtraj/emulator/threshold_spread.h"
#include "evtraj/scene/ground_truth.h"
#include "evtraj/scene/scene.h"

namespace evtraj::emulator {

// When frames are rendered.
struct FrameTimingOptions {
  // Fixed rate, or adaptive (ESIM's idea): after each frame the next interval is
  //   min(adaptive_lambda * on_threshold / max |d log L / dt|,
  //       adaptive_max_motion_px / (fastest ball image speed)),
  // clamped to [min_frame_interval_us, max_frame_interval_us].
  bool adaptive = false;
  // Fixed frame rate, Hz. Default 1000: on the default scene the fastest in-view ball image
  // speed is 922 px/s (20 trajectories, seed 1), so it moves <= 0.92 px between frames
  // (docs/emulator.md).
  double frame_rate_hz = 1000.0;
  // Adaptive: the largest expected change of the filtered log signal per frame, as a
  // fraction of the ON threshold. Default 0.5.
  double adaptive_lambda = 0.5;
  // Adaptive: the largest ball motion per frame, px. Default 1.
  double adaptive_max_motion_px = 1.0;
  int64_t min_frame_interval_us = 50;
  int64_t max_frame_interval_us = 5000;

  void Validate() const;
};

struct EmulationOptions {
  RendererKind renderer = RendererKind::kOsmesa;
  FrameTimingOptions timing;
  // The pixel model; its seed is the trajectory's noise seed (EmulateDirectory derives one per
  // trajectory from its own seed).
  PixelModelOptions pixel;
  // The recording system's timestamp error, applied to the pixel model's events (off by default).
  ClockJitterOptions clock_jitter;
  // Per-trajectory contrast thresholds drawn around pixel's (off by default).
  ThresholdSpreadOptions threshold_spread;
  // For benchmarks and tests: render every frame whole and step every pixel with the
  // full-frame pixel model (the path before region rendering and the sparse model). The same
  // events. Default false.
  bool reference_full_frames = false;

  void Validate() const;
};

struct EmulatedTrajectory {
  // Events on the ground truth's clock (t_us since the start of the trajectory).
  EventPacket events;
  // The ground-truth rows of the emulated span [t_begin_us, t_end_us], same clock as the events.
  scene::GroundTruth truth;
  int64_t t_begin_us = 0;
  int64_t t_end_us = 0;
  int64_t frames = 0;
  // The contrast thresholds this trajectory was emulated with (pixel's, or threshold_spread's
  // draw).
  double on_threshold = 0;
  double off_threshold = 0;
};

// Renders the trajectory from its first to its last ground-truth time and runs the pixel
// model over the frames: after the first frame only the region the balls and their shadows
// cover at either pose is redrawn (Renderer::RenderChanged) and compared by the sparse model.
// `renderer` may be given to reuse one (it must be for `scene`); otherwise one is made from
// options.renderer. Throws evtraj::Error on bad options, an empty ground truth or one whose ball
// count differs from the scene's.
EmulatedTrajectory EmulateTrajectory(const scene::SceneModel& scene,
                                     const scene::GroundTruth& truth,
                                     const EmulationOptions& options, Renderer* renderer = nullptr);

// `evtraj emulate --in SIMDIR --out DIR`.
//   DIR/trajectory_NNNNNN.<dat|raw|txt>  events of trajectory N
//   DIR/trajectory_NNNNNN.csv            its ground truth (docs/formats.md), same clock
//   DIR/trajectory_NNNNNN.png            accumulated events + projected ground-truth path
//   DIR/trajectory_NNNNNN.avi            event frames (MJPG), with write_video
//   DIR/trajectory_NNNNNN.json           per-trajectory figures; written last (= complete)
//   DIR/manifest.json                    inputs, options, figures, program version
// Trajectory N's outputs depend on (SIMDIR, options, seed, N) only: identical bytes whatever
// the thread count. Complete trajectories are skipped on a rerun; a DIR made with other
// inputs or options is refused.
struct EmulateDirectoryOptions {
  std::filesystem::path in_dir;
  std::filesystem::path out_dir;
  EventFormat format = EventFormat::kDat;
  // Trajectories emulated in parallel (each worker has its own renderer). Default 1.
  int threads = 1;
  // Noise seed: trajectory N uses DeriveSeed(seed, N, stream "emulate").
  uint64_t seed = 1;
  // Also write the event-frame video (.avi).
  bool write_video = false;
  // Event-frame accumulation time of the video, µs. Default 5000 (200 frames per simulated
  // second, played at 30 fps: a slow-motion view).
  int64_t video_frame_us = 5000;
  EmulationOptions emulation;
  bool quiet = false;
  std::string program_version = "unknown";

  void Validate() const;
};

struct EmulateDirectorySummary {
  int64_t trajectories = 0;
  int64_t written = 0;
  int64_t skipped = 0;
  int64_t events = 0;
  int64_t frames = 0;
  double simulated_seconds = 0;
  double wall_seconds = 0;
};

EmulateDirectorySummary EmulateDirectory(const EmulateDirectoryOptions& options);

// File extension of an event format: ".dat", ".raw" (EVT 2.0/3.0) or ".txt".
std::string EventFileExtension(EventFormat format);

}  // namespace evtraj::emulator
