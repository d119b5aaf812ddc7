#include "fracture/solver/contact/contact_solver.hpp"

#include "fracture/solver/contact/contact_residual.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>

namespace fracture::solver {

using detail::apply_delta;
using detail::relative_velocity;

Acceleration parse_acceleration(std::string_view name) {
  if (name == "none") return Acceleration::none;
  if (name == "nncg") return Acceleration::nncg;
  throw std::invalid_argument("acceleration must be 'none' or 'nncg', got '" + std::string(name) +
                              "'");
}

std::string_view to_string(Acceleration acceleration) {
  return acceleration == Acceleration::nncg ? "nncg" : "none";
}

namespace {

// Portable deterministic shuffle (splitmix64 + Fisher–Yates), identical on every platform.
inline std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

} // namespace

namespace {
// The local solve, inlined into the sweep (the exported function below calls it).
inline Vec2 signorini_coulomb(const ConstraintRow& row, double u0n, double u0t) {
  // 1. No contact: the row is open without impulse.
  if (u0n >= 0.0) return {0.0, 0.0};
  const double mu = row.friction;
  // 2. Stick: U = 0.
  const double rn = -(row.inv_nn * u0n + row.inv_nt * u0t);
  const double rt = -(row.inv_nt * u0n + row.inv_tt * u0t);
  if (rn >= 0.0 && std::abs(rt) <= mu * rn) return {rn, rt};
  // 3. Slide: r_t = -s mu r_n with s = sign(U_t); U_n = 0 fixes r_n. Try the sign of the
  // sliding velocity without friction first, then the other one.
  const double first = u0t >= 0.0 ? 1.0 : -1.0;
  for (double s : {first, -first}) {
    const double den = row.w_nn - s * mu * row.w_nt;
    if (!(den > 0.0)) continue;
    const double slide_n = -u0n / den;
    const double ut = u0t + (row.w_nt - s * mu * row.w_tt) * slide_n;
    if (s * ut >= 0.0) return {slide_n, -s * mu * slide_n};
  }
  // 4. Not reached for physical W (|W_nt| small against W_nn / mu); projection as a safe net.
  const double pn = std::max(0.0, -u0n / row.w_nn);
  return {pn, std::clamp(-u0t / row.w_tt, -mu * pn, mu * pn)};
}
} // namespace

Vec2 solve_signorini_coulomb(const ConstraintRow& row, double u0n, double u0t) {
  return signorini_coulomb(row, u0n, u0t);
}

Vec2 solve_bilateral(const ConstraintRow& row, double u0n, double u0t) {
  return {-(row.inv_nn * u0n + row.inv_nt * u0t), -(row.inv_nt * u0n + row.inv_tt * u0t)};
}

void validate(const NlgsOptions& o) {
  if (o.max_iterations < 1) {
    throw std::invalid_argument("NLGS: max_iterations must be >= 1, got " +
                                std::to_string(o.max_iterations));
  }
  if (!(o.tolerance > 0.0)) throw std::invalid_argument("NLGS: tolerance must be > 0");
  if (o.check_every < 1) throw std::invalid_argument("NLGS: check_every must be >= 1");
  if (o.partitions < 1 || o.partitions > 256) {
    throw std::invalid_argument("NLGS: partitions must be in [1, 256], got " +
                                std::to_string(o.partitions));
  }
  if (o.threads < 1 || o.threads > 256) {
    throw std::invalid_argument("NLGS: threads must be in [1, 256], got " +
                                std::to_string(o.threads));
  }
  if (!(o.relaxation > 0.0 && o.relaxation < 2.0)) {
    throw std::invalid_argument("NLGS: relaxation must be in (0, 2), got " +
                                std::to_string(o.relaxation));
  }
  if (o.order == RowOrder::partitioned && o.skip_open_rows) {
    throw std::invalid_argument(
        "NLGS: skip_open_rows is not implemented for the partitioned order");
  }
  // NNCG's recurrence assumes the same plain sweep every time; each of these broke it on the
  // paper sample's contact problems (docs/solver.md): stalls at residual ~3e-6 where plain NLGS
  // reaches 3e-8.
  if (o.acceleration == Acceleration::nncg) {
    if (o.skip_open_rows) throw std::invalid_argument("NLGS: nncg does not take skip_open_rows");
    if (o.relaxation != 1.0) {
      throw std::invalid_argument("NLGS: nncg needs relaxation 1, got " +
                                  std::to_string(o.relaxation));
    }
    if (o.order != RowOrder::fixed && o.order != RowOrder::shuffled) {
      throw std::invalid_argument("NLGS: nncg needs the fixed or shuffled order");
    }
  }
}

namespace {

struct SweepNorms {
  double sum_du2 = 0.0, max_du2 = 0.0, sum_wr2 = 0.0;
  std::uint64_t visits = 0; ///< rows visited (not skipped as open)
};

// Quad's drift of one row: its velocity now against the one it had on leaving its last visit.
inline void add_drift(SweepNorms& norms, Vec2 u, Vec2 last) {
  const Vec2 du = u - last;
  const double du2 = dot(du, du);
  norms.sum_du2 += du2;
  norms.max_du2 = std::max(norms.max_du2, du2);
}

// One row of a Gauss–Seidel sweep. Record: store the row's velocity on leaving it (the sweep
// before a check needs it); Check: accumulate the norms against the stored value.
template <bool Record, bool Check>
inline void visit(ConstraintRow& row, std::size_t index, BodyVelocity* vel, const InverseMass* im,
                  double omega, Vec2* last_u, SweepNorms& norms) {
  // 1. Local velocity, and with this row's impulse removed plus the bias: U0.
  const Vec2 u = relative_velocity(row, vel);
  const double u0n = u.x - row.w_nn * row.impulse_n - row.w_nt * row.impulse_t + row.bias_n;
  const double u0t = u.y - row.w_nt * row.impulse_n - row.w_tt * row.impulse_t + row.bias_t;
  // An open contact that stays open (no impulse, separating): the solve would return zero and
  // change nothing, so only the norms see it. The same bits as the full visit, sooner.
  if (row.kind == RowKind::contact && u0n >= 0.0 && row.impulse_n == 0.0 && row.impulse_t == 0.0) {
    if constexpr (Check) add_drift(norms, u, last_u[index]);
    if constexpr (Record) last_u[index] = u;
    return;
  }
  // 2. Exact local solution with the other rows frozen.
  Vec2 r = row.kind == RowKind::contact ? signorini_coulomb(row, u0n, u0t)
                                        : solve_bilateral(row, u0n, u0t);
  // 3. Relaxation (a convex combination keeps r in the Coulomb cone for omega <= 1).
  if (omega != 1.0) {
    r.x = omega * r.x + (1.0 - omega) * row.impulse_n;
    r.y = omega * r.y + (1.0 - omega) * row.impulse_t;
    if (row.kind == RowKind::contact) {
      r.x = std::max(r.x, 0.0);
      r.y = std::clamp(r.y, -row.friction * r.x, row.friction * r.x);
    }
  }
  // 4. Apply the change to both bodies.
  const double dr_n = r.x - row.impulse_n;
  const double dr_t = r.y - row.impulse_t;
  apply_delta(row, dr_n, dr_t, vel, im);
  row.impulse_n = r.x;
  row.impulse_t = r.y;
  // 5. Velocity change since this row's previous visit, caused by the other rows: the row
  // satisfied its law after that visit, so du measures how far it is from it now.
  if constexpr (Check) {
    add_drift(norms, u, last_u[index]);
    const double wrn = row.w_nn * r.x + row.w_nt * r.y;
    const double wrt = row.w_nt * r.x + row.w_tt * r.y;
    norms.sum_wr2 += wrn * wrn + wrt * wrt;
  }
  if constexpr (Record) {
    last_u[index] = {u.x + row.w_nn * dr_n + row.w_nt * dr_t,
                     u.y + row.w_nt * dr_n + row.w_tt * dr_t};
  }
}

// An open contact row: its last visit left it no impulse (skip_open_rows).
inline bool open_row(const ConstraintRow& row) {
  return row.kind == RowKind::contact && row.impulse_n == 0.0 && row.impulse_t == 0.0;
}

// With skip_open_rows, `open` holds open_row() of every row, one byte each, kept up to date
// after every visit (a row's impulse changes only there): a skipping sweep reads the byte
// instead of the row, whose two cache lines (kind and impulses) would otherwise be loaded for
// nothing. The same decisions as open_row() on the row, so the same bits. `skip`: this sweep
// skips the open rows; `open` is nullptr when skip_open_rows is off.
template <bool Record, bool Check>
SweepNorms sweep(ConstraintRow* rows, const std::uint32_t* order, std::size_t n, BodyVelocity* vel,
                 const InverseMass* im, double omega, Vec2* last_u, bool backward,
                 std::uint8_t* open, bool skip) {
  SweepNorms norms;
  auto one = [&](std::size_t index) {
    if (skip && open[index]) return;
    ++norms.visits;
    visit<Record, Check>(rows[index], index, vel, im, omega, last_u, norms);
    if (open) open[index] = open_row(rows[index]) ? 1 : 0;
  };
  if (backward) {
    for (std::size_t k = n; k-- > 0;) one(k);
    return norms;
  }
  for (std::size_t k = 0; k < n; ++k) one(order ? order[k] : k);
  return norms;
}

// NNCG's step after a sweep (Acceleration::nncg): g = r - r_before, p = beta p + g with the
// restart rule, and the impulses moved by beta p (the previous direction), v kept consistent.
struct Nncg {
  std::vector<Vec2> g, p; // g: the impulses before the sweep, then (in step) the sweep's change
  double gg_previous = 0.0;
  bool started = false;

