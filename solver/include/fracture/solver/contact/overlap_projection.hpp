// The position-level overlap projection: after a step's positions q+ are integrated, bodies
// whose contacts still overlap are moved apart, velocities untouched.
//
// The velocity-level Signorini law (constraint_row.hpp) stops an overlapping contact from
// closing further but never opens it, and a step whose contact solve stops at its sweep cap
// leaves contacts closing: in a brittle cascade the overlaps grow step by step to a large
// fraction of a particle (docs/ensembles.md, "Invariants"). The velocity bias of
// WorldOptions::overlap_correction opens them by giving the bodies a separating velocity, which
// is kinetic energy the load never supplied. This projection moves positions instead, as the
// split impulse / pseudo-velocity methods of rigid-body engines do, so it makes no kinetic
// energy at all: it is the least mass-weighted displacement dq = M^-1 H p, p >= 0 on the
// contact rows, that leaves every contact's linearised end-of-step gap
//   g_k+ = gap_k(q_m) + h theta u_n,k(v+)
// at most `slop` deep (a fraction of the excess per step, `fraction` < 1), with the glued
// interface rows held (H^T dq = 0 on them: the projection does not open an interface). It is the
// same Signorini problem as the step's with the pseudo-velocity dq / h in place of v, no friction
// and no free motion, solved by projected Gauss–Seidel on the rows that can take part.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "fracture/solver/contact/constraint_row.hpp"
#include "fracture/solver/contact/contact_problem.hpp"

namespace fracture::solver {

struct OverlapProjectionSettings {
  double fraction = 1.0;   ///< of the overlap beyond the slop removed, in (0, 1]
  double slop = 1e-5;      ///< overlap left alone, m
  double dt = 5e-4;        ///< h, s
  double theta = 0.5;      ///< Moreau–Jean theta
  double tolerance = 1e-8; ///< a sweep whose largest row correction is below this stops, m
  int max_sweeps = 200;    ///< projected Gauss–Seidel sweeps at most
};

struct OverlapProjectionReport {
  bool ran = false;          ///< some contact was deeper than the slop at the step's end
  int sweeps = 0;            ///< sweeps done (0: nothing to project)
  bool converged = true;     ///< the last sweep's largest correction was below the tolerance
  std::size_t rows = 0;      ///< rows that took part
  double deepest_before = 0; ///< deepest linearised end-of-step overlap before, m (>= 0)
  double deepest_after = 0;  ///< the same after the projection, m (>= 0)
  double largest_move = 0;   ///< largest body displacement |dx| of the projection, m
};

/// Work arrays kept between steps so that a step allocates nothing.
struct OverlapProjectionScratch {
  std::vector<std::size_t> rows;   ///< the rows that take part
  std::vector<double> bound;       ///< per taking-part contact row: H^T dq >= bound, m
  std::vector<Vec2> impulse;       ///< per taking-part row: the pseudo-impulse, kg m
  std::vector<BodyVelocity> moved; ///< per body: dq (dx, dy m; dangle rad)
};

/// Projects the end-of-step overlaps of `rows` (their sites give the gaps at q_m, `velocity` is
/// v+) into `scratch.moved`, one entry per body (zero where nothing moves). Immobile bodies (zero
/// inverse mass and inertia) never move. The caller adds `scratch.moved` to the bodies' q+.
OverlapProjectionReport
project_overlaps(std::span<const ConstraintRow> rows, std::span<const RowSite> sites,
                 std::span<const BodyVelocity> velocity, std::span<const InverseMass> inv_mass,
                 const OverlapProjectionSettings& settings, OverlapProjectionScratch& scratch);

} // namespace fracture::solver
