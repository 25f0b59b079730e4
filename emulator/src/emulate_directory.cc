// EmulateDirectory: every trajectory of a SIMDIR through EmulateTrajectory, with previews,
// resume and a manifest.
#include <algorithm>
#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/hash.h"
#include "evtraj/core/util/parallel_for.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/emulator/emulation.h"
#include "evtraj/emulator/preview.h"

namespace evtraj::emulator {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kManifestFormat = "evtraj-emulate-manifest";
// Stream of DeriveSeed for the per-trajectory pixel-model seed.
constexpr uint64_t kStreamEmulate = 0x656d75;  // "emu"

struct Item {
  int64_t index = 0;
  std::string stem;  // trajectory_NNNNNN
  fs::path truth_path;
};

std::vector<Item> ListTrajectories(const fs::path& dir) {
  EVTRAJ_CHECK(fs::is_directory(dir), "emulate: input ", dir, " is not a directory");
  const std::regex name("trajectory_([0-9]{6,})\\.csv");
  std::vector<Item> items;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string file = entry.path().filename().string();
    if (!entry.is_regular_file() || !std::regex_match(file, m, name)) continue;
    items.push_back({std::stoll(m[1].str()), entry.path().stem().string(), entry.path()});
  }
  std::sort(items.begin(), items.end(),
            [](const Item& a, const Item& b) { return a.index < b.index; });
  EVTRAJ_CHECK(!items.empty(), "emulate: ", dir,
               " holds no trajectory_NNNNNN.csv files (expected the output of evtraj simulate)");
  return items;
}

json OptionsJson(const EmulateDirectoryOptions& o) {
  const auto& p = o.emulation.pixel;
  const auto& t = o.emulation.timing;
  return {
      {"event_format", FormatName(o.format)},
      {"seed", o.seed},
      {"renderer", RendererName(o.emulation.renderer)},
      {"video", o.write_video},
      {"video_frame_us", o.video_frame_us},
      {"timing",
       {{"adaptive", t.adaptive},
        {"frame_rate_hz", t.frame_rate_hz},
        {"adaptive_lambda", t.adaptive_lambda},
        {"adaptive_max_motion_px", t.adaptive_max_motion_px},
        {"min_frame_interval_us", t.min_frame_interval_us},
        {"max_frame_interval_us", t.max_frame_interval_us}}},
      {"pixel",
       {{"on_threshold", p.on_threshold},
        {"off_threshold", p.off_threshold},
        {"threshold_sigma", p.threshold_sigma},
        {"min_threshold", p.min_threshold},
        {"linear_below_luminance", p.linear_below_luminance},
        {"cutoff_hz", p.cutoff_hz},
        {"lowpass_luminance_offset", p.lowpass_luminance_offset},
        {"lowpass_full_scale_luminance", p.lowpass_full_scale_luminance},
        {"refractory_period_us", p.refractory_period_us},
        {"leak_rate_hz", p.leak_rate_hz},
        {"shot_noise_rate_hz", p.shot_noise_rate_hz},
        {"shot_noise_bright_factor", p.shot_noise_bright_factor}}},
      {"clock_jitter",
       {{"sigma_us", o.emulation.clock_jitter.sigma_us},
        {"correlation_us", o.emulation.clock_jitter.correlation_us}}},
      {"threshold_spread",
       {{"log_sigma", o.emulation.threshold_spread.log_sigma},
        {"polarity_log_sigma", o.emulation.threshold_spread.polarity_log_sigma}}},
  };
}

struct Figures {
  int64_t events = 0, on = 0, frames = 0, t_begin_us = 0, t_end_us = 0;
  // data rows of the ground-truth CSV (-1: not recorded, by an older version)
  int64_t truth_rows = -1;
  // the contrast thresholds it was emulated with (0: not recorded, by an older version)
  double on_threshold = 0, off_threshold = 0;
};

json FiguresJson(const std::string& stem, const std::string& event_file, const Figures& f) {
  return {{"trajectory", stem},
          {"event_file", event_file},
          {"events", f.events},
          {"on", f.on},
          {"off", f.events - f.on},
          {"frames", f.frames},
          {"t_begin_us", f.t_begin_us},
          {"t_end_us", f.t_end_us},
          {"truth_rows", f.truth_rows},
          {"on_threshold", f.on_threshold},
          {"off_threshold", f.off_threshold}};
}

