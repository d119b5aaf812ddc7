// Renumberings for the order-independence tests: a permutation of the bodies (or particles),
// an order in which the interfaces are added and which of them have their sides swapped, all
// drawn from one seed. Header-only; tests/ is on every test target's include path.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

namespace fracture::test_support {

struct Ordering {
  std::vector<std::uint32_t> perm;  ///< new index of original body (particle) i
  std::vector<std::uint32_t> order; ///< interfaces, in the order added
  std::vector<bool> swap;           ///< sides a and b swapped
  std::uint64_t seed = 0;           ///< 0: the identity (tests use it for a fixed row order too)
};

// Seed 0: identity, nothing swapped; others: shuffled numbering, interface order and sides.
inline Ordering ordering(std::size_t bodies, std::size_t interfaces, std::uint64_t seed) {
  Ordering o;
  o.seed = seed;
  o.perm.resize(bodies);
  o.order.resize(interfaces);
  std::iota(o.perm.begin(), o.perm.end(), 0u);
  std::iota(o.order.begin(), o.order.end(), 0u);
  o.swap.assign(interfaces, false);
  if (seed == 0) return o;
  std::mt19937_64 rng(seed);
  std::shuffle(o.perm.begin(), o.perm.end(), rng);
  std::shuffle(o.order.begin(), o.order.end(), rng);
  for (std::size_t k = 0; k < interfaces; ++k) o.swap[k] = (rng() & 1u) != 0;
  return o;
}

} // namespace fracture::test_support
