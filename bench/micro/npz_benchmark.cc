// .npz throughput: bytes per second encoded (CRC-32 included) and decoded, one core, for a
// window set the size of the default study's training split (19758 windows, 20 in, 45 out).
// Run: build/bench/evtraj_bench_npz [--benchmark_format=json]
#include <benchmark/benchmark.h>

#include <string>

#include "evtraj/core/util/npz.h"

namespace evtraj {
namespace {

constexpr int64_t kWindows = 19758;

const NpzMembers& WindowSetArchive() {
  static const NpzMembers members = [] {
    std::vector<double> in(kWindows * 20 * 3), out(kWindows * 45 * 3);
    for (size_t i = 0; i < in.size(); ++i) in[i] = 0.001 * static_cast<double>(i % 100003);
    for (size_t i = 0; i < out.size(); ++i) out[i] = 0.002 * static_cast<double>(i % 100019);
    std::vector<int64_t> ids(kWindows);
    for (int64_t i = 0; i < kWindows; ++i) ids[i] = i;
    return NpzMembers{{"window_id", NpyArray::Int64({kWindows}, ids)},
                      {"inputs", NpyArray::Float64({kWindows, 20, 3}, in)},
                      {"targets", NpyArray::Float64({kWindows, 45, 3}, out)}};
  }();
  return members;
}

void BM_EncodeNpz(benchmark::State& state) {
  const NpzMembers& m = WindowSetArchive();
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string archive = EncodeNpz(m);
    bytes = archive.size();
    benchmark::DoNotOptimize(archive.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes));
}
BENCHMARK(BM_EncodeNpz)->Unit(benchmark::kMillisecond);

void BM_DecodeNpz(benchmark::State& state) {
  const std::string archive = EncodeNpz(WindowSetArchive());
  for (auto _ : state) {
    const NpzMembers m = DecodeNpz(archive, "bench.npz");
    benchmark::DoNotOptimize(m.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * archive.size()));
}
BENCHMARK(BM_DecodeNpz)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace evtraj

BENCHMARK_MAIN();