  void remember(std::span<const ConstraintRow> rows) {
    g.resize(rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) g[k] = {rows[k].impulse_n, rows[k].impulse_t};
  }

  void step(std::span<ConstraintRow> rows, BodyVelocity* vel, const InverseMass* im) {
    const std::size_t n = rows.size();
    double gg = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      g[k] = {rows[k].impulse_n - g[k].x, rows[k].impulse_t - g[k].y};
      gg += dot(g[k], g[k]);
    }
    const double beta = started && gg_previous > 0.0 ? gg / gg_previous : 2.0;
    gg_previous = gg;
    if (!(beta <= 1.0)) { // first step, or restart: no momentum this time
      p = g;
      started = true;
      return;
    }
    for (std::size_t k = 0; k < n; ++k) {
      ConstraintRow& row = rows[k];
      const double dn = beta * p[k].x, dt = beta * p[k].y;
      apply_delta(row, dn, dt, vel, im);
      row.impulse_n += dn;
      row.impulse_t += dt;
      p[k] = {dn + g[k].x, dt + g[k].y};
    }
  }
};

bool converged_by(const NlgsOptions& options, NlgsReport& report, const SweepNorms& norms,
                  std::span<const ConstraintRow> rows, std::span<const BodyVelocity> v) {
  const std::size_t n = rows.size();
  if (norms.sum_wr2 > 0.0) {
    report.quad = std::sqrt(norms.sum_du2 / norms.sum_wr2);
    report.maxm = std::sqrt(norms.max_du2 / (norms.sum_wr2 / static_cast<double>(n)));
  } else {
    // No reaction anywhere: converged iff nothing moved.
    report.quad = report.maxm = norms.sum_du2 > 0.0 ? 1.0 : 0.0;
  }
  if (options.record_history) report.quad_history.push_back(report.quad);
  if (options.norm == ConvergenceNorm::residual) {
    report.residual = contact_residual(rows, v).relative;
    return report.residual < options.tolerance;
  }
  const bool quad_ok = report.quad < options.tolerance;
  const bool maxm_ok = report.maxm < options.tolerance;
  return options.norm == ConvergenceNorm::quad   ? quad_ok
         : options.norm == ConvergenceNorm::maxm ? maxm_ok
                                                 : quad_ok && maxm_ok;
}

bool is_check(const NlgsOptions& o, int iter) {
  // The first sweep has no previous velocity to compare with: checks start at sweep 2.
  return iter >= 2 && (iter % o.check_every == 0 || iter == o.max_iterations);
}

// Partitioned order: the mobile bodies are cut into `partitions` contiguous index ranges with
// about as many rows each; a row whose mobile bodies lie in one range belongs to that part,
// any other row to the boundary. A sweep solves the parts (at the same time, one per thread),
// then the boundary rows serially. The parts share no mobile body, so the result does not
// depend on the thread count; it is its own Gauss–Seidel order (parts, then boundary).
// One barrier per sweep, where a multi-colour order would need one per colour.
struct Partition {
  std::vector<std::vector<std::uint32_t>> part; // row indices, in row order
  std::vector<std::uint32_t> boundary;
};

void partition_rows(std::span<const ConstraintRow> rows, std::span<const InverseMass> inv,
                    std::size_t body_count, int parts, Partition& out) {
  auto mobile = [&](std::uint32_t b) { return inv[b].mass != 0.0 || inv[b].inertia != 0.0; };
  // Rows per body (at their lower mobile body), then cut the body range by cumulative count.
  std::vector<std::size_t> load(body_count + 1, 0);
  for (const ConstraintRow& r : rows) {
    const std::uint32_t key = mobile(r.body_a) && mobile(r.body_b) ? std::min(r.body_a, r.body_b)
                              : mobile(r.body_a)                   ? r.body_a
                                                                   : r.body_b;
    ++load[key];
  }
  std::vector<int> part_of(body_count, 0);
  const double per_part = static_cast<double>(rows.size()) / parts;
  std::size_t seen = 0;
  for (std::size_t b = 0; b < body_count; ++b) {
    part_of[b] = std::min(parts - 1, static_cast<int>(static_cast<double>(seen) / per_part));
    seen += load[b];
  }
  out.part.assign(static_cast<std::size_t>(parts), {});
  out.boundary.clear();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ConstraintRow& r = rows[k];
    const int pa = mobile(r.body_a) ? part_of[r.body_a] : -1;
    const int pb = mobile(r.body_b) ? part_of[r.body_b] : -1;
    const int p = pa < 0 ? pb : (pb < 0 || pb == pa ? pa : -2);
    if (p >= 0) {
      out.part[static_cast<std::size_t>(p)].push_back(static_cast<std::uint32_t>(k));
    } else {
      out.boundary.push_back(static_cast<std::uint32_t>(k));
    }
  }
}

