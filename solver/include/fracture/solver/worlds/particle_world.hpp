// Particle-level non-smooth contact dynamics (Moreau–Jean / NSCD, Jean 1999; as in LMGC90).
//
// Every particle is a rigid convex polygon body q = (x, y, phi), v = (vx, vy, w). One step of
// size h with the theta-method (theta in [0.5, 1], default 0.5):
//   M (v+ - v-) = h F + sum_k H_k r_k                           (impulse-momentum, F constant)
//   q+ = q- + h ((1 - theta) v- + theta v+)
// Contacts are detected on the predicted configuration q_m = q- + h (1 - theta) v-, where the
// gap g_m of each point is measured; each contact point then obeys the velocity Signorini law
// on u_n + max(g_m, 0)/(h theta) with Coulomb friction, each intact glued interface the
// bilateral law u + delta_m/(h theta) + C r = 0 (contact_solver.hpp writes both out).
// theta = 0.5 integrates free flight under constant forces exactly; theta > 0.5 dissipates;
// theta < 0.5 creates energy (in free fall by m |g| h^2 (1/2 - theta) per step) and is refused
// unless WorldOptions::allow_unstable_theta is set (used only by the test that shows it).
//
// step() is the one step skeleton of both worlds (the numbered stages of step_profile.hpp, each
// timed into Profile: solver/src/worlds/step_skeleton.hpp) with the particle world's hooks;
// stages 2-6 and 11 are ContactProblem's and the contact solver's, with every particle its own
// body.
// Hot data (velocities, inverse masses) live in flat arrays indexed by body; rows refer to
// bodies by index. The solver never sees a scene or mesh: pipeline/ builds it body by body.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fracture/solver/bodies/body.hpp"
#include "fracture/solver/bodies/broad_phase.hpp"
#include "fracture/solver/bodies/manifold.hpp"
#include "fracture/solver/contact/contact_problem.hpp"
#include "fracture/solver/contact/contact_solver.hpp"
#include "fracture/solver/contact/local_problem.hpp"
#include "fracture/solver/contact/newton_contact.hpp"
#include "fracture/solver/contact/overlap_projection.hpp"
#include "fracture/solver/law/interface.hpp"
#include "fracture/solver/law/interface_law.hpp"
#include "fracture/solver/state_archive.hpp"
#include "fracture/solver/worlds/step_core.hpp"
#include "fracture/solver/worlds/step_profile.hpp"
#include "fracture/solver/worlds/world_options.hpp"

namespace fracture::solver {

struct StepReport {
  std::int64_t step = 0;              ///< index of the step just done (0-based)
  NlgsReport solve;                   ///< iterations, Quad, Maxm, converged
  ContactSolveReport contact;         ///< which solver, fallback, natural-map residual
  std::size_t contact_points = 0;     ///< contact rows in the problem
  std::size_t interface_rows = 0;     ///< intact interfaces in the problem
  std::size_t broken_this_step = 0;   ///< interfaces that fractured at the end of the step
  OverlapProjectionReport projection; ///< stage 7's (of the last pass)
  int substeps = 1;                   ///< steps of dt / substeps it was done as (step(k))
  int redetections = 0;               ///< solves after a redetection found new points
  Profile profile;
};

class World {
public:
  /// Throws std::invalid_argument for dt <= 0, theta outside [0.5, 1] (unless
  /// allow_unstable_theta and theta in (0, 1]), thickness <= 0, friction < 0, NaN anywhere.
  explicit World(const WorldOptions& options);

  /// Adds a body; returns its index. Throws std::invalid_argument (message names the body) for
  /// a non-convex or degenerate polygon, density <= 0 on a dynamic body, non-finite values.
  std::uint32_t add_body(const BodyDef& def);
  /// Glues two bodies (not both immobile); throws std::invalid_argument for bad parameters.
  std::uint32_t add_interface(const InterfaceDef& def);

  /// Velocity of an imposed_velocity body from now on.
  void set_imposed_velocity(std::uint32_t body, Vec2 velocity, double angular_velocity);
  /// Force (N) and torque (N m) added to a dynamic body's weight from now on.
  void set_applied_force(std::uint32_t body, Vec2 force, double torque);

  /// One Moreau–Jean step. Throws std::runtime_error naming the step and body if the new
  /// state is not finite.
  StepReport step();
  /// The same step done as `substeps` steps of dt / substeps (each exactly a step of a world
  /// whose dt is that), the clock ending at t + dt. For steps where one of dt is not converged
  /// (a brittle cascade): the caller decides when (docs/ensembles.md). Throws
  /// std::invalid_argument for substeps outside [1, 64].
  StepReport step(int substeps);

