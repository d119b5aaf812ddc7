// NLGS against the Newton contact solver (solver/newton_contact.hpp) on generated hyperstatic
// problems (issue 10): the time each needs per solve and the natural-map residual
// (solver/contact_residual.hpp) it reaches. Problems (built once, a few seconds):
//   pile:  a settled pile of 1000 random 6–8-gons (tests/solver/solver_fixtures.hpp), mu = 1;
//   pile03: the same contacts with mu = 0.3;
//   boxes: 900 square boxes stacked in touching columns in a box, mu = 1 (2 points per face).
// Each is solved from a cold start (zero impulses, v = v_free) and (pile, boxes) from a hot
// start (the generating world's NLGS answer, as a warm start would give). Counters: residual
// (relative natural map), iterations (sweeps or Newton iterations), converged, and for Newton
// fell_back (no NLGS fallback runs here: a failure is timed as Newton's attempt alone),
// factorizations, selected.
// Exported problems: FCLib files with /fracture_rows (pipeline/contact_problem_file.hpp) named
// by FRACTURE_CONTACT_PROBLEMS (a folder: every *.hdf5 in it, in name order; or files
// separated by ':') become BM_FileNlgs (to 1e-4 Quad, cap 3000, from the step's warm start) and
// BM_FileNewton (1e-8, no fallback) cases, BM_FileNlgsVariant/<file>/<variant> (NLGS stopped
// on the natural-map residual 1e-7, cap 3000: plain, skip open rows, NNCG) and
// BM_FileFloor/<file>/<operation> (the cost of one sweep, one residual, one Newton iteration, and
// NLGS to 1e-6: what the 1/20 budget is measured against) and
// BM_FileReplicated/<file>/<copies> (the cost of a row update in 1, 4, 16, 64 disjoint copies of
// the step), labelled with the file name; without the variable, or with no file in it, there are no
// such cases (nothing fails). Quote ratios from one run: the machine is shared. Run by hand, never
// by ctest:
//
//   build/bench/bench_contact --benchmark_filter=pile
//   FRACTURE_CONTACT_PROBLEMS=DIR build/bench/bench_contact --benchmark_filter=File
//   build/bench/bench_contact --benchmark_filter=RowCost
// with DIR e.g. runs/contact_solvers/paper/contact_problems (studies/contact_solvers.py).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "fracture/output/fclib_file.hpp"
#include "fracture/pipeline/contact_problem_file.hpp"
#include "fracture/solver/contact/contact_residual.hpp"
#include "fracture/solver/contact/newton_contact.hpp"
#include "solver/contact_problems.hpp"

