// A Newton-type contact solver for one Moreau–Jean step: a primal–dual active-set (semismooth
// Newton) method on the velocity form of the problem, with a proximal contact compliance that
// selects one impulse set out of the hyperstatic family and then vanishes. Same problem, same
// arguments and same in/out conventions as solve_nlgs (contact_solver.hpp): rows whose warm
// start impulses are already applied to v; on return rows hold r and v = v_free + M^-1 H r.
//
// Why. In a dense packing W = H^T M^-1 H (2 rows per contact) has rank <= 3 x bodies: the
// velocities are unique, the impulses are not (a block on two floor points can split its
// friction between them in any way). NLGS converges on the velocities but drifts along that
// family at a rate set by the row order, so it neither reaches a tight residual nor returns a
// reproducible answer.
//
// Uniqueness principle (a model choice). Every row k gets a small compliance eps d_k: its law
// is written on U_k + eps d_k (r_k - p_k) instead of U_k, with d_k = w_k d0, d0 the mean of the
// rows' local Delassus diagonals (1/kg), w_k = NewtonContactOptions::row_weights (default 1),
// eps = NewtonContactOptions::compliance (dimensionless). With p = 0 this is an elastic contact
// layer; among the rigid solutions its eps -> 0 limit is the one of least complementary energy
// sum_k |r_k|^2 / (2 w_k) (for a fixed set of sticking / sliding / open contacts, the w-least-
// norm solution of the rigid equations). That is the same principle as the forces inside a
// fragment (least complementary energy sum |F|^2 / S, the stiff limit of elastic interfaces):
// set w_k = 1 / S_k there (S_k the interface area) to get exactly it; contact points carry no
// area, so they are weighted equally. The solve has two stages:
//   1. elastic stage, p = 0: the compliant problem, whose solution does not depend on the start,
//      the row order or the body numbering (W + eps D is positive definite);
//   2. proximal stage, p = previous iterate (iterated Tikhonov / proximal point): each step
//      removes a factor ~ eps d / (lambda + eps d) of the compliance's elastic error along each
//      mode lambda of W and leaves the component along the null space of W untouched, so the
//      iterates converge to an exact rigid solution, the one selected by stage 1.
// The answer therefore depends only on the problem (rows as a set, masses, free velocities),
// up to rounding of the sparse factorisation (~ cond / eps_machine).
//
// Newton iteration. Given the current (r, v), each row is classified with the Alart–Curnier
// indicators tau = r - rho (U + eps d (r - p)), rho = 2 / (W_nn + W_tt):
//   open   (tau_n <= 0):              r = 0
//   stick  (|tau_t| <= mu tau_n):     U + eps d (r - p) = 0
//   slide s = -sign(tau_t):            U_n + eps d (r_n - p_n) = 0,  r_t = -s mu r_n
//   interface (always):               U + C r + eps d (r - p) = 0
// Each law is then linear, r_k = K_k (g_k - H_k^T v) with g_k = eps d_k p_k - b_k, and the
// momentum balance M (v - v_free) = H r gives one sparse system in the mobile velocities,
//   (M + sum_k H_k K_k H_k^T) v = M v_free + sum_k H_k K_k g_k,
// of size 3 x bodies (not 2 x contacts as W would be), non-symmetric where a contact slides,
// factorised by Eigen's SparseLU (COLAMD; the pattern, built with every row, is analysed once
// per solve; a new numeric factorisation only when the active set changes; one step of
// iterative refinement). A fixed point of the classification is an exact solution of the
// current subproblem: this is the finite active-set method of Hüeber, Stadler and Wohlmuth
// (2008), i.e. semismooth Newton on the Alart–Curnier equations, which in 2D are piecewise
// linear. Convergence is judged only by contact_residual() of the rigid problem.
// Failure and fallback. If the factorisation fails, the iterate stops being finite, the
// residual stalls (no halving within `stall_iterations`) or the cap is met above `tolerance`,
// the report says why, the rows and v are reset to the start and NLGS (fallback options) runs
// on them: the caller gets NLGS's answer and both reports, never a silent half-solved state.
// Deterministic: no threads, no hashing; Eigen's own parallelism is disabled in this file.
//
// Alternatives set aside, with their cost measured on this project's problems (see
// docs/solver.md): Newton on the Delassus form W r + q (2 unknowns per contact, W assembled,
// twice the size of the velocity form and no better conditioned); Newton without compliance
// (the Jacobian is singular as soon as a body has more than 3 independent closed directions:
// every hyperstatic packing); a fixed compliance as the answer (residual of the rigid problem
// stuck at ~eps); NLGS followed by Newton from its iterate (the limit would inherit NLGS's
// row-order-dependent null-space component); interior point / APGD / ADMM (solve the
// associated-friction relaxation, not Coulomb).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "fracture/solver/contact_solver.hpp"