Figures ReadFigures(const fs::path& path) {
  try {
    const json j = json::parse(ReadFile(path));
    Figures f;
    f.events = j.at("events").get<int64_t>();
    f.on = j.at("on").get<int64_t>();
    f.frames = j.at("frames").get<int64_t>();
    f.t_begin_us = j.at("t_begin_us").get<int64_t>();
    f.t_end_us = j.at("t_end_us").get<int64_t>();
    f.truth_rows = j.value("truth_rows", int64_t{-1});
    f.on_threshold = j.value("on_threshold", 0.0);
    f.off_threshold = j.value("off_threshold", 0.0);
    return f;
  } catch (const json::exception& e) {
    Fail("emulate: ", path, " is not a valid per-trajectory summary (", e.what(),
         "); delete it to redo that trajectory");
  }
}

// Whether a finished trajectory's event file holds the events its summary counts and its
// ground truth ends in a newline.
bool KeptFilesIntact(const fs::path& base, const std::string& ext, const Figures& f) {
  try {
    const EventFileSummary s = SummarizeEventFile(base.string() + ext);
    if (static_cast<int64_t>(s.count) != f.events || static_cast<int64_t>(s.on) != f.on)
      return false;
  } catch (const Error&) {
    return false;
  }
  // the ground truth: the header line and its rows, ending in a newline
  std::FILE* csv = std::fopen((base.string() + ".csv").c_str(), "rb");
  if (csv == nullptr) return false;
  int64_t lines = 0;
  int c = 0, last = 0;
  while ((c = std::fgetc(csv)) != EOF) {
    lines += c == '\n';
    last = c;
  }
  std::fclose(csv);
  return last == '\n' && (f.truth_rows < 0 || lines == f.truth_rows + 1) &&
         fs::exists(base.string() + ".png");
}

}  // namespace

void EmulateDirectoryOptions::Validate() const {
  EVTRAJ_CHECK(!in_dir.empty(), "emulate: no input directory (--in SIMDIR)");
  EVTRAJ_CHECK(!out_dir.empty(), "emulate: no output directory (--out DIR)");
  EVTRAJ_CHECK(threads >= 1 && threads <= 256, "emulate: threads must be in 1..256, got ", threads);
  EVTRAJ_CHECK(video_frame_us >= 1, "emulate: video_frame_us must be >= 1 us, got ",
               video_frame_us);
  EVTRAJ_CHECK(format != EventFormat::kEvt3 && format != EventFormat::kNpy,
               "emulate: ", FormatName(format),
               " is not an emulator output (later stages read dat, evt2 or txt; evtraj convert "
               "writes evt3 and npy); choose dat, evt2 or txt");
  emulation.Validate();
}

