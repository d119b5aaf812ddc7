// The options of one Moreau–Jean step, and the contact solver of its stage 6: what both worlds
// (particle_world.hpp, fragment_world.hpp) are built with and read, so that neither includes the
// other. FragmentWorldOptions wraps these with its own fragment-level choices.
//
// The contact stages (contact_problem.hpp) see only the part of the options they read
// (ContactSettings, from contact_settings()): the contact problem knows no world.
#pragma once

#include <algorithm>
#include <string>
#include <string_view>

#include "fracture/solver/bodies/broad_phase.hpp"
#include "fracture/solver/contact/contact_problem.hpp"
#include "fracture/solver/contact/contact_solver.hpp"
#include "fracture/solver/contact/newton_contact.hpp"
#include "fracture/solver/law/interface_law.hpp"
#include "fracture/solver/vec2.hpp"

namespace fracture::solver {

/// The contact solver of stage 6 (step_profile.hpp).
enum class ContactSolverKind {
  nlgs,   ///< nonlinear Gauss–Seidel (contact_solver.hpp), the default
  newton, ///< proximal semismooth Newton with least-energy impulses (newton_contact.hpp);
          ///< falls back to NLGS, saying so in the step report, when it does not converge
};

/// "nlgs" | "newton"; throws std::invalid_argument otherwise.
ContactSolverKind parse_contact_solver(std::string_view name);

/// Where an open contact gap g_m (measured at the predicted configuration q_m = q- + h (1 -
/// theta) v-) may close, through the bias of its velocity law u_n+ + g_m / T >= 0 (docs/solver.md,
/// "Inelastic shock law"):
enum class GapClosure {
  /// T = h theta: at the end of the step, q+ = q_m + h theta v+. The velocity left at impact,
  /// -g_m / (h theta), is carried into the next prediction, which then overlaps by
  /// g_m (1 - theta) / theta (g_m itself at theta = 1/2) and keeps it.
  end_of_step,
  /// T = h: at the next step's predicted configuration, q+ + h (1 - theta) v+; the end of the
  /// step keeps g_m (1 - theta) open and the next prediction lands on the surface, not in it.
  next_prediction,
};

/// "end_of_step" | "next_prediction"; throws std::invalid_argument otherwise.
GapClosure parse_gap_closure(std::string_view name);

/// The newton solver's backoff across solves (WorldOptions::newton_backoff_steps), part of a
/// world's state: failed attempts in a row, and solves still to skip.
struct NewtonBackoff {
  int failures_in_a_row = 0;
  int skip_left = 0;

