// The fragment force solve on fragments with mechanisms: the deflated path (the default) against
// K + eps I with two refinement steps (the regularized path), cost and error. A triangular
// lattice (columns x rows, 5 mm pitch) with every fourth interface a crack, and one particle
// hanging by a single interface below every third particle of its bottom row, consecutive
// hanging particles joined by a crack (closed, it makes each pair a three-hinged arch). The load
// is self-balanced and random (tests/solver/fragment_clusters.hpp), so the hanging particles'
// moments are loads that their single interfaces cannot carry. Timed: solve_opening_cracks (the
// fragment world's call: the crack active set from all closed). Counters: `force_error`, the
// largest force error against the dense pseudo-inverse twin over the final crack set, relative to
// the largest force; `path` (0 pinned, 1 deflated, 2 regularized); `rounds` of the active set.
// ForcePathKept: the same call with the crack sets kept between calls. CrackRule: the Coulomb
// cones' solve against the opening rule on the same fragments; CoulombKept: the Coulomb solve
// with and without its decompositions kept. Never part of ctest;
// studies/fragment_force_paths.py charts ForcePath.
//
//   build/bench/bench_fragment_forces
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "fracture/solver/worlds/fragment_forces.hpp"
#include "solver/fragment_clusters.hpp"

namespace {

using namespace fracture::solver;
using testing::Cluster;

struct Fragment {
  Cluster glued;
  std::vector<FragmentInterface> cracks;
};

Fragment cracked_with_hinges(int columns, int rows) {
  const Cluster full = testing::lattice(columns, rows);
  Fragment f;
  f.glued.centroids = full.centroids;
  for (std::size_t k = 0; k < full.interfaces.size(); ++k) {
    (k % 4 == 1 ? f.cracks : f.glued.interfaces).push_back(full.interfaces[k]);
  }
  std::uint32_t previous = 0;
  bool have_previous = false;
  for (int i = 0; i < columns; i += 3) {
    const auto a = static_cast<std::uint32_t>(i);
    const auto p = static_cast<std::uint32_t>(f.glued.centroids.size());
    const Vec2 below = f.glued.centroids[a] + Vec2{0.0, -0.005};
    f.glued.centroids.push_back(below);
    f.glued.interfaces.push_back({a, p, below + Vec2{0.0, 0.0025}, {0.0, -1.0}, 0.003});
    if (have_previous) {
      const Vec2 pa = f.glued.centroids[previous], pb = below;
      f.cracks.push_back({previous, p, 0.5 * (pa + pb), normalized(pb - pa), 0.003});
    }
    previous = p;
    have_previous = true;
  }
  return f;
}

void ForcePath(benchmark::State& state) {
  const auto columns = static_cast<int>(state.range(0));
  const bool deflate = state.range(1) != 0;
  const Fragment f = cracked_with_hinges(columns, columns * 3 / 4);
  const FragmentForceSolver solver(f.glued.centroids, f.glued.interfaces, f.cracks, deflate);
  const std::vector<Wrench> load = testing::balanced_load(f.glued, 7);
  std::vector<std::uint8_t> closed;
  FragmentForceSolver::Result result;
  for (auto _ : state) {
    result = solver.solve_opening_cracks(load, closed);
    benchmark::DoNotOptimize(result.forces.data());
  }
  int rounds = 1;
  {
    // the rounds, counted as the active set runs them
    std::vector<std::uint8_t> on(f.cracks.size(), 1);
    for (;;) {
      const auto r = solver.solve(load, on);
      bool opened = false;
      for (std::size_t j = 0; j < on.size(); ++j) {
        if (on[j] != 0 && r.forces[f.glued.interfaces.size() + j].normal > 0.0) {
          on[j] = 0;
          opened = true;
        }
      }
      if (!opened) break;
      ++rounds;
    }
  }
  const auto [want, want_residual] = testing::pseudo_inverse_twin(f.glued, f.cracks, closed, load);
  double scale = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < want.size(); ++k) {
    scale = std::max(scale, std::hypot(want[k].normal, want[k].tangential));
    worst = std::max(worst, std::hypot(result.forces[k].normal - want[k].normal,
                                       result.forces[k].tangential - want[k].tangential));
  }
  state.counters["particles"] = static_cast<double>(f.glued.centroids.size());
  state.counters["mechanisms"] = static_cast<double>(solver.mechanism_modes());
  state.counters["path"] = static_cast<double>(solver.path());
  state.counters["rounds"] = rounds;
  state.counters["force_error"] = worst / scale;
  state.counters["residual"] = result.residual;
  state.counters["twin_residual"] = want_residual;
}

