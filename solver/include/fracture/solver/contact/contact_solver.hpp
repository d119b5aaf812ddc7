// The nonlinear Gauss–Seidel (NLGS) solver of one step's contact problem (constraint_row.hpp
// writes the problem and its laws out).
//
// NLGS: rows are visited in a fixed or shuffled order; each is solved exactly for its own
// impulse with the others frozen (2x2 local problem, closed form: no contact / stick / slide),
// optionally relaxed r <- omega r_new + (1 - omega) r_old, and its impulse change applied to the
// two bodies at once (Gauss–Seidel). Warm start: rows start from the previous step's impulses
// (the caller applies them with apply_impulses before iterating).
// Convergence, after the LMGC90 norms on the change of the local velocities over one sweep:
// du_k = u_k on arrival at row k minus u_k when row k was left in the previous sweep (it
// satisfied its law then; du_k is what the other rows have changed since);
//   Quad = sqrt( sum_k |du_k|^2 / sum_k |W_kk r_k|^2 ),
//   Maxm = max_k |du_k| / sqrt( sum_k |W_kk r_k|^2 / n ),
// i.e. relative to the velocity the reactions themselves produce, so a pile at rest (where u
// is ~0 but W r ~ g h) has a meaningful scale. Checked every `check_every` iterations.
// Alternatives set aside: projected Jacobi (parallel but needs relaxation ~0.5 and roughly
// twice the sweeps), and a soft-step/PGS with Baumgarte (not the Moreau–Jean law).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "fracture/solver/contact/constraint_row.hpp"
#include "fracture/solver/vec2.hpp"

namespace fracture::solver {

/// Exact solution of one 2x2 Signorini–Coulomb problem U = U0 + W r (U0 includes the bias).
/// Returns (r_n, r_t). Shared with the fragment-level solver.
Vec2 solve_signorini_coulomb(const ConstraintRow& row, double u0_n, double u0_t);
/// Solution of one bilateral row U0 + (W + C) r = 0. Returns (r_n, r_t).
Vec2 solve_bilateral(const ConstraintRow& row, double u0_n, double u0_t);

/// quad, maxm: LMGC90's norms on the drift of each row's local velocity over a sweep (above);
/// both: Quad and Maxm below tolerance; residual: the natural-map residual of the iterate
/// (contact_residual().relative, contact_residual.hpp), computed after each checked sweep at
/// the cost of about one more sweep. Quad measures how much a sweep still changes the local
/// velocities, the residual whether the law holds. They track each other (64-box stack: Quad
/// about 1.15 x the residual at every tolerance from 1e-4 to 1e-8), so residual is no speed-up:
/// it makes the stopping figure the one reported (series.csv `contact_residual`).
enum class ConvergenceNorm { quad, maxm, both, residual };
/// fixed: row order as given; symmetric: forward, then backward, alternately; shuffled: a new
/// permutation every sweep; partitioned: the mobile
/// bodies are cut into `partitions` index ranges, the rows inside each range are swept (the
/// ranges at the same time, on up to `threads` OpenMP threads), then the rows that join two
/// ranges. Each order is its own Gauss–Seidel method; each is deterministic, and partitioned
/// gives the same bits whatever the thread count.
enum class RowOrder { fixed, symmetric, shuffled, partitioned };

/// none: plain (projected) Gauss–Seidel sweeps. nncg: the nonsmooth nonlinear conjugate
/// gradient of Silcowitz, Niebe and Erleben (2010): each sweep's change of the impulses g_k is
/// taken as a descent direction and the search direction p_k = beta_k p_(k-1) + g_k, beta_k =
/// |g_k|^2 / |g_(k-1)|^2, is added to the impulses after the sweep (restarted, p_k = g_k,
/// when beta_k > 1); the next sweep projects what leaves the cones. About 1.3 sweeps of work per
/// sweep. Not with the partitioned order.
enum class Acceleration { none, nncg };

/// "none" | "nncg" (the spelling of scene keys and command options); parse throws
/// std::invalid_argument naming the two for anything else.
Acceleration parse_acceleration(std::string_view name);
std::string_view to_string(Acceleration acceleration);

struct NlgsOptions {
  int max_iterations = 500;                     ///< iteration cap (sweeps), >= 1
  double tolerance = 1e-4;                      ///< on the chosen norm, dimensionless
  ConvergenceNorm norm = ConvergenceNorm::quad; ///< both: Quad and Maxm below tolerance
  int check_every = 1;                          ///< test convergence every N sweeps, >= 1
  double relaxation = 1.0;          ///< omega in (0, 2), dimensionless; 1 = plain Gauss–Seidel
  RowOrder order = RowOrder::fixed; ///< shuffled: a new permutation every sweep
  Acceleration acceleration = Acceleration::none; ///< nncg: see Acceleration
  /// Skip, on the sweeps that do not measure convergence (neither a check sweep nor the one
  /// before it), the contact rows whose impulse is zero (open at their last visit). Checked
  /// sweeps visit every row, so a row that closes meanwhile is caught there and the answer is
  /// judged on all rows. Not with the partitioned order.
  bool skip_open_rows = false;
  std::uint64_t shuffle_seed = 1; ///< seed of the (portable) shuffle
  int partitions = 2;             ///< body ranges of the partitioned order, [1, 256]
  int threads = 1;                ///< OpenMP threads for the partitioned order, [1, 256]
  bool record_history = false;    ///< keep Quad after every checked sweep
};

/// What one solve did.
struct NlgsReport {
  int iterations = 0;               ///< sweeps done
  std::uint64_t row_visits = 0;     ///< row updates done: rows x sweeps less the skipped open rows
  double quad = 0.0;                ///< Quad norm at the last check
  double maxm = 0.0;                ///< Maxm norm at the last check
  double residual = 0.0;            ///< natural-map residual at the last check (norm residual)
  bool converged = false;           ///< tolerance met before the cap
  std::vector<double> quad_history; ///< Quad at each check (record_history only)
};

/// Throws std::invalid_argument for options out of range.
void validate(const NlgsOptions& options);

/// Runs NLGS sweeps on rows whose impulses are already applied to v (warm start or zero).
NlgsReport solve_nlgs(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
                      std::span<const InverseMass> inv, const NlgsOptions& options);

} // namespace fracture::solver
