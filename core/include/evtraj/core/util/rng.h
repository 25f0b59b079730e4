// Seeded random numbers whose values are fixed by the seed alone (no global RNG, no
// implementation-defined std:: distributions), so outputs are byte-identical everywhere.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace evtraj {

// SplitMix64 finaliser: a well-mixed 64-bit hash of x.
constexpr uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The seed of item `index` of stream `stream` under a global seed: trajectory k of a sharded run
// gets exactly the seed it gets in the unsharded run. Streams separate uses (throw, noise, ...).
constexpr uint64_t DeriveSeed(uint64_t global_seed, uint64_t index, uint64_t stream = 0) {
  return Mix64(Mix64(Mix64(global_seed) ^ index) ^ (stream * 0xD1B54A32D192ED03ull));
}

// xoshiro256** generator with explicit distributions. Not thread-safe: give each thread (or each
// item, with DeriveSeed) its own generator, which also keeps results independent of threads.
class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (auto& s : s_) {
      x = Mix64(x);
      s = x;
    }
  }

  uint64_t NextU64() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n).
  uint64_t Below(uint64_t n) { return static_cast<uint64_t>(Uniform() * static_cast<double>(n)); }
  // Standard normal by Box-Muller (one value per call: no hidden cached state).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // Exponential waiting time with the given rate (events per unit).
  double Exponential(double rate) { return -std::log(1.0 - Uniform()) / rate; }

 private:
  static constexpr uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace evtraj