  /// Event jump (event_jump.hpp): advances the simulated time by `duration` s (> 0) with every
  /// body held where it is and every intact interface's force held at its last step's value.
  /// Damage follows the exact solution of Eq. (4); interfaces that reach fracture within the
  /// jump break at its end (broken_at_time: their own instant; broken_at_step: the last step).
  /// The caller has established that the sample is at rest (QuietDetector). Returns how many
  /// interfaces broke. Throws std::invalid_argument for a duration that is not positive.
  std::size_t advance_at_rest(double duration);
  /// Seconds until the first intact interface would break at the last step's forces
  /// (+infinity if none would).
  double next_fracture_in() const;
  /// The local problem U = W r + q of the last step's contact rows (local_problem.hpp), with
  /// the step's warm start as the guess and its answer: what an FCLib export writes.
  LocalProblem last_local_problem() const;

  // --- state ------------------------------------------------------------------------------
  std::size_t body_count() const { return position_.size(); }
  double time() const { return core_.time; }
  std::int64_t steps_done() const { return core_.step; }
  Vec2 position(std::uint32_t b) const { return position_[b]; }
  double angle(std::uint32_t b) const { return angle_[b]; }
  Vec2 velocity(std::uint32_t b) const { return {core_.velocity[b].vx, core_.velocity[b].vy}; }
  double angular_velocity(std::uint32_t b) const { return core_.velocity[b].w; }
  double mass(std::uint32_t b) const { return mass_[b]; }
  double inertia(std::uint32_t b) const { return inertia_[b]; }
  BodyKind kind(std::uint32_t b) const { return kind_[b]; }
  const Polygon& polygon(std::uint32_t b) const { return polygon_[b]; }
  Transform transform(std::uint32_t b) const;
  const WorldOptions& options() const { return options_; }

  std::span<const GluedInterface> interfaces() const { return core_.interfaces; }
  /// Rows of the last step: intact interfaces first, then contact points.
  std::span<const ConstraintRow> rows() const { return core_.problem.rows(); }
  std::size_t interface_row_count() const { return core_.problem.interface_rows(); }
  /// Contact points of the last step (the rows after the interface rows), with their gaps.
  std::vector<ContactPoint> contacts() const;
  /// Sum of the forces (N) that the last step's rows applied to a body (impulses / h).
  Vec2 constraint_force_on(std::uint32_t body) const;

  /// Rigidity violation of the intact interfaces after the last step: the constraint residual
  /// |U + C r| (m/s), whose limit is 0 as NLGS converges. rms and max over interface rows.
  struct InterfaceResidual {
    double rms = 0.0; ///< m/s
    double max = 0.0; ///< m/s
  };
  InterfaceResidual interface_residual() const;

  double kinetic_energy() const;   ///< joules (per thickness e as given)
  double potential_energy() const; ///< -sum m g.x, joules
  /// FNV-1a hash of the whole state the next step depends on (bit patterns): positions, angles,
  /// velocities, every interface's damage, intact flag and last impulse, and the contact warm
  /// start. The determinism check, and what --resume compares.
  std::uint64_t state_hash() const;
  const Profile& total_profile() const { return core_.total_profile; }

  /// The state step() reads that the definitions do not fix (poses, velocities, applied loads,
  /// damage, the contact warm start, the newton backoff, the clock and the stage profile), as
  /// bytes, and back into a world built with the same bodies, interfaces and options: the
  /// restored world steps on bit for bit (FragmentWorld::save_state). restore_state throws
  /// StateError naming what differs, and leaves the world unusable then. Until the next step,
  /// contacts() is empty.
  void save_state(StateWriter& out) const;
  void restore_state(StateReader& in);
  /// The section that opens the saved state; its number is the format (2: with the
  /// selection's dual multipliers; a state of format 1 has none and is refused).
  static constexpr std::string_view kStateTag = "world 2";

private:
  struct StepHooks; // what step() does where the worlds differ (particle_world.cpp)
  void free_velocity_stage();
  void integrate_stage();
  std::int64_t interface_of(std::uint32_t a, std::uint32_t b) const;

  WorldOptions options_;
  /// The bodies' velocities and inverse masses (every particle is a body of the contact
  /// problem), the interfaces, the contact problem and the clock: what the step skeleton reads
  /// and writes (step_core.hpp).
  detail::StepCore core_;
  // per body, cold
  std::vector<Vec2> position_;
  std::vector<double> angle_;
  std::vector<Polygon> polygon_;
  std::vector<BodyKind> kind_;
  std::vector<double> mass_, inertia_;
  std::vector<Vec2> applied_force_;
  std::vector<double> applied_torque_;
  std::vector<BodyVelocity> imposed_;
  std::vector<std::uint32_t> intact_; ///< intact interfaces of this step, ascending
  std::vector<Transform> predicted_;
  std::vector<BodyVelocity> v_begin_;
};

} // namespace fracture::solver