BENCHMARK(ForcePath)
    ->ArgsProduct({{6, 10, 16}, {1, 0}})
    ->ArgNames({"columns", "deflate"})
    ->Unit(benchmark::kMicrosecond);

// The same call with the crack sets' factors kept between calls (FragmentForceSolver::CrackSets,
// as the fragment world passes one per fragment): the same load every iteration, the case of a
// quiet hold, where every round but the all-closed one finds its set kept. Same bits as
// ForcePath; `kept_sets`: the sets held at the end.
void ForcePathKept(benchmark::State& state) {
  const auto columns = static_cast<int>(state.range(0));
  const Fragment f = cracked_with_hinges(columns, columns * 3 / 4);
  const FragmentForceSolver solver(f.glued.centroids, f.glued.interfaces, f.cracks);
  const std::vector<Wrench> load = testing::balanced_load(f.glued, 7);
  std::vector<std::uint8_t> closed;
  FragmentForceSolver::CrackSets kept;
  FragmentForceSolver::Result result;
  for (auto _ : state) {
    result = solver.solve_opening_cracks(load, closed, &kept);
    benchmark::DoNotOptimize(result.forces.data());
  }
  state.counters["particles"] = static_cast<double>(f.glued.centroids.size());
  state.counters["kept_sets"] = static_cast<double>(kept.kept());
}

BENCHMARK(ForcePathKept)
    ->Arg(6)
    ->Arg(10)
    ->Arg(16)
    ->ArgName("columns")
    ->Unit(benchmark::kMicrosecond);

// The cracks' two rules on the same fragments, the cracks' friction 1: the Coulomb cones
// (solve_coulomb_cracks, the default: a primal active set on the cones' edge
// rays, on the deflated path after a nonnegative least-squares phase) against the opening rule
// (solve_opening_cracks with its crack sets kept, as the fragment world calls it). Counters:
// `cracks`, `carrying` (cracks that carry force in the answer), `rounds` (the Coulomb active set's
// reduced solves; 0 for the opening rule), `stalled`, `force_gap` (the largest force difference
// from the Coulomb answer, relative to its largest force). Both on a pinned fragment (no hanging
// particles, `hinged` 0) and on the deflated one.
// CrackRule's fragments: the lattice with its hanging particles (hinged) or alone, every crack's
// friction 1.
Fragment friction_fragment(int columns, bool hinged) {
  Fragment f = cracked_with_hinges(columns, columns * 3 / 4);
  if (!hinged) { // the lattice alone: drop the hanging particles, their interfaces and cracks
    const Cluster full = testing::lattice(columns, columns * 3 / 4);
    f.glued.centroids = full.centroids;
    const auto keep = [&](const FragmentInterface& i) {
      return i.a < full.centroids.size() && i.b < full.centroids.size();
    };
    std::erase_if(f.glued.interfaces, [&](const FragmentInterface& i) { return !keep(i); });
    std::erase_if(f.cracks, [&](const FragmentInterface& i) { return !keep(i); });
  }
  for (FragmentInterface& c : f.cracks) c.friction = 1.0;
  return f;
}

// A friction fragment with its solver and CrackRule's random self-balanced load.
struct Loaded {
  Fragment f;
  FragmentForceSolver solver;
  std::vector<Wrench> load;
  Loaded(int columns, bool hinged)
      : f(friction_fragment(columns, hinged)),
        solver(f.glued.centroids, f.glued.interfaces, f.cracks),
        load(testing::balanced_load(f.glued, 7)) {}
};

