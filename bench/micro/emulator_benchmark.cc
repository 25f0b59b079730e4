// Emulator throughput on the default scene: frames rendered per second (OSMesa, analytic),
// pixel-model frames and events per second (304x240, default options), and simulated seconds
// per wall second of the whole simulate -> render (1 kHz) -> emulate chain on one core.
// For the chain on one core, run with LP_NUM_THREADS=0 (llvmpipe then draws on this thread).
#include <benchmark/benchmark.h>

#include <vector>

#include "evtraj/emulator/emulation.h"
#include "evtraj/emulator/pixel_model.h"
#include "evtraj/emulator/renderer.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/simulator.h"

namespace {

using evtraj::emulator::RendererKind;

const evtraj::scene::SceneModel& Scene() {
  static const evtraj::scene::SceneModel scene =
      evtraj::scene::LoadScene(EVTRAJ_SOURCE_DIR "/scenes/icub_table.json");
  return scene;
}

const evtraj::scene::GroundTruth& Truth() {
  static const evtraj::scene::GroundTruth truth =
      evtraj::sim::SimulateTrajectory(Scene(), 1, 0).result.truth;
  return truth;
}

void BM_Render(benchmark::State& state) {
  const auto kind = static_cast<RendererKind>(state.range(0));
  auto renderer = evtraj::emulator::MakeRenderer(kind, Scene());
  const auto& truth = Truth();
  std::vector<float> frame(static_cast<size_t>(renderer->width()) * renderer->height());
  renderer->Render(evtraj::scene::SnapshotAt(truth, 0), frame);  // warm up
  int64_t t = 0, frames = 0;
  const int64_t t_end = truth.rows.back().t_us;
  for (auto _ : state) {
    renderer->Render(evtraj::scene::SnapshotAt(truth, t), frame);
    benchmark::DoNotOptimize(frame.data());
    t = (t + 1000) % t_end;
    ++frames;
  }
  state.SetItemsProcessed(frames);
  state.SetLabel(evtraj::emulator::RendererName(kind));
}
BENCHMARK(BM_Render)
    ->Arg(static_cast<int>(RendererKind::kAnalytic))
    ->Arg(static_cast<int>(RendererKind::kOsmesa))
    ->Unit(benchmark::kMicrosecond);

// 1 kHz frames of the default trajectory, rendered once beforehand.
const std::vector<std::vector<float>>& Frames() {
  static const std::vector<std::vector<float>> frames = [] {
    auto renderer = evtraj::emulator::MakeRenderer(RendererKind::kAnalytic, Scene());
    std::vector<std::vector<float>> out;
    for (int64_t t = 0; t <= Truth().rows.back().t_us; t += 1000) {
      out.emplace_back(static_cast<size_t>(renderer->width()) * renderer->height());
      renderer->Render(evtraj::scene::SnapshotAt(Truth(), t), out.back());
    }
    return out;
  }();
  return frames;
}

void BM_PixelModel(benchmark::State& state) {
  const auto& frames = Frames();
  evtraj::emulator::PixelModelOptions options;
  options.threads = static_cast<int>(state.range(0));
  const auto& cam = Scene().camera;
  evtraj::emulator::PixelModel model(cam.width_px, cam.height_px, options);
  evtraj::EventPacket events(cam.width_px, cam.height_px);
  int64_t processed = 0, produced = 0;
  for (auto _ : state) {
    // one pass over the trajectory per batch: reset state, reuse the packet's storage
    state.PauseTiming();
    model.Reset(frames[0], 0);
    events.Clear();
    state.ResumeTiming();
    for (size_t k = 1; k < frames.size(); ++k) {
      model.Step(frames[k], static_cast<int64_t>(k) * 1000, &events);
    }
    processed += static_cast<int64_t>(frames.size() - 1);
    produced += static_cast<int64_t>(events.size());
  }
  state.SetItemsProcessed(processed);
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(produced), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PixelModel)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// simulate -> render -> emulate, one trajectory per iteration, one thread.
void BM_Chain(benchmark::State& state) {
  const auto kind = static_cast<RendererKind>(state.range(0));
  auto renderer = evtraj::emulator::MakeRenderer(kind, Scene());
  evtraj::emulator::EmulationOptions options;
  options.renderer = kind;
  int64_t index = 0;
  double simulated_s = 0;
  for (auto _ : state) {
    const auto trajectory = evtraj::sim::SimulateTrajectory(Scene(), 1, index++);
    options.pixel.seed = static_cast<uint64_t>(index);
    const auto result = evtraj::emulator::EmulateTrajectory(Scene(), trajectory.result.truth,
                                                            options, renderer.get());
    simulated_s += static_cast<double>(result.t_end_us - result.t_begin_us) * 1e-6;
    benchmark::DoNotOptimize(result.events.size());
  }
  state.counters["simulated_s_per_wall_s"] =
      benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.SetLabel(evtraj::emulator::RendererName(kind) + " 1 kHz");
}
BENCHMARK(BM_Chain)
    ->Arg(static_cast<int>(RendererKind::kAnalytic))
    ->Arg(static_cast<int>(RendererKind::kOsmesa))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