template <bool Record, bool Check>
SweepNorms sweep_list(ConstraintRow* rows, const std::vector<std::uint32_t>& list,
                      BodyVelocity* vel, const InverseMass* im, double omega, Vec2* last_u) {
  SweepNorms norms;
  for (const std::uint32_t i : list)
    visit<Record, Check>(rows[i], i, vel, im, omega, last_u, norms);
  return norms;
}

SweepNorms sweep_list(bool record, bool check, ConstraintRow* rows,
                      const std::vector<std::uint32_t>& list, BodyVelocity* vel,
                      const InverseMass* im, double omega, Vec2* last_u) {
  if (check && record) return sweep_list<true, true>(rows, list, vel, im, omega, last_u);
  if (check) return sweep_list<false, true>(rows, list, vel, im, omega, last_u);
  if (record) return sweep_list<true, false>(rows, list, vel, im, omega, last_u);
  return sweep_list<false, false>(rows, list, vel, im, omega, last_u);
}

void solve_partitioned(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
                       std::span<const InverseMass> inv, const NlgsOptions& options,
                       NlgsReport& report) {
  thread_local Partition partition;
  partition_rows(rows, inv, v.size(), options.partitions, partition);
  thread_local std::vector<Vec2> last_u;
  last_u.assign(rows.size(), Vec2{});
  thread_local std::vector<SweepNorms> part_norms;
  part_norms.assign(partition.part.size(), SweepNorms{});
  ConstraintRow* row_data = rows.data();
  BodyVelocity* vel = v.data();
  const InverseMass* im = inv.data();
  Vec2* last = last_u.data();
  const double omega = options.relaxation;
  const std::span<const ConstraintRow> all_rows = rows;
  const std::span<const BodyVelocity> all_v = v;
  const int parts = options.partitions;
  Partition& pt = partition;
  std::vector<SweepNorms>& pn = part_norms;
  bool stop = false;
  int done = 0;
#if defined(_OPENMP)
#pragma omp parallel num_threads(std::min(options.threads, parts)) default(none) shared(           \
    row_data, vel, im, last, omega, options, report, stop, done, all_rows, all_v, parts, pt, pn)