EmulateDirectorySummary EmulateDirectory(const EmulateDirectoryOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const fs::path scene_path = options.in_dir / "scene.json";
  EVTRAJ_CHECK(fs::exists(scene_path), "emulate: ", options.in_dir,
               " has no scene.json (expected the output of evtraj simulate)");
  const scene::SceneModel scene = scene::LoadScene(scene_path);
  const std::vector<Item> items = ListTrajectories(options.in_dir);
  fs::create_directories(options.out_dir);

  // the manifest header identifies inputs and options; a DIR made otherwise is refused
  const json options_json = OptionsJson(options);
  const std::string config_hash = ContentHash(options_json.dump() + scene.content_hash);
  const fs::path manifest_path = options.out_dir / "manifest.json";
  if (fs::exists(manifest_path)) {
    json old;
    try {
      old = json::parse(ReadFile(manifest_path));
    } catch (const json::exception& e) {
      Fail("emulate: ", manifest_path, " is not valid JSON (", e.what(), ")");
    }
    EVTRAJ_CHECK(old.value("format", "") == kManifestFormat, "emulate: ", manifest_path,
                 " is not an evtraj emulate manifest (expected \"format\": \"", kManifestFormat,
                 "\")");
    EVTRAJ_CHECK(old.value("config_hash", "") == config_hash, "emulate: ", options.out_dir,
                 " was made from another scene or with other options (config_hash ",
                 old.value("config_hash", "?"), ", now ", config_hash,
                 "); use another --out or delete it");
  }
  json manifest = {{"format", kManifestFormat},
                   {"program_version", options.program_version},
                   {"input_dir", fs::absolute(options.in_dir).lexically_normal().string()},
                   {"scene", scene.name},
                   {"scene_hash", scene.content_hash},
                   {"config_hash", config_hash},
                   {"options", options_json},
                   {"trajectories", json::array()}};
  WriteFileAtomic(manifest_path, manifest.dump(2) + "\n");

  const std::string ext = EventFileExtension(options.format);
  std::vector<Figures> figures(items.size());
  std::vector<char> skipped(items.size(), 0);
  Progress progress("emulate", static_cast<int64_t>(items.size()), "traj", options.quiet);
  // one renderer per worker, made on first use by the worker's own thread
  std::vector<std::unique_ptr<Renderer>> renderers(options.threads);
  ParallelFor(static_cast<int64_t>(items.size()), options.threads, [&](int64_t ii, int worker) {
    const size_t i = static_cast<size_t>(ii);
    const Item& item = items[i];
    const fs::path base = options.out_dir / item.stem;
    const fs::path summary_path = fs::path(base.string() + ".json");
    try {
      if (fs::exists(summary_path)) {
        const Figures kept = ReadFigures(summary_path);
        // kept only if its files are still whole (one cut at an event boundary reads fine)
        if (KeptFilesIntact(base, ext, kept)) {
          figures[i] = kept;
          skipped[i] = 1;
          progress.Advance();
          return;
        }
      }
      std::unique_ptr<Renderer>& renderer = renderers[worker];
      if (!renderer) renderer = MakeRenderer(options.emulation.renderer, scene);
      const scene::GroundTruth truth = scene::ReadGroundTruth(item.truth_path);
      EmulationOptions emulation = options.emulation;
      emulation.pixel.seed =
          DeriveSeed(options.seed, static_cast<uint64_t>(item.index), kStreamEmulate);
      emulation.pixel.threads = 1;
      const EmulatedTrajectory result = EmulateTrajectory(scene, truth, emulation, renderer.get());
      WriteEvents(base.string() + ext, result.events, options.format);
      scene::WriteGroundTruth(base.string() + ".csv", result.truth);
      std::vector<PixelPoint> path;
      for (const auto& row : result.truth.rows)
        if (row.in_view) path.push_back({row.u_px, row.v_px});
      WriteFileAtomic(base.string() + ".png", PreviewPng(result.events, path));
      if (options.write_video) {
        WriteEventVideo(base.string() + ".avi", result.events, result.t_begin_us, result.t_end_us,
                        options.video_frame_us);
      }
      Figures f;
      f.events = static_cast<int64_t>(result.events.size());
      for (const Event& e : result.events) f.on += e.polarity;
      f.frames = result.frames;
      f.t_begin_us = result.t_begin_us;
      f.t_end_us = result.t_end_us;
      f.truth_rows = static_cast<int64_t>(result.truth.rows.size());
      f.on_threshold = result.on_threshold;
      f.off_threshold = result.off_threshold;
      figures[i] = f;
      // written last: its presence marks the trajectory complete
      WriteFileAtomic(summary_path, FiguresJson(item.stem, item.stem + ext, f).dump(2) + "\n");
      progress.Advance();
    } catch (const std::exception& e) {
      Fail("emulate: ", item.truth_path.filename().string(), ": ", e.what());
    }
  });
  progress.Finish();

  EmulateDirectorySummary summary;
  summary.trajectories = static_cast<int64_t>(items.size());
  for (size_t i = 0; i < items.size(); ++i) {
    const Figures& f = figures[i];
    manifest["trajectories"].push_back(FiguresJson(items[i].stem, items[i].stem + ext, f));
    summary.skipped += skipped[i];
    summary.events += f.events;
    summary.frames += f.frames;
    summary.simulated_seconds += static_cast<double>(f.t_end_us - f.t_begin_us) * 1e-6;
  }
  summary.written = summary.trajectories - summary.skipped;
  manifest["totals"] = {{"trajectories", summary.trajectories},
                        {"events", summary.events},
                        {"frames", summary.frames},
                        {"simulated_seconds", summary.simulated_seconds}};
  WriteFileAtomic(manifest_path, manifest.dump(2) + "\n");
  summary.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace evtraj::emulator
