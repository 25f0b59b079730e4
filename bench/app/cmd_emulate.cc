// `evtraj emulate`: an emulated ATIS camera over a simulated dataset (--in SIMDIR) or over
// ordinary footage (--video FILE | --frames DIR).
#include <cstdio>
#include <memory>
#include <string>

#include "app/cli_checks.h"
#include "app/commands.h"
#include "evtraj/core/events/event_file.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/emulator/emulation.h"
#include "evtraj/emulator/preview.h"
#include "evtraj/emulator/video_input.h"

namespace evtraj::app {

namespace {

struct EmulateArgs {
  emulator::EmulateDirectoryOptions dir;
  std::filesystem::path video;
  std::filesystem::path frames;
  double fps = 0;
  std::string format = "dat";
  std::string renderer = "osmesa";
  bool clean = false;
};

}  // namespace

void AddEmulateCommand(CLI::App& app) {
  auto a = std::make_shared<EmulateArgs>();
  emulator::PixelModelOptions& px = a->dir.emulation.pixel;
  emulator::FrameTimingOptions& timing = a->dir.emulation.timing;
  CLI::App* cmd = app.add_subcommand(
      "emulate",
      "Emulate an ATIS event camera (renderer + v2e-style pixel model). --in SIMDIR: per "
      "trajectory an event file, its ground truth (.csv), a preview PNG (and .avi with "
      "--video-out) "
      "and manifest.json in --out. --video FILE | --frames DIR: events of ordinary footage.");
  auto* in = cmd->add_option("--in", a->dir.in_dir,
                             "SIMDIR written by evtraj simulate (scene.json + trajectory CSVs)");
  auto* video = cmd->add_option("--video", a->video,
                                "a video file (any OpenCV-readable format) to turn into events");
  auto* frames = cmd->add_option("--frames", a->frames,
                                 "a folder of image frames (file-name order) with timestamps.txt "
                                 "(us, one per image) or --fps");
  in->excludes(video)->excludes(frames);
  video->excludes(frames);
  cmd->add_option("--out", a->dir.out_dir,
                  "output directory (created; rerunning resumes; refused if made with other "
                  "inputs or options); required")
      ->required();
  cmd->add_option("--format", a->format, "event file format: dat, evt2 or txt")
      ->check(CLI::IsMember({"dat", "evt2", "txt"}));
  cmd->add_option("--threads", a->dir.threads,
                  "trajectories emulated in parallel (output identical for any value); "
                  "for --video/--frames, threads of the pixel loop");
  cmd->add_option("--seed", a->dir.seed, "noise seed: trajectory N uses DeriveSeed(seed, N)")
      ->check(SeedRange());
  cmd->add_option("--renderer", a->renderer, "osmesa or analytic")
      ->check(CLI::IsMember({"osmesa", "analytic"}));
  cmd->add_option("--frame-rate", timing.frame_rate_hz,
                  "fixed rendering rate, Hz (the default keeps the ball within 0.92 px per frame "
                  "on the default scene)");
  cmd->add_flag("--adaptive", timing.adaptive,
                "adaptive frame times (ESIM): next interval from the brightness change rate "
                "and the ball's image speed");
  cmd->add_option("--adaptive-lambda", timing.adaptive_lambda,
                  "adaptive: largest log change per frame as a fraction of the ON threshold");
  cmd->add_option("--fps", a->fps,
                  "--video/--frames: frame rate, Hz (0 = the video's own rate or "
                  "timestamps.txt)");
  cmd->add_option("--pos-thres", px.on_threshold, "ON threshold, log units (v2e pos_thres)");
  cmd->add_option("--neg-thres", px.off_threshold, "OFF threshold, log units (v2e neg_thres)");
  cmd->add_option("--sigma-thres", px.threshold_sigma,
                  "per-pixel threshold mismatch, std dev, log units (v2e sigma_thres)");
  cmd->add_option("--cutoff-hz", px.cutoff_hz,
                  "photoreceptor low-pass cutoff at full scale, Hz, 0 = off (v2e cutoff_hz)");
  cmd->add_option("--refractory-us", px.refractory_period_us,
                  "refractory period, us (v2e refractory_period)");
  cmd->add_option("--leak-rate-hz", px.leak_rate_hz,
                  "leak events per pixel per s (v2e leak_rate_hz)");
  cmd->add_option("--shot-noise-rate-hz", px.shot_noise_rate_hz,
                  "shot-noise events per pixel per s in the dark (v2e shot_noise_rate_hz)");
  auto& jitter = a->dir.emulation.clock_jitter;
  cmd->add_option("--clock-jitter-us", jitter.sigma_us,
                  "timestamp error of the recording system: standard deviation of a slowly "
                  "varying offset added to every event's time, us, 0 = off");
  cmd->add_option("--clock-jitter-correlation-us", jitter.correlation_us,
                  "its correlation time (Ornstein-Uhlenbeck), us");
  auto& spread = a->dir.emulation.threshold_spread;
  cmd->add_option("--threshold-log-sigma", spread.log_sigma,
                  "per-trajectory contrast thresholds: standard deviation of log(threshold / "
                  "nominal), one draw per trajectory shared by ON and OFF, 0 = off");
  cmd->add_option("--polarity-log-sigma", spread.polarity_log_sigma,
                  "per-trajectory ON/OFF imbalance: standard deviation of log(ON / OFF), 0 = off");
  cmd->add_flag("--clean", a->clean,
                "ideal pixels: no mismatch, low-pass, refractory, leak or shot noise (v2e "
                "--dvs_params clean); overrides the pixel options");
  cmd->add_flag("--video-out", a->dir.write_video,
                "--in: also write an MJPG .avi of 5 ms event frames per trajectory");
  cmd->add_flag("--quiet", a->dir.quiet, "no progress lines on stderr");

  cmd->callback([a]() {
    emulator::PixelModelOptions& px = a->dir.emulation.pixel;
    if (a->clean) {
      const auto seed = px.seed;
      px = emulator::CleanPixelOptions();
      px.seed = seed;
    }
    a->dir.format = ParseFormatName(a->format);
    a->dir.emulation.renderer = emulator::ParseRendererName(a->renderer);
    a->dir.program_version = EVTRAJ_VERSION;
    if (!a->dir.in_dir.empty()) {
      const emulator::EmulateDirectorySummary s = emulator::EmulateDirectory(a->dir);
      std::printf(
          "emulate: %lld trajectories into %s: %lld written, %lld already complete\n"
          "  events: %lld (%.0f per simulated second)\n"
          "  frames rendered: %lld over %.2f simulated s\n"
          "  time taken: %.2f s (%.2f simulated s per wall s)\n",
          static_cast<long long>(s.trajectories), a->dir.out_dir.string().c_str(),
          static_cast<long long>(s.written), static_cast<long long>(s.skipped),
          static_cast<long long>(s.events),
          s.simulated_seconds > 0 ? s.events / s.simulated_seconds : 0.0,
          static_cast<long long>(s.frames), s.simulated_seconds, s.wall_seconds,
          s.wall_seconds > 0 ? s.simulated_seconds / s.wall_seconds : 0.0);
      return;
    }
    EVTRAJ_CHECK(!a->video.empty() || !a->frames.empty(),
                 "emulate: give one input: --in SIMDIR, --video FILE or --frames DIR");
    emulator::VideoEmulationOptions v;
    v.video_path = a->video;
    v.frames_dir = a->frames;
    v.fps = a->fps;
    v.pixel = px;
    v.pixel.seed = a->dir.seed;
    v.pixel.threads = a->dir.threads;
    v.quiet = a->dir.quiet;
    const emulator::VideoEmulation result = emulator::EmulateVideo(v);
    std::filesystem::create_directories(a->dir.out_dir);
    const std::string stem = !a->video.empty() ? a->video.stem().string() : "frames";
    const auto events_path = a->dir.out_dir / (stem + emulator::EventFileExtension(a->dir.format));
    WriteEvents(events_path, result.events, a->dir.format);
    WriteFileAtomic(a->dir.out_dir / (stem + ".png"), emulator::PreviewPng(result.events, {}));
    std::printf(
        "emulate: %lld frames (%dx%d) -> %zu events in %s\n"
        "  pixel model: %.3f CPU s, %.0f frames per CPU s (decoding on its own thread)\n",
        static_cast<long long>(result.frames), result.events.width(), result.events.height(),
        result.events.size(), events_path.string().c_str(), result.pixel_model_cpu_s,
        result.pixel_model_cpu_s > 0 ? result.frames / result.pixel_model_cpu_s : 0.0);
  });
}

}  // namespace evtraj::app