#endif
  for (int iter = 1; iter <= options.max_iterations; ++iter) {
    const bool check = is_check(options, iter);
    const bool record = is_check(options, iter + 1);
    // 1. The parts, one per thread (they share no mobile body).
#if defined(_OPENMP)
#pragma omp for schedule(static, 1)
#endif
    for (int p = 0; p < parts; ++p) {
      pn[static_cast<std::size_t>(p)] = sweep_list(
          record, check, row_data, pt.part[static_cast<std::size_t>(p)], vel, im, omega, last);
    }
    // 2. The boundary rows, then the convergence test, on one thread; norms summed in part
    // order so the decision does not depend on the thread count.
#if defined(_OPENMP)
#pragma omp single
#endif
    {
      const SweepNorms b = sweep_list(record, check, row_data, pt.boundary, vel, im, omega, last);
      done = iter;
      if (check) {
        SweepNorms total;
        for (const SweepNorms& x : pn) {
          total.sum_du2 += x.sum_du2;
          total.sum_wr2 += x.sum_wr2;
          total.max_du2 = std::max(total.max_du2, x.max_du2);
        }
        total.sum_du2 += b.sum_du2;
        total.sum_wr2 += b.sum_wr2;
        total.max_du2 = std::max(total.max_du2, b.max_du2);
        stop = converged_by(options, report, total, all_rows, all_v);
      }
    }
    if (stop) break;
  }
  report.iterations = done;
  report.converged = stop;
  report.row_visits = static_cast<std::uint64_t>(done) * rows.size(); // every row every sweep
}

} // namespace

