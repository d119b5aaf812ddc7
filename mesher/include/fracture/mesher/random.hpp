// The mesher's random numbers: std::mt19937_64, whose output sequence the C++ standard fixes,
// with our own conversions to doubles and integers. The standard distributions are left out on
// purpose: their algorithms are implementation-defined, so the same seed would give different
// meshes with libstdc++ and libc++. These conversions use only integer operations and one
// exact multiplication, so the same seed gives the same numbers everywhere.
#pragma once

#include <cstdint>
#include <random>

namespace fracture::mesher {

class Random {
public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1): the top 53 bits of one draw, times 2^-53 (exact).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Uniform in [low, high).
  double uniform(double low, double high) { return low + (high - low) * uniform(); }

  /// Uniform integer in [low, high] (inclusive), without modulo bias (rejection).
  std::int64_t integer(std::int64_t low, std::int64_t high);

private:
  std::mt19937_64 engine_;
};

/// A well-mixed seed for stream `stream` derived from `seed` (splitmix64 finaliser), so that
/// grain k of an assembly gets its own independent sequence.
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream);

} // namespace fracture::mesher
