// Crack forces inside a rigid fragment held in their Coulomb cones
// (FragmentForceSolver::solve_coulomb_cracks), against a dense brute-force twin that enumerates
// every open / edge / inside combination of the cracks (fragment_clusters.hpp, coulomb_twin).
#include "fracture/solver/worlds/fragment_forces.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <vector>

#include "solver/fragment_clusters.hpp"

namespace fracture::solver {
namespace {

using testing::balanced_load;
using testing::Cluster;
using testing::coulomb_twin;
using testing::lattice;

// A 5 x 4 lattice whose interfaces k with k % 7 == 3 are cracks (7 of them), with friction
// coefficients 1, 0.5, 2, 0 (a ray: compression without shear), 1, 0.3, 1.
std::pair<Cluster, std::vector<FragmentInterface>> cracked_block() {
  const Cluster full = lattice(5, 4);
  Cluster base;
  base.centroids = full.centroids;
  std::vector<FragmentInterface> cracks;
  const double friction[] = {1.0, 0.5, 2.0, 0.0, 1.0, 0.3, 1.0};
  for (std::size_t k = 0; k < full.interfaces.size(); ++k) {
    if (k % 7 == 3) {
      cracks.push_back(full.interfaces[k]);
      cracks.back().friction = friction[(cracks.size() - 1) % 7];
    } else {
      base.interfaces.push_back(full.interfaces[k]);
    }
  }
  return {base, cracks};
}

// A 4 x 3 lattice with two particles hanging from particles 0 and 1 by one interface each (two
// mechanisms) and a crack between them (closed, it makes them a three-hinged arch), and three
// of the lattice's interfaces cracks.
std::pair<Cluster, std::vector<FragmentInterface>> hinged_block() {
  const Cluster full = lattice(4, 3);
  Cluster base;
  base.centroids = full.centroids;
  std::vector<FragmentInterface> cracks;
  for (std::size_t k = 0; k < full.interfaces.size(); ++k) {
    (k % 9 == 4 ? cracks : base.interfaces).push_back(full.interfaces[k]);
  }
  for (FragmentInterface& f : cracks) f.friction = 0.8;
  const auto first = static_cast<std::uint32_t>(base.centroids.size());
  for (std::uint32_t a : {0u, 1u}) {
    const auto p = static_cast<std::uint32_t>(base.centroids.size());
    base.centroids.push_back(base.centroids[a] + Vec2{0.0, -0.005});
    base.interfaces.push_back({a, p, base.centroids[a] + Vec2{0.0, -0.0025}, {0.0, -1.0}, 0.003});
  }
  const std::uint32_t second = first + 1;
  cracks.push_back({first, second, 0.5 * (base.centroids[first] + base.centroids[second]),
                    normalized(base.centroids[second] - base.centroids[first]), 0.003, 0.6});
  return {base, cracks};
}

double largest(const std::vector<law::Force>& forces) {
  double m = 0.0;
  for (const law::Force& f : forces) m = std::max(m, std::hypot(f.normal, f.tangential));
  return m;
}

// On a fragment without mechanism, and on one whose two hanging particles only the cracks can
// hold, the active set's forces are the twin's (to 1e-8 of the largest force) on 24 random
// self-balanced loads, with the same cracks carrying force and the twin's residual. The loads
// are harsher than a scene's (large particle moments), so that every state occurs: the test
// requires cracks open, on an edge of their cone and inside it, and loads on which the opening
// rule (solve_opening_cracks, the rule before) leaves the cone or leaves open a crack the twin
// closes; otherwise it would not tell the two apart.
TEST(CoulombCracks, MatchTheBruteForceTwinOnPinnedAndDeflatedFragments) {
  for (bool hinged : {false, true}) {
    const auto [base, cracks] = hinged ? hinged_block() : cracked_block();
    const FragmentForceSolver solver(base.centroids, base.interfaces, cracks);
    ASSERT_EQ(solver.path(),
              hinged ? FragmentForceSolver::Path::deflated : FragmentForceSolver::Path::pinned);
    int seen[4] = {0, 0, 0, 0};
    int opening_rule_differs = 0, carried_residual = 0;
    std::size_t rounds = 0;
    for (std::uint64_t seed = 1; seed <= 24; ++seed) {
      const std::vector<Wrench> load = balanced_load(base, seed);
      std::vector<std::uint8_t> closed;
      const auto got = solver.solve_coulomb_cracks(load, closed);
      const auto twin = coulomb_twin(base, cracks, load);
      ASSERT_EQ(twin.forces.size(), got.forces.size());
      EXPECT_FALSE(got.crack_stalled) << hinged << " " << seed;
      rounds += got.crack_rounds;
      const double scale = largest(twin.forces);
      for (std::size_t k = 0; k < got.forces.size(); ++k) {
        EXPECT_NEAR(got.forces[k].normal, twin.forces[k].normal, 1e-8 * scale)
            << hinged << " " << seed << " " << k;
        EXPECT_NEAR(got.forces[k].tangential, twin.forces[k].tangential, 1e-8 * scale)
            << hinged << " " << seed << " " << k;
      }
      EXPECT_NEAR(got.residual, twin.residual, 1e-9) << hinged << " " << seed;
      if (twin.residual > 1e-6) ++carried_residual;
      for (std::size_t j = 0; j < cracks.size(); ++j) {
        ++seen[twin.state[j]];
        EXPECT_EQ(closed[j] != 0, twin.state[j] != 0) << hinged << " " << seed << " " << j;
      }
      std::vector<std::uint8_t> opened;
      const auto before = solver.solve_opening_cracks(load, opened);
      bool differs = false;
      for (std::size_t j = 0; j < cracks.size(); ++j) {
        const law::Force& f = before.forces[base.interfaces.size() + j];
        differs = differs || (opened[j] == 0 && twin.state[j] != 0) ||
                  std::abs(f.tangential) > cracks[j].friction * -f.normal + 1e-9 * scale;
      }
      if (differs) ++opening_rule_differs;
    }
    EXPECT_GT(seen[0], 0) << hinged << ": no crack open";
    EXPECT_GT(seen[1] + seen[2], 0) << hinged << ": no crack on an edge of its cone";
    EXPECT_GT(seen[3], 0) << hinged << ": no crack inside its cone";
    EXPECT_GT(opening_rule_differs, 0) << hinged;
    if (hinged) {
      EXPECT_GT(carried_residual, 0) << "no load the cones could not hold";
    }
    std::printf("%s: crack states open %d, edge %d, inside %d; the opening rule differs on %d of "
                "24 loads; %.1f active-set rounds per call\n",
                hinged ? "deflated" : "pinned", seen[0], seen[1] + seen[2], seen[3],
                opening_rule_differs, static_cast<double>(rounds) / 24.0);
  }
}

// The answer is a property of the fragment, not of how its cracks are listed: the cracks in
// reverse order give the same forces (to 1e-12 of the largest), on both paths.
TEST(CoulombCracks, TheAnswerDoesNotDependOnTheCracksOrder) {
  for (bool hinged : {false, true}) {
    const auto [base, cracks] = hinged ? hinged_block() : cracked_block();
    std::vector<FragmentInterface> reversed(cracks.rbegin(), cracks.rend());
    const FragmentForceSolver a(base.centroids, base.interfaces, cracks);
    const FragmentForceSolver b(base.centroids, base.interfaces, reversed);
    for (std::uint64_t seed : {2u, 7u, 13u}) {
      const std::vector<Wrench> load = balanced_load(base, seed);
      std::vector<std::uint8_t> ca, cb;
      const auto ra = a.solve_coulomb_cracks(load, ca);
      const auto rb = b.solve_coulomb_cracks(load, cb);
      const double scale = largest(ra.forces);
      const std::size_t k0 = base.interfaces.size(), e = cracks.size();
      for (std::size_t k = 0; k < k0 + e; ++k) {
        const std::size_t kb = k < k0 ? k : k0 + (e - 1 - (k - k0));
        EXPECT_NEAR(ra.forces[k].normal, rb.forces[kb].normal, 1e-12 * scale) << hinged << k;
        EXPECT_NEAR(ra.forces[k].tangential, rb.forces[kb].tangential, 1e-12 * scale)
            << hinged << k;
      }
      for (std::size_t j = 0; j < e; ++j) EXPECT_EQ(ca[j], cb[e - 1 - j]) << hinged << j;
    }
  }
}

// A fragment solves its cracks step after step with one CrackSets (FragmentWorld's): the kept
// decompositions give the forces, flags, rounds and residual of the solve without, to the bit,
// on both paths; a load met before computes nothing again, and a CrackSets used with another
// solver empties itself first.
TEST(CoulombCracks, KeptDecompositionsGiveTheSameBits) {
  for (bool hinged : {false, true}) {
    const auto [base, cracks] = hinged ? hinged_block() : cracked_block();
    const FragmentForceSolver solver(base.centroids, base.interfaces, cracks);
    FragmentForceSolver::CrackSets kept;
    for (int pass = 0; pass < 2; ++pass) {
      for (std::uint64_t seed = 1; seed <= 12; ++seed) {
        const std::vector<Wrench> load = balanced_load(base, seed);
        std::vector<std::uint8_t> plain_closed, kept_closed;
        const auto plain = solver.solve_coulomb_cracks(load, plain_closed);
        const std::size_t missed = kept.cone_misses();
        const auto got = solver.solve_coulomb_cracks(load, kept_closed, &kept);
        ASSERT_EQ(got.forces.size(), plain.forces.size());
        for (std::size_t k = 0; k < got.forces.size(); ++k) {
          EXPECT_EQ(std::memcmp(&got.forces[k], &plain.forces[k], sizeof(law::Force)), 0)
              << hinged << " " << seed << " " << k;
        }
        EXPECT_EQ(kept_closed, plain_closed) << hinged << " " << seed;
        EXPECT_EQ(got.crack_rounds, plain.crack_rounds) << hinged << " " << seed;
        EXPECT_EQ(std::memcmp(&got.residual, &plain.residual, sizeof(double)), 0);
        if (pass == 1) {
          EXPECT_EQ(kept.cone_misses(), missed) << hinged << " " << seed;
        }
      }
    }
    EXPECT_GE(kept.cone_hits(), kept.cone_misses()) << hinged << ": the second pass finds all";
    const FragmentForceSolver other(base.centroids, base.interfaces, cracks);
    std::vector<std::uint8_t> closed;
    other.solve_coulomb_cracks(balanced_load(base, 1), closed, &kept);
    EXPECT_EQ(kept.cone_hits(), 0u) << hinged << ": another solver's sets were found";
  }
}

// Where it breaks down. The cone's two edge rays (-1, +-mu) / sqrt(1 + mu^2) close up as the
// friction goes to 0, and the energy's Hessian in the ray coefficients gets an eigenvalue
// ~ mu^2: at mu = 1e-2 the forces are the twin's to 1e-13 of the largest, at mu = 1e-6 only to
// ~1e-6 (measured 4e-7; 1e-8 at mu = 1e-8, where the ray coefficients no longer resolve T).
// What the code then does: the forces stay admissible (in their cones to round-off) and in
// equilibrium; only their split between the cracks and the glue loses digits. (mu = 0 exactly is
// one ray, N <= 0 and T = 0: no breakdown.) Its other way out, a stall (the active set's cap,
// or a degenerate point on the deflated path), is flagged in Result::crack_stalled and counted
// by the fragment world; it did not occur on 300 random loads of the deflated fragment here.
TEST(CoulombCracks, WhereItBreaksDownTinyFrictionLosesDigitsButStaysAdmissible) {
  for (double mu : {1e-2, 1e-6}) {
    auto [base, cracks] = cracked_block();
    for (FragmentInterface& f : cracks) f.friction = mu;
    const FragmentForceSolver solver(base.centroids, base.interfaces, cracks);
    double worst = 0.0, excess = 0.0, residual = 0.0;
    for (std::uint64_t seed = 1; seed <= 12; ++seed) {
      const std::vector<Wrench> load = balanced_load(base, seed);
      std::vector<std::uint8_t> closed;
      const auto got = solver.solve_coulomb_cracks(load, closed);
      const auto twin = coulomb_twin(base, cracks, load);
      const double scale = largest(twin.forces);
      for (std::size_t k = 0; k < got.forces.size(); ++k) {
        worst = std::max(worst, std::hypot(got.forces[k].normal - twin.forces[k].normal,
                                           got.forces[k].tangential - twin.forces[k].tangential) /
                                    scale);
      }
      for (std::size_t j = 0; j < cracks.size(); ++j) {
        const law::Force& f = got.forces[base.interfaces.size() + j];
        excess = std::max(excess, (std::abs(f.tangential) - mu * -f.normal) / scale);
        excess = std::max(excess, f.normal / scale);
      }
      residual = std::max(residual, got.residual);
      EXPECT_FALSE(got.crack_stalled);
    }
    EXPECT_LT(excess, 1e-15) << mu;
    EXPECT_LT(residual, 1e-12) << mu;
    if (mu > 1e-3) {
      EXPECT_LT(worst, 1e-12) << mu;
    } else {
      EXPECT_LT(worst, 1e-5) << mu;
      EXPECT_GT(worst, 1e-10) << mu << ": no loss at tiny friction; update the comment";
    }
  }
  const auto [base, cracks] = hinged_block();
  const FragmentForceSolver hinged(base.centroids, base.interfaces, cracks);
  int stalls = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    std::vector<std::uint8_t> closed;
    stalls += hinged.solve_coulomb_cracks(balanced_load(base, seed), closed).crack_stalled ? 1 : 0;
  }
  EXPECT_EQ(stalls, 0);
}

} // namespace
} // namespace fracture::solver