NlgsReport solve_nlgs(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
                      std::span<const InverseMass> inv, const NlgsOptions& options) {
  validate(options);
  NlgsReport report;
  const std::size_t n = rows.size();
  if (n == 0) {
    report.converged = true;
    return report;
  }
  if (options.order == RowOrder::partitioned) {
    solve_partitioned(rows, v, inv, options, report);
    return report;
  }
  thread_local std::vector<Vec2> last_u; // local velocity when the row was last left
  thread_local std::vector<std::uint32_t> order;
  last_u.assign(n, Vec2{});
  const bool shuffled = options.order == RowOrder::shuffled;
  if (shuffled) {
    order.resize(n);
    std::iota(order.begin(), order.end(), 0u);
  }
  std::uint64_t seed = options.shuffle_seed;
  const bool nncg = options.acceleration == Acceleration::nncg;
  thread_local std::vector<std::uint8_t> open_flags; // skip_open_rows: open_row() of each row
  std::uint8_t* open = nullptr;
  if (options.skip_open_rows) {
    open_flags.resize(n);
    for (std::size_t k = 0; k < n; ++k) open_flags[k] = open_row(rows[k]) ? 1 : 0;
    open = open_flags.data();
  }
  thread_local Nncg accelerator; // its vectors keep their capacity from solve to solve
  accelerator.started = false;
  accelerator.gg_previous = 0.0;

  for (int iter = 1; iter <= options.max_iterations; ++iter) {
    if (shuffled) {
      for (std::size_t i = n - 1; i > 0; --i) {
        const std::size_t j = splitmix(seed) % (i + 1);
        std::swap(order[i], order[j]);
      }
    }
    const bool check = is_check(options, iter);
    const bool record = is_check(options, iter + 1);
    const std::uint32_t* ord = shuffled ? order.data() : nullptr;
    const bool backward = options.order == RowOrder::symmetric && iter % 2 == 0;
    const bool skip = options.skip_open_rows && !check && !record;
    if (nncg) accelerator.remember(rows);
    SweepNorms norms;
    if (check && record) {
      norms = sweep<true, true>(rows.data(), ord, n, v.data(), inv.data(), options.relaxation,
                                last_u.data(), backward, open, skip);
    } else if (check) {
      norms = sweep<false, true>(rows.data(), ord, n, v.data(), inv.data(), options.relaxation,
                                 last_u.data(), backward, open, skip);
    } else if (record) {
      norms = sweep<true, false>(rows.data(), ord, n, v.data(), inv.data(), options.relaxation,
                                 last_u.data(), backward, open, skip);
    } else {
      norms = sweep<false, false>(rows.data(), ord, n, v.data(), inv.data(), options.relaxation,
                                  last_u.data(), backward, open, skip);
    }
    report.iterations = iter;
    report.row_visits += norms.visits;
    if (check && converged_by(options, report, norms, rows, v)) {
      report.converged = true;
      break;
    }
    // After the check, so that a converged answer is a projected sweep's, inside the cones.
    if (nncg && iter < options.max_iterations) accelerator.step(rows, v.data(), inv.data());
  }
  return report;
}

} // namespace fracture::solver
