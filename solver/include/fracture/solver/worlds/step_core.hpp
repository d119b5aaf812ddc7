// The part of a world that the one step skeleton (solver/src/worlds/step_skeleton.hpp) reads and
// writes, the same in World and FragmentWorld: the bodies of the contact problem (particles in
// World, fragments in FragmentWorld), the glued interfaces, the contact problem of the step with
// what it keeps from one step to the next, and the clock. Each world holds one and reads it in
// its accessors; it is not an API of its own.
#pragma once

#include <cstdint>
#include <vector>

#include "fracture/solver/bodies/broad_phase.hpp"
#include "fracture/solver/contact/constraint_row.hpp"
#include "fracture/solver/contact/contact_problem.hpp"
#include "fracture/solver/contact/newton_contact.hpp"
#include "fracture/solver/contact/overlap_projection.hpp"
#include "fracture/solver/law/interface.hpp"
#include "fracture/solver/state_archive.hpp"
#include "fracture/solver/vec2.hpp"
#include "fracture/solver/worlds/step_profile.hpp"
#include "fracture/solver/worlds/world_options.hpp"

namespace fracture::solver::detail {

struct StepCore {
  /// `dt`: the world's step, s (the length of the solves until a substep changes it).
  StepCore(const BroadPhaseOptions& options, double dt) : broad_phase(options), solve_dt(dt) {}

  // The bodies of the contact problem, hot: the contact solver's loop reads and writes them.
  std::vector<BodyVelocity> velocity;
  std::vector<InverseMass> inv_mass;
  // The interfaces, their index by body pair, and those broken so far (in the order they broke).
  std::vector<GluedInterface> interfaces;
  InterfacePairs interface_by_pair;
  std::vector<std::uint32_t> broken;
  // The step's contact problem and its work arrays.
  BroadPhase broad_phase;
  ContactProblem problem;
  std::vector<Vec2> displacement; ///< per particle, its motion over the step (stage 2), m
  /// Per particle, the second reach of a redetection (WorldOptions::redetections), m: the
  /// solved motion h v+ of a particle that outran stage 2's, else stage 2's motion.
  std::vector<Vec2> solved_motion;
  std::vector<Vec2> redetect_scratch;        ///< per particle, h v+ of the last solve, m
  std::vector<BodyVelocity> solved_velocity; ///< v+ of the solve a redetection may keep
  std::vector<std::uint64_t> redetect_keys;  ///< its points (ContactProblem::point_keys)
  std::vector<BodyVelocity> free_velocity;   ///< v_free of the step, for a redetection's solve
  OverlapProjectionScratch projection; ///< stage 7's overlap projection (overlap_projection.hpp)
  NewtonBackoff newton_backoff;        ///< stage 6's solver choice across steps
  /// The newton selection's dual multipliers of the last solve, the next one's start
  /// (NewtonContactOptions::selection_multipliers); part of the saved state, not of the hash.
  std::vector<double> selection_start;
  /// The newton solver's pattern and orderings of the last solve (NewtonPatternCache): time
  /// only, neither state nor hash.
  NewtonPatternCache newton_pattern;
  // The clock.
  double time = 0.0;     ///< simulated, s
  double solve_dt = 0.0; ///< h of the last solve (a substep's, with substeps), s
  std::int64_t step = 0; ///< steps done
  Profile total_profile; ///< seconds per stage, all steps
};

/// The core's part of a world's saved state that no other part holds (state_archive.hpp): the
/// clock (time, step, stage profile), the newton backoff and the selection's multipliers.
/// restore_clock throws StateError for values out of range.
void save_clock(StateWriter& out, const StepCore& core);
void restore_clock(StateReader& in, StepCore& core);

} // namespace fracture::solver::detail
