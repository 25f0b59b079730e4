#include "evtraj/emulator/emulation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"

namespace evtraj::emulator {

void FrameTimingOptions::Validate() const {
  EVTRAJ_CHECK(std::isfinite(frame_rate_hz) && frame_rate_hz >= 1 && frame_rate_hz <= 1e6,
               "frame timing: frame_rate_hz must be in [1, 1e6] Hz, got ", frame_rate_hz);
  EVTRAJ_CHECK(std::isfinite(adaptive_lambda) && adaptive_lambda > 0 && adaptive_lambda <= 10,
               "frame timing: adaptive_lambda must be in (0, 10], got ", adaptive_lambda);
  EVTRAJ_CHECK(std::isfinite(adaptive_max_motion_px) && adaptive_max_motion_px > 0,
               "frame timing: adaptive_max_motion_px must be > 0 px, got ", adaptive_max_motion_px);
  EVTRAJ_CHECK(min_frame_interval_us >= 1 && min_frame_interval_us <= max_frame_interval_us,
               "frame timing: need 1 <= min_frame_interval_us <= max_frame_interval_us, got ",
               min_frame_interval_us, " and ", max_frame_interval_us);
}

void EmulationOptions::Validate() const {
  timing.Validate();
  pixel.Validate();
  clock_jitter.Validate();
  threshold_spread.Validate();
}

namespace {

// Fastest image speed (px/s) of any in-view ball in the ground-truth steps around t_us.
double BallImageSpeedPxps(const scene::GroundTruth& truth, int64_t t_us) {
  const auto& rows = truth.rows;
  auto it = std::lower_bound(rows.begin(), rows.end(), t_us,
                             [](const scene::BallState& r, int64_t t) { return r.t_us < t; });
  const size_t center = static_cast<size_t>(it - rows.begin());
  const size_t balls = static_cast<size_t>(std::max(1, truth.num_balls));
  double fastest = 0;
  // rows of the same ball are `balls` apart; look at the steps just before and after t
  const size_t lo = center >= 2 * balls ? center - 2 * balls : 0;
  const size_t hi = std::min(rows.size(), center + 2 * balls);
  for (size_t i = lo; i < hi && i + balls < rows.size(); ++i) {
    const auto& a = rows[i];
    const auto& b = rows[i + balls];
    if (!a.in_view && !b.in_view) continue;
    const double dt_s = static_cast<double>(b.t_us - a.t_us) * 1e-6;
    if (dt_s <= 0) continue;
    fastest = std::max(fastest, std::hypot(b.u_px - a.u_px, b.v_px - a.v_px) / dt_s);
  }
  return fastest;
}

}  // namespace

EmulatedTrajectory EmulateTrajectory(const scene::SceneModel& scene,
                                     const scene::GroundTruth& truth,
                                     const EmulationOptions& options, Renderer* renderer) {
  options.Validate();
  EVTRAJ_CHECK(!truth.rows.empty(), "emulate: the ground truth has no rows");
  EVTRAJ_CHECK(truth.num_balls == static_cast<int>(scene.balls.size()),
               "emulate: the ground "
               "truth has ",
               truth.num_balls, " balls, the scene '", scene.name, "' has ", scene.balls.size());
  std::unique_ptr<Renderer> owned;
  if (renderer == nullptr) {
    owned = MakeRenderer(options.renderer, scene);
    renderer = owned.get();
  }
  const int w = renderer->width(), h = renderer->height();
  EVTRAJ_CHECK(w == scene.camera.width_px && h == scene.camera.height_px, "emulate: renderer is ",
               w, "x", h, ", the scene's camera is ", scene.camera.width_px, "x",
               scene.camera.height_px);

  EmulatedTrajectory out;
  out.t_begin_us = truth.rows.front().t_us;
  out.t_end_us = truth.rows.back().t_us;
  out.truth = truth;
  out.events = EventPacket(w, h);

  // the thresholds' own stream of the trajectory's noise seed
  const PixelModelOptions pixel =
      DrawThresholds(options.threshold_spread, options.pixel,
                     DeriveSeed(options.pixel.seed, 0, 0x746872 /* "thr" */));
  out.on_threshold = pixel.on_threshold;
  out.off_threshold = pixel.off_threshold;
  PixelModel model(
      w, h, pixel,
      options.reference_full_frames ? PixelModel::Mode::kFullFrame : PixelModel::Mode::kSparse);
  std::vector<float> frame(static_cast<size_t>(w) * h);
  scene::SceneSnapshot snapshot = scene::SnapshotAt(truth, out.t_begin_us);
  renderer->Render(snapshot, frame);
  model.Reset(frame, out.t_begin_us);
  out.frames = 1;
  if (out.t_end_us == out.t_begin_us) return out;

  const FrameTimingOptions& timing = options.timing;
  const double threshold = std::min(pixel.on_threshold, pixel.off_threshold);
  int64_t t = out.t_begin_us;
  int64_t dt = timing.min_frame_interval_us;
  int64_t k = 0;
  while (t < out.t_end_us) {
    int64_t next;
    if (timing.adaptive) {
      next = std::min(out.t_end_us, t + dt);
    } else {
      // frame k at t_begin + round(k / rate): no drift over long trajectories
      ++k;
      next = std::min(out.t_end_us,
                      out.t_begin_us + static_cast<int64_t>(std::llround(
                                           static_cast<double>(k) * 1e6 / timing.frame_rate_hz)));
      if (next <= t) next = t + 1;
    }
    // only the pixels the balls and their shadows cover at either pose are redrawn and stepped
    // from their input (pixels with pending state are stepped too)
    snapshot = scene::SnapshotAt(truth, next);
    PixelStepStats stats;
    if (options.reference_full_frames) {
      renderer->Render(snapshot, frame);
      stats = model.Step(frame, next, &out.events);
    } else {
      const PixelRect changed = renderer->RenderChanged(snapshot, frame);
      stats = model.Step(frame, next, &out.events, &changed);
    }
    ++out.frames;
    if (timing.adaptive) {
      // next interval from the brightness change rate just seen and the ball's image speed
      const double interval_s = static_cast<double>(next - t) * 1e-6;
      double dt_s = static_cast<double>(timing.max_frame_interval_us) * 1e-6;
      const double rate = stats.max_abs_log_change / interval_s;
      if (rate > 0) dt_s = std::min(dt_s, timing.adaptive_lambda * threshold / rate);
      const double speed = BallImageSpeedPxps(truth, next);
      if (speed > 0) dt_s = std::min(dt_s, timing.adaptive_max_motion_px / speed);
      dt = std::clamp<int64_t>(static_cast<int64_t>(dt_s * 1e6), timing.min_frame_interval_us,
                               timing.max_frame_interval_us);
    }
    t = next;
  }
  // the offset's own stream of the trajectory's noise seed
  ApplyClockJitter(options.clock_jitter, DeriveSeed(options.pixel.seed, 0, 0xc10c), out.t_begin_us,
                   out.t_end_us, &out.events);
  return out;
}

std::string EventFileExtension(EventFormat format) {
  switch (format) {
    case EventFormat::kDat:
      return ".dat";
    case EventFormat::kEvt2:
    case EventFormat::kEvt3:
      return ".raw";
    case EventFormat::kText:
      return ".txt";
    case EventFormat::kNpy:
      return ".npy";
  }
  return ".dat";
}

}  // namespace evtraj::emulator