namespace {

using namespace fracture::solver;
using testing::ContactProblem;

// Built on first use; std::map (ordered) keeps the bench free of hashing.
const ContactProblem& problem(const std::string& name) {
  static std::map<std::string, ContactProblem> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  ContactProblem p;
  if (name.starts_with("pile")) {
    p = testing::problem_of(testing::settled_pile(1000, 40, 1.0, 600));
    // The same contacts with mu = 0.3: the regime where the Newton solver converges.
    if (name.starts_with("pile03")) {
      for (ConstraintRow& r : p.rows) r.friction = 0.3;
    }
  } else {
    p = testing::problem_of(testing::boxes_in_a_box(30, 30, 1.0, 100));
  }
  if (name.ends_with("_cold")) p = testing::cold(p);
  return cache.emplace(name, std::move(p)).first->second;
}

const char* kNames[] = {"pile_cold", "pile_hot", "boxes_cold", "boxes_hot", "pile03_cold"};

void count_rows(benchmark::State& state, const ContactProblem& p) {
  std::size_t contacts = 0, bodies = 0;
  for (const ConstraintRow& r : p.rows) contacts += r.kind == RowKind::contact ? 1 : 0;
  for (const InverseMass& m : p.inv) bodies += m.mass != 0.0 ? 1 : 0;
  state.counters["contacts"] = static_cast<double>(contacts);
  state.counters["bodies"] = static_cast<double>(bodies);
}

// Times solve(q) on fresh copies q of p (the copy is not timed); q is left with the last answer.
template <class Problem, class Solve>
auto timed(benchmark::State& state, const Problem& p, Problem& q, Solve solve) {
  decltype(solve(q)) rep{};
  for (auto _ : state) {
    state.PauseTiming();
    q = p;
    state.ResumeTiming();
    rep = solve(q);
  }
  return rep;
}

template <class Problem>
NlgsReport timed_nlgs(benchmark::State& state, const Problem& p, const NlgsOptions& o, Problem& q) {
  return timed(state, p, q, [&o](Problem& x) { return solve_nlgs(x.rows, x.v, x.inv, o); });
}

template <class Problem>
NewtonContactReport timed_newton(benchmark::State& state, const Problem& p,
                                 const NewtonContactOptions& o, Problem& q) {
  return timed(state, p, q,
               [&o](Problem& x) { return solve_newton_contact(x.rows, x.v, x.inv, o); });
}

// NLGS to a Quad tolerance (range(1): -log10) with a cap (range(2) sweeps), checked every 10.
void BM_Nlgs(benchmark::State& state) {
  const ContactProblem& p = problem(kNames[state.range(0)]);
  NlgsOptions o;
  o.tolerance = std::pow(10.0, -static_cast<double>(state.range(1)));
  o.max_iterations = static_cast<int>(state.range(2));
  o.check_every = 10;
  ContactProblem q;
  const NlgsReport rep = timed_nlgs(state, p, o, q);
  state.SetLabel(kNames[state.range(0)]);
  count_rows(state, p);
  state.counters["residual"] = contact_residual(q.rows, q.v).relative;
  state.counters["iterations"] = rep.iterations;
  state.counters["converged"] = rep.converged;
}
BENCHMARK(BM_Nlgs)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {4, 6, 8}, {3000}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The NLGS variants of contact_solver.hpp, stopped on the natural-map residual.
const char* kVariants[] = {"plain", "skip_open_rows", "nncg"};
NlgsOptions variant_options(int variant, double tolerance) {
  NlgsOptions o;
  o.norm = ConvergenceNorm::residual;
  o.tolerance = tolerance;
  o.max_iterations = 3000;
  o.check_every = 10;
  o.skip_open_rows = variant == 1;
  o.acceleration = variant == 2 ? Acceleration::nncg : Acceleration::none;
  return o;
}

// NLGS variant range(1) to the natural-map residual 10^-range(2), cap 3000, checked every 10.
void BM_NlgsVariant(benchmark::State& state) {
  const ContactProblem& p = problem(kNames[state.range(0)]);
  const NlgsOptions o = variant_options(static_cast<int>(state.range(1)),
                                        std::pow(10.0, -static_cast<double>(state.range(2))));
  ContactProblem q;
  const NlgsReport rep = timed_nlgs(state, p, o, q);
  state.SetLabel(std::string(kNames[state.range(0)]) + " " + kVariants[state.range(1)]);
  count_rows(state, p);
  state.counters["residual"] = rep.residual;
  state.counters["iterations"] = rep.iterations;
  state.counters["converged"] = rep.converged;
}
BENCHMARK(BM_NlgsVariant)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1, 2}, {6, 8}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// 200 NLGS sweeps of p from its warm start without a stop (tolerance 1e-300), checked every 10,
// `skip` skipping the open rows between checks. Counters: ns_per_row_update, CPU time over
// NlgsReport::row_visits; ns_per_row, over rows x sweeps (the contact-sweep of
// docs/scaling.md); skipped, the share of row visits skipped; row_bytes, the rows' memory.
void count_rows(benchmark::State& state, const fracture::pipeline::RowProblem& p);
template <class Problem> void row_cost(benchmark::State& state, const Problem& p, bool skip) {
  NlgsOptions o;
  o.tolerance = 1e-300;
  o.max_iterations = 200;
  o.check_every = 10;
  o.skip_open_rows = skip;
  Problem q;
  const NlgsReport rep = timed_nlgs(state, p, o, q);
  count_rows(state, p);
  const double rows = static_cast<double>(p.rows.size());
  state.counters["row_bytes"] = rows * sizeof(ConstraintRow);
  state.counters["ns_per_row"] = benchmark::Counter(1e-9 * rows * rep.iterations,
                                                    benchmark::Counter::kIsIterationInvariantRate |
                                                        benchmark::Counter::kInvert);
  state.counters["ns_per_row_update"] = benchmark::Counter(
      1e-9 * static_cast<double>(rep.row_visits),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["skipped"] = 1.0 - static_cast<double>(rep.row_visits) / (rows * rep.iterations);
  // What the rows are at the answer: open (no impulse), sliding (on the cone's edge), and how
  // the order chains them: a row after one on the same body pair, or sharing a body with it
  // (its update then waits for the previous one's).
  std::size_t open = 0, sliding = 0, same_pair = 0, shared = 0;
  for (std::size_t k = 0; k < q.rows.size(); ++k) {
    const ConstraintRow& r = q.rows[k];
    if (r.impulse_n == 0.0 && r.impulse_t == 0.0) {
      ++open;
    } else if (std::abs(r.impulse_t) >= r.friction * r.impulse_n * (1.0 - 1e-9)) {
      ++sliding;
    }
    if (k == 0) continue;
    const ConstraintRow& b = q.rows[k - 1];
    same_pair += r.body_a == b.body_a && r.body_b == b.body_b ? 1 : 0;
    shared +=
        r.body_a == b.body_a || r.body_a == b.body_b || r.body_b == b.body_a || r.body_b == b.body_b
            ? 1
            : 0;
  }
  state.counters["open"] = static_cast<double>(open) / rows;
  state.counters["sliding"] = static_cast<double>(sliding) / rows;
  state.counters["same_pair"] = static_cast<double>(same_pair) / rows;
  state.counters["shares_a_body"] = static_cast<double>(shared) / rows;
}

// The cost of one NLGS row update against the problem's size (docs/scaling.md: the time per
// contact-sweep from 75 to 1200 grains): range(0) x range(1) boxes stacked in a box, settled for
// 60 steps, then 200 sweeps from that warm start (no stop: tolerance 1e-300), checked every 10,
// range(2) = 1 skipping the open rows between checks (solver.skip_open_rows, as the oedometer
// scenes do). Counters: ns_per_row_update, CPU time over NlgsReport::row_visits; ns_per_row,
// CPU time over rows x sweeps (the contact-sweep of docs/scaling.md); row_bytes, the rows'
// memory, against the 1 MiB L2 of this machine's cores.
void BM_NlgsRowCost(benchmark::State& state) {
  static std::map<std::pair<std::int64_t, std::int64_t>, ContactProblem> cache;
  const std::pair key{state.range(0), state.range(1)};
  if (!cache.contains(key)) {
    cache.emplace(key, testing::problem_of(testing::boxes_in_a_box(
                           static_cast<int>(key.first), static_cast<int>(key.second), 1.0, 60)));
  }
  row_cost(state, cache.at(key), state.range(2) == 1);
}
BENCHMARK(BM_NlgsRowCost)
    ->Apply([](benchmark::internal::Benchmark* b) {
      for (int skip : {0, 1}) {
        for (auto [columns, layers] : {std::pair{8, 8}, {16, 16}, {32, 32}, {64, 64}, {128, 64}})
          b->Args({columns, layers, skip});
      }
    })
    ->ArgNames({"columns", "layers", "skip"})
    ->Unit(benchmark::kMillisecond);

// Newton to 1e-8 on the natural map after range(1) NLGS sweeps, compliance 10^-range(2).
void BM_Newton(benchmark::State& state) {
  const ContactProblem& p = problem(kNames[state.range(0)]);
  NewtonContactOptions o;
  o.tolerance = 1e-8;
  o.nlgs_presweeps = static_cast<int>(state.range(1));
  o.compliance = std::pow(10.0, -static_cast<double>(state.range(2)));
  o.fall_back_to_nlgs = false;
  ContactProblem q;
  const NewtonContactReport rep = timed_newton(state, p, o, q);
  state.SetLabel(std::string(kNames[state.range(0)]) +
                 (rep.fell_back ? " FAILED: " + rep.failure : ""));
  count_rows(state, p);
  state.counters["residual"] = rep.residual;
  state.counters["iterations"] = rep.iterations;
  state.counters["factorizations"] = rep.factorizations;
  state.counters["converged"] = rep.converged;
  state.counters["selected"] = rep.selected;
  state.counters["fell_back"] = rep.fell_back;
  state.counters["selection_iterations"] = rep.selection_iterations;
}
BENCHMARK(BM_Newton)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 200}, {8}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// --- exported problems (FRACTURE_CONTACT_PROBLEMS) ---------------------------------------
std::vector<std::filesystem::path> problem_files() {
  std::vector<std::filesystem::path> out;
  const char* env = std::getenv("FRACTURE_CONTACT_PROBLEMS");
  if (env == nullptr || *env == '\0') return out;
  const std::string list = env;
  if (std::filesystem::is_directory(list)) {
    for (const auto& e : std::filesystem::directory_iterator(list)) {
      if (e.path().extension() == ".hdf5") out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t end = std::min(list.find(':', start), list.size());
    if (end > start) out.emplace_back(list.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

void count_rows(benchmark::State& state, const fracture::pipeline::RowProblem& p) {
  state.counters["contacts"] = static_cast<double>(p.rows.size() - p.interface_rows);
  state.counters["joint_rows"] = static_cast<double>(p.interface_rows);
}

void file_nlgs(benchmark::State& state, const fracture::pipeline::RowProblem& p) {
  NlgsOptions o;
  o.tolerance = 1e-4;
  o.max_iterations = 3000;
  o.check_every = 10;
  fracture::pipeline::RowProblem q;
  const NlgsReport rep = timed_nlgs(state, p, o, q);
  count_rows(state, p);
  state.counters["residual"] = contact_residual(q.rows, q.v).relative;
  state.counters["iterations"] = rep.iterations;
  state.counters["converged"] = rep.converged;
}

void file_nlgs_variant(benchmark::State& state, const fracture::pipeline::RowProblem& p,
                       int variant) {
  const NlgsOptions o = variant_options(variant, 1e-7);
  fracture::pipeline::RowProblem q;
  const NlgsReport rep = timed_nlgs(state, p, o, q);
  count_rows(state, p);
  state.counters["residual"] = rep.residual;
  state.counters["iterations"] = rep.iterations;
  state.counters["converged"] = rep.converged;
}

void file_newton(benchmark::State& state, const fracture::pipeline::RowProblem& p) {
  NewtonContactOptions o;
  o.tolerance = 1e-8;
  o.fall_back_to_nlgs = false;
  fracture::pipeline::RowProblem q;
  const NewtonContactReport rep = timed_newton(state, p, o, q);
  if (rep.fell_back) state.SetLabel("FAILED: " + rep.failure);
  count_rows(state, p);
  state.counters["residual"] = rep.residual;
  state.counters["iterations"] = rep.iterations;
  state.counters["fell_back"] = rep.fell_back;
}

// What any solver must beat on a warm-started problem, as costs of single operations: one NLGS
// sweep (with its check), one evaluation of the natural-map residual (the stopping test every
// method needs at least once), one Newton iteration (pattern analysis, one numeric
// factorisation, the line search: the least a Newton-type method spends), and NLGS to the
// natural-map residual 1e-6 checked after every sweep (the reference time, whose 1/20
// is the budget for reaching 1e-8). range: 0 sweep, 1 residual, 2 Newton iteration, 3 NLGS to 1e-6.
const char* kFloors[] = {"one_sweep", "one_residual", "one_newton_iteration", "nlgs_to_1e-6"};
void file_floor(benchmark::State& state, const fracture::pipeline::RowProblem& p, int what) {
  count_rows(state, p);
  fracture::pipeline::RowProblem q;
  if (what == 1) {
    for (auto _ : state) {
      ContactResidual r = contact_residual(p.rows, p.v);
      benchmark::DoNotOptimize(r);
    }
    state.counters["residual"] = contact_residual(p.rows, p.v).relative;
    return;
  }
  if (what == 2) {
    NewtonContactOptions o;
    o.tolerance = 1e-8;
    o.max_iterations = 1;
    o.fall_back_to_nlgs = false;
    const NewtonContactReport rep = timed_newton(state, p, o, q);
    state.counters["residual"] = rep.residual;
    state.counters["factorizations"] = rep.factorizations;
    return;
  }
  NlgsOptions o;
  o.norm = ConvergenceNorm::residual;
  o.check_every = 1;
  o.max_iterations = what == 0 ? 1 : 3000;
  o.tolerance = what == 0 ? 1e-300 : 1e-6;
  const NlgsReport rep = timed_nlgs(state, p, o, q);
  state.counters["residual"] = contact_residual(q.rows, q.v).relative;
  state.counters["iterations"] = rep.iterations;
  state.counters["converged"] = rep.converged;
}

// The cost of a row update against the problem's size with its structure held: `copies`
// disjoint copies of the step (copy c's rows on bodies + c x bodies, one copy after the other),
// 200 sweeps from the step's warm start without a stop (tolerance 1e-300), checked every 10,
// skipping open rows between checks, as the oedometer scenes solve. Each copy's rows see the
// same sequence of updates as the step alone, so a cost per update that grows with `copies` is
// the memory's, one that differs between two steps of one size is the problem's
// (docs/scaling.md: the time per contact-sweep from 75 to 1200 grains).
fracture::pipeline::RowProblem replicated(const fracture::pipeline::RowProblem& p, int copies) {
  fracture::pipeline::RowProblem out;
  const auto bodies = static_cast<std::uint32_t>(p.v.size());
  for (int c = 0; c < copies; ++c) {
    for (ConstraintRow r : p.rows) {
      r.body_a += static_cast<std::uint32_t>(c) * bodies;
      r.body_b += static_cast<std::uint32_t>(c) * bodies;
      out.rows.push_back(r);
    }
    out.v.insert(out.v.end(), p.v.begin(), p.v.end());
    out.inv.insert(out.inv.end(), p.inv.begin(), p.inv.end());
  }
  out.interface_rows = p.interface_rows * static_cast<std::size_t>(copies);
  return out;
}

void file_replicated(benchmark::State& state, const fracture::pipeline::RowProblem& one,
                     int copies) {
  row_cost(state, replicated(one, copies), true);
}

void register_files() {
  // Kept alive for the whole run: the benchmarks hold references.
  static std::vector<fracture::pipeline::RowProblem> problems;
  const std::vector<std::filesystem::path> files = problem_files();
  problems.reserve(files.size());
  for (const std::filesystem::path& f : files) {
    try {
      problems.push_back(fracture::pipeline::row_problem(fracture::output::read_fclib_local(f), f));
    } catch (const std::exception& e) {
      std::cerr << "bench_contact: skipping " << f.string() << ": " << e.what() << '\n';
      continue;
    }
    const fracture::pipeline::RowProblem& p = problems.back();
    const std::string name = f.filename().string();
    benchmark::RegisterBenchmark(("BM_FileNlgs/" + name).c_str(),
                                 [&p](benchmark::State& s) { file_nlgs(s, p); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    for (int variant = 0; variant < 3; ++variant) {
      benchmark::RegisterBenchmark(
          ("BM_FileNlgsVariant/" + name + "/" + kVariants[variant]).c_str(),
          [&p, variant](benchmark::State& s) { file_nlgs_variant(s, p, variant); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("BM_FileNewton/" + name).c_str(),
                                 [&p](benchmark::State& s) { file_newton(s, p); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    for (int copies : {1, 4, 16, 64}) {
      benchmark::RegisterBenchmark(
          ("BM_FileReplicated/" + name + "/" + std::to_string(copies)).c_str(),
          [&p, copies](benchmark::State& s) { file_replicated(s, p, copies); })
          ->Unit(benchmark::kMillisecond);
    }
    for (int what = 0; what < 4; ++what) {
      benchmark::RegisterBenchmark(("BM_FileFloor/" + name + "/" + kFloors[what]).c_str(),
                                   [&p, what](benchmark::State& s) { file_floor(s, p, what); })
          ->Unit(benchmark::kMicrosecond)
          ->UseRealTime();
    }
  }
}

} // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  register_files();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