void CrackRule(benchmark::State& state) {
  const bool coulomb = state.range(1) != 0;
  const Loaded fx(static_cast<int>(state.range(0)), state.range(2) != 0);
  const Fragment& f = fx.f;
  const FragmentForceSolver& solver = fx.solver;
  const std::vector<Wrench>& load = fx.load;
  std::vector<std::uint8_t> closed;
  FragmentForceSolver::CrackSets kept;
  FragmentForceSolver::Result result;
  for (auto _ : state) {
    result = coulomb ? solver.solve_coulomb_cracks(load, closed)
                     : solver.solve_opening_cracks(load, closed, &kept);
    benchmark::DoNotOptimize(result.forces.data());
  }
  // How far the answer is from the Coulomb least-energy forces (solve_coulomb_cracks, checked
  // against the brute-force twin in tests/solver/test_coulomb_cracks.cpp): 0 for the Coulomb
  // rule itself; for the opening rule, its error as a model of sticking cracks.
  std::vector<std::uint8_t> reference_closed;
  const auto reference = solver.solve_coulomb_cracks(load, reference_closed);
  double scale = 0.0, gap = 0.0;
  for (std::size_t k = 0; k < reference.forces.size(); ++k) {
    scale = std::max(scale, std::hypot(reference.forces[k].normal, reference.forces[k].tangential));
    gap = std::max(gap, std::hypot(result.forces[k].normal - reference.forces[k].normal,
                                   result.forces[k].tangential - reference.forces[k].tangential));
  }
  state.counters["force_gap"] = gap / scale;
  state.counters["particles"] = static_cast<double>(f.glued.centroids.size());
  state.counters["cracks"] = static_cast<double>(f.cracks.size());
  state.counters["carrying"] = static_cast<double>(std::count(closed.begin(), closed.end(), 1));
  state.counters["rounds"] = static_cast<double>(result.crack_rounds);
  state.counters["stalled"] = result.crack_stalled ? 1.0 : 0.0;
  state.counters["residual"] = result.residual;
}

BENCHMARK(CrackRule)
    ->ArgsProduct({{6, 10, 16}, {0, 1}, {0, 1}})
    ->ArgNames({"columns", "coulomb", "hinged"})
    ->Unit(benchmark::kMicrosecond);

// The Coulomb rule with its reduced problems' decompositions kept between calls (`kept` 1, a
// CrackSets as the fragment world passes one per fragment) or computed every call (`kept` 0,
// CrackRule's coulomb rows): the same load every iteration, the case of a quiet hold, where
// every round finds its set kept. Same bits either way (tests: BoundedQp.*,
// CoulombCracks.KeptDecompositionsGiveTheSameBits). `found`: the fraction of the decompositions
// found kept.
void CoulombKept(benchmark::State& state) {
  const bool keep = state.range(2) != 0;
  const Loaded fx(static_cast<int>(state.range(0)), state.range(1) != 0);
  std::vector<std::uint8_t> closed;
  FragmentForceSolver::CrackSets kept;
  FragmentForceSolver::Result result;
  for (auto _ : state) {
    result = fx.solver.solve_coulomb_cracks(fx.load, closed, keep ? &kept : nullptr);
    benchmark::DoNotOptimize(result.forces.data());
  }
  const double looked = static_cast<double>(kept.cone_hits() + kept.cone_misses());
  state.counters["found"] = looked > 0 ? static_cast<double>(kept.cone_hits()) / looked : 0.0;
  state.counters["cracks"] = static_cast<double>(fx.f.cracks.size());
  state.counters["rounds"] = static_cast<double>(result.crack_rounds);
}

BENCHMARK(CoulombKept)
    ->ArgsProduct({{6, 10, 16}, {0, 1}, {0, 1}})
    ->ArgNames({"columns", "hinged", "kept"})
    ->Unit(benchmark::kMicrosecond);

} // namespace

BENCHMARK_MAIN();
