// Latency of one end-point query on one thread (issue 16): a new tracker sample in, the end point
// and the time left out, for the direct model (one encoder pass), the seq2seq rollout (one
// network pass per rolled-out window; Arg = windows, the model's path never leaves the view so
// every query rolls out that many) and the ballistic baseline (fit + extrapolation of up to 1000
// samples). Paper shapes: w_in 20, hidden 25, w_out 45. Items = queries.
#include <benchmark/benchmark.h>

#include "evtraj/core/learn/endpoint_predictor.h"
#include "evtraj/core/learn/seq2seq.h"

namespace evtraj {
namespace {

// A throw moving left at 2 px per 4 ms sample under gravity, as the recorded ones.
void Feed(EndPointPredictor& p, int n, int64_t* t_us, double* x, double* y, double* vy) {
  for (int i = 0; i < n; ++i) {
    *t_us += 4000;
    *x -= 2;
    if (*x < 20) *x = 290;
    *vy += 0.05;
    *y += *vy;
    if (*y > 135) {
      *y = 135;
      *vy = -0.8 * *vy;
    }
    benchmark::DoNotOptimize(p.Push(*t_us, *x, *y));
  }
}

void Run(benchmark::State& state, EndPointPredictor& p) {
  int64_t t_us = 0;
  double x = 290, y = 60, vy = 0;
  Feed(p, 30, &t_us, &x, &y, &vy);  // warm up past w_in + 1 samples
  for (auto _ : state) Feed(p, 1, &t_us, &x, &y, &vy);
  state.SetItemsProcessed(state.iterations());
}

void BM_EndPointDirect(benchmark::State& state) {
  EndPointModel model;
  model.params = InitEndPointParams(model.shape, 1);
  DirectEndPointPredictor p(model);
  Run(state, p);
}
BENCHMARK(BM_EndPointDirect)->Unit(benchmark::kMicrosecond);

void BM_EndPointRollout(benchmark::State& state) {
  Seq2SeqModel model;
  model.params = InitParams(model.shape, 1);
  // outputs near the view's centre: the path never leaves, so each query rolls out Arg windows.
  model.normalization.input_mean = {150, 100, 4};
  model.normalization.input_std = {80, 30, 2};
  model.normalization.target_mean = {150, 100, 90};
  RolloutEndPointOptions o;
  o.max_windows = static_cast<int>(state.range(0));
  RolloutEndPointPredictor p(model, o);
  Run(state, p);
  state.counters["windows"] = p.last_windows();
}
BENCHMARK(BM_EndPointRollout)->Arg(1)->Arg(4)->Arg(20)->Unit(benchmark::kMicrosecond);

void BM_EndPointBallistic(benchmark::State& state) {
  BallisticEndPointOptions o;
  o.ballistic.gravity_px_per_ms2 = 0.0025;
  o.ballistic.table_line_px = 135;
  o.region = {5, 298, 0, 239};
  BallisticEndPointPredictor p(o);
  Run(state, p);
}
BENCHMARK(BM_EndPointBallistic)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace evtraj

BENCHMARK_MAIN();