  /// Whether the coming solve goes straight to NLGS (and counts it as skipped).
  bool skip_this_solve() {
    if (skip_left == 0) return false;
    --skip_left;
    return true;
  }
  /// After an attempt: a failure schedules 1, 2, 4, ... skipped solves for the 1st, 2nd, 3rd,
  /// ... failure in a row, at most `cap`; a converged attempt resets the count.
  void record(bool failed, int cap) {
    if (!failed) {
      failures_in_a_row = 0;
      return;
    }
    failures_in_a_row = std::min(failures_in_a_row + 1, 31);
    skip_left = std::min(1 << (failures_in_a_row - 1), cap);
  }
};

/// What stage 6 did, whichever solver ran (StepReport, FragmentStepReport).
struct ContactSolveReport {
  ContactSolverKind solver = ContactSolverKind::nlgs; ///< the one asked for
  bool fell_back = false; ///< newton asked, did not converge: the answer is NLGS's
  std::string failure;    ///< why Newton failed (empty otherwise)
  int newton_iterations = 0;
  int factorizations = 0; ///< sparse factorisations (newton)
  bool selected = false;  ///< newton: the least-energy impulses were selected (unique answer)
  /// newton asked, not tried: the backoff after failed attempts sent this solve straight to
  /// NLGS (WorldOptions::newton_backoff_steps); the answer is NLGS's, as after a fallback.
  bool newton_skipped = false;
  /// Wall-clock seconds of a failed Newton attempt (before its NLGS fallback); 0 otherwise.
  double failed_attempt_seconds = 0.0;
  /// Natural-map residual (De Saxcé) of the returned impulses, relative (contact_residual.hpp),
  /// computed from the rows and velocities alone, for either solver. Dimensionless.
  double residual = 0.0;
};

struct WorldOptions {
  Vec2 gravity{0.0, -9.81};          ///< m/s^2
  double dt = 5e-4;                  ///< time step h, seconds, > 0
  double theta = 0.5;                ///< Moreau–Jean theta, [0.5, 1]
  bool allow_unstable_theta = false; ///< accept theta in (0, 0.5) (energy grows; tests only)
  double thickness = 1.0;            ///< out-of-plane thickness e, metres (masses, interface areas)
  double friction = 0.5;             ///< Coulomb mu of ordinary contacts, dimensionless, >= 0
  /// Contact points are kept while their gap is below this, metres, or below the relative
  /// displacement of the pair's two particles over the step where that is larger (h x their
  /// velocities at the start of the stage, rotation included in the fragment world): a pair
  /// closing faster than anticipation_distance / h is in the problem before it overlaps (with
  /// the fixed distance alone the paper scene's collapse left overlaps of 1.1 mm, 0.48 mm with
  /// the motion's reach; docs/solver.md, "Anticipation rule").
  double anticipation_distance = 5e-4;
  double reference_face_tolerance = 1e-7; ///< narrow phase tie-break, metres (manifold.hpp)
  bool warm_start = true;                 ///< start NLGS from the previous step's impulses
  /// Fraction beta of a rigid interface's jump at the predicted configuration that the step
  /// closes (bias = beta delta_m / (h theta)), in [0, 1]. 1 closes it fully each step when
  /// NLGS converges; 0 is the pure velocity-level constraint, whose drift is never recovered.
  /// See docs/solver.md for the stability of each with a small iteration cap. Compliant
  /// interfaces (c > 0) always use the full jump: it is their elastic opening, not drift.
  double interface_drift_correction = 0.2;
  /// Fraction of a contact overlap deeper than `overlap_slop` that a step removes, in [0, 1]
  /// (bias = fraction (gap + slop) / (h theta) < 0: the contact must separate that fast).
  /// 0 is the inelastic velocity-level law: an overlap left by an unconverged NLGS is never
  /// recovered, and under a long held load it accumulates (docs/oedometer.md measures it).
  double overlap_correction = 0.0;
  double overlap_slop = 1e-5;                       ///< overlap left alone, metres, >= 0
  GapClosure gap_closure = GapClosure::end_of_step; ///< where an open gap may close (above)
  /// Fraction of a contact overlap deeper than `overlap_slop` at the end of a step that the
  /// step's position projection removes, in [0, 1] (overlap_projection.hpp): bodies are moved
  /// apart, their velocities are not touched. 0: no projection.
  double overlap_projection = 0.0;
  /// Detections a step may add after its solve, >= 0 (0: off). When a particle's solved motion
  /// over the step, h x its velocity after the solve, differs from the motion stage 2 swept its
  /// box by (h x its velocity before) by more than a tenth of anticipation_distance, stages 2-6
  /// run again from the free velocity with the longer of the two motions as the particle's
  /// reach: a body set in motion within the step (a thin particle squeezed out between two
  /// others) is then in the problem before it overlaps. Steps where nothing moves that much
  /// are unchanged to the bit (docs/solver.md, "Anticipation rule").
  int redetections = 0;
  NlgsOptions nlgs; ///< iteration cap, tolerance, norm, order, relaxation
  ContactSolverKind contact_solver = ContactSolverKind::nlgs; ///< stage 6's solver
  /// Settings of the newton solver; its `fallback` is replaced by `nlgs` at every solve.
  NewtonContactOptions newton;
  /// Backoff of the newton solver, steps, >= 0 (0 = off: Newton is tried on every solve).
  /// After k failed attempts in a row the next min(2^(k-1), newton_backoff_steps) solves go
  /// straight to NLGS (reported as ContactSolveReport::newton_skipped); a converged attempt
  /// resets k. Where Newton fails on most steps (after a collapse) each failed attempt costs
  /// several NLGS solves (docs/newton.md, "The backoff"). 64 by default: without it newton
  /// cost 2.1 times NLGS per step after the paper sample's collapse (0 of 1000 attempts
  /// converged), with it the same as NLGS; on a 20 s run of that sample 8.8 times less wall
  /// time. What it costs: a skipped step takes NLGS's (order-dependent) impulses.
  int newton_backoff_steps = 64;
  law::DamageUpdate damage_update = law::DamageUpdate::exact; ///< scheme for d over a step
  BroadPhaseOptions broad_phase;                              ///< tree scaling (broad_phase.hpp)
};

/// Throws std::invalid_argument describing the first invalid option.
void validate(const WorldOptions& options);

/// The fields of `options` that the contact stages read (contact_problem.hpp).
ContactSettings contact_settings(const WorldOptions& options);

} // namespace fracture::solver
