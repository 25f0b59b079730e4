// Trajectories of the default scene simulated per second on one thread: SimulateTrajectory
// (throw draws, redraws and Bullet stepping at 1 kHz, recording every step), no file output.
#include <benchmark/benchmark.h>

#include "evtraj/scene/scene.h"
#include "evtraj/sim/simulator.h"

namespace {

void BM_SimulateTrajectory(benchmark::State& state) {
  const evtraj::scene::SceneModel scene =
      evtraj::scene::LoadScene(EVTRAJ_SOURCE_DIR "/scenes/icub_table.json");
  // warm up: first-touch allocations, Bullet's pools
  benchmark::DoNotOptimize(evtraj::sim::SimulateTrajectory(scene, 1, 0));
  int64_t index = 0, throws = 0, steps = 0;
  for (auto _ : state) {
    const evtraj::sim::Trajectory t = evtraj::sim::SimulateTrajectory(scene, 1, index++);
    throws += 1 + t.redraws;
    steps += static_cast<int64_t>(t.result.truth.rows.size());
    benchmark::DoNotOptimize(t.result.truth.rows.data());
  }
  state.SetItemsProcessed(index);
  state.counters["throws_per_traj"] = static_cast<double>(throws) / index;
  state.counters["steps_per_traj"] = static_cast<double>(steps) / index;
}
BENCHMARK(BM_SimulateTrajectory)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
