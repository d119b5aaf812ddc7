#include "fracture/mesher/random.hpp"

#include <limits>
#include <stdexcept>

namespace fracture::mesher {

std::int64_t Random::integer(std::int64_t low, std::int64_t high) {
  if (high < low) throw std::invalid_argument("Random::integer: high < low");
  const std::uint64_t span = static_cast<std::uint64_t>(high - low) + 1u;
  if (span == 0) return static_cast<std::int64_t>(engine_()); // the full 64-bit range
  // Accept draws below the largest multiple of span, so every residue is equally likely.
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % span;
  std::uint64_t draw = engine_();
  while (draw >= limit) draw = engine_();
  return low + static_cast<std::int64_t>(draw % span);
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1u);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

} // namespace fracture::mesher
