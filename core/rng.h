#pragma once
// Seeded randomness only (no unseeded RNG anywhere). Per-sample streams make results independent of the
// number of worker threads: sample i always draws from stream(seed, i).

#include <cstdint>
#include <random>

namespace mcv {

using Rng = std::mt19937_64;

// SplitMix64 finaliser: decorrelates (seed, index) pairs into independent 64-bit seeds.
inline std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The RNG stream of sample `index` under `seed`.
inline Rng sample_stream(std::uint64_t seed, std::uint64_t index) { return Rng(mix_seed(seed, index)); }

}  // namespace mcv