namespace fracture::solver {

struct NewtonContactOptions {
  /// Target of contact_residual().relative (natural map, dimensionless), > 0.
  double tolerance = 1e-8;
  /// Cap on Newton iterations (linear solves, elastic and proximal stages together), >= 1.
  int max_iterations = 60;
  /// Target eps: proximal contact compliance relative to the mean local Delassus diagonal,
  /// dimensionless, in (0, 1). Smaller: faster proximal convergence, worse conditioned
  /// systems (cond ~ 1/eps).
  double compliance = 1e-8;
  /// eps of the first iteration, dimensionless, in [compliance, 1): a softer first model
  /// keeps the first Newton steps from jumping far from the start.
  double initial_compliance = 1e-4;
  /// Factor on eps after every full (undamped) Newton step, in (0, 1].
  double compliance_decrease = 1e-2;
  /// NLGS sweeps (with `fallback`'s order and relaxation) before the first Newton step, >= 0.
  int nlgs_presweeps = 0;
  /// Select the least-complementary-energy impulses among those compatible with the solved
  /// velocities (the uniqueness principle above); false: return the proximal iterate.
  bool select_least_energy = true;
  /// Rows whose rho |U| (impulse units) is below this fraction of the impulse scale per row
  /// count as closed / not slipping in the selection, dimensionless, in (0, 1).
  double selection_threshold = 1e-6;
  /// Selection stops when |H r - M (v* - v_free)| <= this times its right-hand side, (0, 1).
  double selection_tolerance = 1e-10;
  /// Cap on the selection's dual Newton iterations, >= 1.
  int selection_iterations = 50;
  /// Smallest step of the backtracking line search, in (0, 1].
  double min_step = 1.0 / 1024.0;
  /// Give up when the residual has not halved within this many iterations, >= 1.
  int stall_iterations = 12;
  /// Iterative refinement steps per linear solve (same factorisation), [0, 10].
  int refinement_steps = 1;
  /// w_k of each row in the selection metric (see above), dimensionless, > 0; empty = all 1.
  /// Its size must equal the number of rows when given.
  std::vector<double> row_weights;
  /// Run NLGS (with `fallback`) from the start when Newton fails; false: return the start.
  bool fall_back_to_nlgs = true;
  /// NLGS settings of the fallback (contact_solver.hpp defaults: 500 sweeps, 1e-4 on Quad).
  NlgsOptions fallback;
  /// Keep the residual after every iteration in the report.
  bool record_history = false;
};

/// What one solve did. The first fields mirror NlgsReport so a caller can keep one record.
struct NewtonContactReport {
  int iterations = 0; ///< Newton iterations done (the fallback's sweeps are in `nlgs`)
  double quad = 0.0;  ///< NLGS Quad of the fallback's last check; 0 without a fallback
  double maxm = 0.0;  ///< NLGS Maxm of the fallback's last check; 0 without a fallback
  /// The returned answer met its solver's criterion: Newton's residual <= tolerance, or, after
  /// a fallback, NLGS's own tolerance.
  bool converged = false;
  double residual = 0.0;         ///< contact_residual().relative of the returned answer
  double max_residual = 0.0;     ///< contact_residual().max_relative of the returned answer
  int factorizations = 0;        ///< numeric sparse factorisations
  int active_set_changes = 0;    ///< iterations whose classification differed from the previous
  bool fell_back = false;        ///< Newton failed; the answer is NLGS's from the same start
  std::string failure;           ///< why Newton failed (empty when it converged)
  bool selected = false;         ///< the least-energy selection succeeded (the unique answer)
  std::string selection_failure; ///< why it did not (the rigid iterate is returned then)
  int selection_iterations = 0;  ///< dual Newton iterations of the selection
  NlgsReport nlgs;               ///< the fallback's report (fell_back only)
  std::vector<double> residual_history; ///< residual after each iteration (record_history)
};

/// Throws std::invalid_argument naming the field and its value.
void validate(const NewtonContactOptions& options);

/// Solves the rows (warm start impulses already applied to v, as for solve_nlgs).
NewtonContactReport solve_newton_contact(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
                                         std::span<const InverseMass> inv,
                                         const NewtonContactOptions& options);

} // namespace fracture::solver
