// Fragment-level non-smooth contact dynamics (docs/model.md, docs/fragment-solver.md).
//
// An intact interface is rigid (paper §2), so every set of particles joined by intact
// interfaces moves as ONE rigid body: a fragment. The Moreau–Jean step of particle_world.hpp is
// solved for fragments, not particles:
//   M_f (V+ - V-) = h F_f + sum_k H_k r_k,   q_f+ = q_f- + h ((1 - theta) V- + theta V+),
// with the contact rows k between particles of DIFFERENT fragments (pairs across broken
// interfaces included) and with walls and platens. Each particle keeps its own convex polygon
// for contact detection, placed by its fragment: x_p = X_f + R(Theta_f) l_p, angle_p = Theta_f +
// alpha_p (l_p, alpha_p fixed in the fragment frame). The broad phase, narrow phase
// (collide_polygons), ConstraintRow / prepare_row / solve_nlgs and its convergence test are the
// particle-level solver's own functions; only the bodies they see are fragments. step() is
// the one step skeleton of both worlds (the stages of step_profile.hpp, solver/src/worlds/
// step_skeleton.hpp) with the fragment world's hooks, and its contact problem is the same
// ContactProblem with particles mapped to their fragments.
//
// Interface forces. Over the step each particle p of fragment f must receive from its
// interfaces the wrench that closes its own balance of momentum at the predicted configuration
// (r_p = x_p,m - X_f,m):
//   f_p = m_p (v_p+ - v_p-)/h - m_p g - f_applied,p - sum (row forces on p),
//         v_p+- = V+- + w+- x R(Theta+-) l_p   (the centripetal part of a spinning fragment)
//   m_p = I_p dw/h - tau_applied,p - sum (x_row - x_p) x (row force on p)
// These wrenches are self-balanced (their sum is the fragment's own balance). Among the
// interface force sets that produce them, FragmentForceSolver takes the one of least
// complementary energy sum |F_k|^2 / S_k, unique and independent of ordering. Its matrix is
// built in the fragment frame, factored once when the fragment is formed and reused until it
// splits. The forces then go through the shared damage update (update_interface_damage);
// interfaces that reach g_f >= 0 break, and a fragment with a broken interface splits into its
// new connected components, which inherit its rigid velocity field V + w x (X_new - X_f).
//
// Several fractures in one step (FracturePolicy):
//   defer   (default) all interfaces that reach g_f >= 0 with this step's forces break together
//           at the end of the step, exactly as the particle-level World does; load they shed is
//           carried from the next step on (one cascade "generation" per step);
//   resolve after a fracture the step is restarted from its initial state with the broken
//           interfaces removed, and repeated until it produces no new fracture (at most
//           max_resolves passes): a whole cascade happens within one step. Damage of the
//           interfaces that survive is recomputed with the forces of the last pass.
// docs/fragment-solver.md compares both against dt.
//
// Closed cracks. An interface that broke while its two particles stay in one fragment (held by
// other paths) is a crack inside a rigid body: a contact whose faces cannot move apart or slide.
// As a sticking Coulomb contact (the particle-level solver makes it a frictional contact) its
// force must lie in its cone, |T| <= mu (-N), zero when it opens; it joins the least-energy
// problem with that constraint (CrackForces::coulomb, FragmentForceSolver::solve_coulomb_cracks:
// unique, an exact active set on the cones' edge rays). CrackForces::opening, kept for
// comparisons, lets a closed crack carry any T (all cracks closed, the tensile ones opened until
// none is, never re-closed), which leaves the cone and can miss the least-energy set. Both solve
// every set from one factorisation per fragment and crack list, the cracks switched on by Woodbury
// (FragmentForceSolver extras).
//
// Hinges and mechanisms (HingePolicy). The paper's interface carries no moment (docs/model.md):
// it is a pin. A particle held by a single intact interface, or two parts of a grain held
// together by one interface (a crack about to run through), can turn about that pin, and the
// particle-level solver lets them; a set of particles joined by pins is rigid only if the pins
// leave no mechanism. Two choices:
//   joint (default) bridges of the intact-interface graph (interfaces whose removal disconnects
//           it: every hinge between two parts) are not part of any fragment; each becomes a
//           bilateral row of NLGS, solved exactly like the particle-level World's interfaces
//           (same prepare, bias and law). A component that is still a mechanism (the force
//           system has null modes beyond the 3 rigid ones, FragmentForceSolver::mechanism_modes,
//           e.g. two parts joined by two chains) is dissolved: its particles become single-body
//           fragments joined by joint rows, i.e. that part is solved at particle level;
//   rigid   fragments are the plain connected components, carried rigidly whatever their
//           pins; the part of a particle's wrench no pin forces can balance is reported as
//           force_residual (and the interface forces are the least-squares ones).
//
// Alternatives set aside: reduced coordinates for a whole grain with a moment-carrying
// interface (a different model from the paper's), and re-factoring the force system after every
// split from an updated factor (rank-2 downdates): fragments are small, a fresh factorisation
// of the new components costs less than bookkeeping.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "fracture/solver/bodies/body.hpp"
#include "fracture/solver/bodies/broad_phase.hpp"
#include "fracture/solver/bodies/manifold.hpp"
#include "fracture/solver/contact/contact_problem.hpp"
#include "fracture/solver/contact/contact_solver.hpp"
#include "fracture/solver/contact/local_problem.hpp"
#include "fracture/solver/contact/overlap_projection.hpp"
#include "fracture/solver/law/interface.hpp"
#include "fracture/solver/law/interface_law.hpp"
#include "fracture/solver/state_archive.hpp"
#include "fracture/solver/worlds/fragment_forces.hpp"
#include "fracture/solver/worlds/step_core.hpp"
#include "fracture/solver/worlds/step_profile.hpp"
#include "fracture/solver/worlds/world_options.hpp"

namespace fracture::solver {

namespace detail {
class WorkerPool; // solver/src/worlds/worker_pool.hpp
} // namespace detail

enum class FracturePolicy { defer, resolve };
enum class HingePolicy { joint, rigid };
/// Forces of the cracks inside a fragment (docs/fragment-solver.md, "Closed cracks"):
/// `coulomb` (the default) keeps each crack's force in its Coulomb cone, |T| <= mu (-N), and
/// takes the least-energy forces with that constraint (FragmentForceSolver::solve_coulomb_cracks);
/// `opening` lets closed cracks carry any T (an active set that only opens:
/// solve_opening_cracks), kept for comparisons (docs/fragment-solver.md, "Closed cracks").
enum class CrackForces { coulomb, opening };

/// Options: WorldOptions (dt, theta, gravity, friction, NLGS, damage update...) plus the two
/// fragment-level choices.
struct FragmentWorldOptions {
  WorldOptions world;                              ///< same meaning as for the particle World
  FracturePolicy fracture = FracturePolicy::defer; ///< several breaks in one step
  HingePolicy hinges = HingePolicy::joint;         ///< particles held by one interface
  CrackForces cracks = CrackForces::coulomb;       ///< forces of closed cracks in a fragment
  int max_resolves = 100;                          ///< cap of restarts per step (resolve), >= 1
  /// Threads for the per-fragment interface force solves (a pool whose waiting threads sleep),
  /// in [1, 256]; the results are bit-identical for any count (each fragment is solved alone).
  int force_threads = 1;
  /// Stage 8 without the least-energy solves: the interfaces inside fragments keep a zero force
  /// (the joint rows' impulses are recorded as always). Only for glue that cannot break, as the
  /// oedometer's unbreakable deposit (sigma0 = 1e30 Pa): there the forces cannot move the damage,
  /// so the trajectory is the same bits with and without them, at half the deposit's cost
  /// (FragmentWorld.SkippedGlueForcesOfUnbreakableGlueKeepTheTrajectory; docs/scaling.md).
  bool skip_glue_forces = false;
  /// With HingePolicy::rigid, regroup after fractures only the fragments that held a broken
  /// interface (fragment_world_split.cpp): the same fragments, numbering and bits as the whole
  /// regrouping (false), at the cost of the fragments cut instead of every body and interface.
  bool incremental_split = true;
};

struct FragmentStepReport {
  std::int64_t step = 0;              ///< index of the step just done (0-based)
  NlgsReport solve;                   ///< of the last pass
  ContactSolveReport contact;         ///< of the last pass: solver, fallback, residual
  std::size_t contact_points = 0;     ///< contact rows of the last pass
  std::size_t interface_rows = 0;     ///< joint rows (intact interfaces between fragments)
  std::size_t broken_this_step = 0;   ///< interfaces that fractured in this step (all passes)
  OverlapProjectionReport projection; ///< stage 7's (of the last pass)
  int substeps = 1;                   ///< steps of dt / substeps it was done as (step(k))
  int redetections = 0;               ///< solves after a redetection found new points
  std::size_t fragments = 0;          ///< fragments at the end of the step (immobile bodies incl.)
  int passes = 1;                     ///< solves of this step (> 1 only with resolve)
  double force_residual = 0.0;        ///< max over fragments of FragmentForceSolver residual, 1
  double force_imbalance = 0.0;       ///< max over fragments of the wrenches' net part, 1
  /// Fragment solves whose cracks' active set (CrackForces::coulomb) stopped without proving
  /// the least energy (FragmentForceSolver::Result::crack_stalled; all passes of the step):
  /// their forces are admissible but maybe not the least.
  std::size_t crack_stalls = 0;
  Profile profile; ///< seconds per stage (step_profile.hpp)
};

class FragmentWorld {
public:
  /// Throws std::invalid_argument for invalid options (same checks as World, max_resolves >= 1).
  explicit FragmentWorld(const FragmentWorldOptions& options);
  ~FragmentWorld();
  FragmentWorld(const FragmentWorld&) = delete;
  FragmentWorld& operator=(const FragmentWorld&) = delete;

  /// Adds a particle, wall or platen; returns its index (same rules and errors as World).
  std::uint32_t add_body(const BodyDef& def);
  /// Glues two bodies (not both immobile). An interface to a wall or platen is never part of a
  /// fragment: it is a bilateral row of the contact problem, as in World.
  std::uint32_t add_interface(const InterfaceDef& def);
  void set_imposed_velocity(std::uint32_t body, Vec2 velocity, double angular_velocity);
  /// Force (N) and torque (N m, about the body's centroid) on a dynamic body from now on.
  void set_applied_force(std::uint32_t body, Vec2 force, double torque);

  /// One Moreau–Jean step at fragment level. Throws std::runtime_error naming the step and a
  /// body of the fragment if the new state is not finite.
  FragmentStepReport step();
  /// The same step done as `substeps` steps of dt / substeps (each exactly a step of a world
  /// whose dt is that), the clock ending at t + dt. For steps where one of dt is not converged
  /// (a brittle cascade): the caller decides when (docs/ensembles.md). Throws
  /// std::invalid_argument for substeps outside [1, 64].
  FragmentStepReport step(int substeps);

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
  /// the step's warm start as the guess and its answer: what an FCLib export writes. The rows
  /// refer to the fragments of the solve, also when the step's damage update split them
  /// afterwards (their velocities and inverse masses are kept for this).
  LocalProblem last_local_problem() const;

  // --- state, per body (particle, wall or platen), as in World ------------------------------
  std::size_t body_count() const { return particles_.size(); }
  double time() const { return core_.time; }
  std::int64_t steps_done() const { return core_.step; }
  Vec2 position(std::uint32_t b) const;
  double angle(std::uint32_t b) const;
  Vec2 velocity(std::uint32_t b) const;
  double angular_velocity(std::uint32_t b) const;
  double mass(std::uint32_t b) const { return particles_[b].mass; }
  BodyKind kind(std::uint32_t b) const { return kind_[b]; }
  const Polygon& polygon(std::uint32_t b) const { return polygon_[b]; }
  Transform transform(std::uint32_t b) const;
  /// The WorldOptions part, as World::options() (so code driving either solver reads
  /// options().dt alike); fragment_options() has the fragment-level choices too.
  const WorldOptions& options() const { return options_.world; }
  const FragmentWorldOptions& fragment_options() const { return options_; }

  /// Interfaces in the same form as World::interfaces(): damage, intact, broken_at_step, and
  /// impulse_n/t = the last step's force times dt in World's sign convention (impulse on b,
  /// r_n > 0 compression), so interface_force(g.impulse_n, g.impulse_t, dt) is the law's force.
  std::span<const GluedInterface> interfaces() const { return core_.interfaces; }
  /// Last step's force of interface k (tension positive), newtons.
  law::Force interface_force_of(std::uint32_t k) const;

  // --- fragments ------------------------------------------------------------------------
  std::size_t fragment_count() const { return fragments_.size(); }
  /// Fragment of a body (bodies are grouped at the first step; before it, identity).
  std::uint32_t fragment_of(std::uint32_t b) const;
  std::span<const std::uint32_t> fragment_bodies(std::uint32_t f) const;
  double fragment_mass(std::uint32_t f) const { return fragments_[f].mass; }
  double fragment_inertia(std::uint32_t f) const { return fragments_[f].inertia; }
  Vec2 fragment_centroid(std::uint32_t f) const { return fragments_[f].position; }
  /// Number of force factorisations done so far (one per fragment formed with interfaces).
  std::size_t factorizations() const { return factorizations_; }

  /// Contact points of the last step (between particles of different fragments, or with
  /// walls; joint rows excluded).
  std::vector<ContactPoint> contacts() const;

  /// Sum of the forces (N) the last step's rows (contacts, joints) applied to a body.
  Vec2 constraint_force_on(std::uint32_t body) const;
  double kinetic_energy() const;
  /// FNV-1a hash of the whole state the next step depends on, as World::state_hash(): per-body
  /// positions, angles and velocities, every interface's damage, intact flag and last impulse,
  /// and the contact warm start.
  std::uint64_t state_hash() const;
  const Profile& total_profile() const { return core_.total_profile; }

  /// The state step() reads that the bodies' and interfaces' definitions do not fix (fragments
  /// and their frames, velocities, damage, the contact warm start, the newton backoff, the clock
  /// and the stage profile), as bytes; and back, into a world built with the same bodies,
  /// interfaces and options (the scene, rebuilt from its sample). The restored world steps on
  /// bit for bit as the saved one would have: the fragments' force systems are rebuilt from the
  /// positions they were formed at, not from the current ones. restore_state throws StateError
  /// (naming what differs) on bytes of another world, and leaves this world unusable then.
  /// Until the next step, contacts() and last_local_problem() are empty.
  void save_state(StateWriter& out) const;
  void restore_state(StateReader& in);
  /// The section that opens the saved state; its number is the format (World::kStateTag).
  static constexpr std::string_view kStateTag = "fragment world 2";

private:
  struct Particle {
    double mass = 0.0, inertia = 0.0; ///< kg, kg m^2 (0 for immobile bodies)
    Vec2 force;                       ///< applied, N
    double torque = 0.0;              ///< applied, N m
    BodyVelocity imposed;             ///< for imposed_velocity bodies
    Vec2 local_position;              ///< centroid in the fragment frame, m
    double local_angle = 0.0;         ///< rad
  };
  struct Fragment {
    std::vector<std::uint32_t> bodies;     ///< sorted
    std::vector<std::uint32_t> interfaces; ///< intact interfaces inside, sorted
    Vec2 position;                         ///< centroid X_f, m
    double angle = 0.0;                    ///< Theta_f, rad
    double mass = 0.0, inertia = 0.0;      ///< kg, kg m^2 (about X_f)
    BodyKind kind = BodyKind::dynamic;
    std::shared_ptr<const FragmentForceSolver> forces; ///< built at formation (>= 1 interface)
    std::vector<std::uint32_t> cracks; ///< broken interfaces with both bodies inside, sorted
    /// The force system with every crack switchable (Woodbury), built for `cracked_for`.
    std::shared_ptr<const FragmentForceSolver> cracked;
    std::vector<std::uint32_t> cracked_for;
    /// `cracked`'s factors of the crack sets its active set met last (a cache: same bits).
    FragmentForceSolver::CrackSets crack_sets;
  };
  struct Snapshot;
  struct StepHooks; // what step() does where the worlds differ (fragment_world.cpp)
  /// Per body (particle, wall or platen): world position (m), angle (rad) and velocity.
  struct BodyStates {
    std::vector<Vec2> pos;
    std::vector<double> ang;
    std::vector<BodyVelocity> vel;
  };

  ParticleState particle_state() const;
  void free_velocity_stage();
  void integrate_stage();
  void restart_step(Snapshot& start);

  // --- topology: stage 0 and the split of stage 10 (fragment_world_topology.cpp) ------------
  void rebuild_fragments();
  std::vector<Fragment> rigid_components(std::vector<char>& rigid, const BodyStates& bodies);
  void adopt_fragments(std::vector<Fragment> next, const BodyStates& bodies);
  void keep_frame_and_state(std::uint32_t fi, const Fragment& was, const BodyVelocity& velocity,
                            const InverseMass& inv_mass);
  void form_from_bodies(Fragment& f, const BodyStates& bodies);
  void find_cracks_and_joints(const std::vector<char>& rigid);
  // --- the regrouping of the fragments cut by fractures alone (fragment_world_split.cpp) -----
  bool can_split_incrementally() const;
  std::vector<std::uint32_t> cut_fragments() const;
  std::vector<Fragment> pieces_of(const Fragment& was, BodyStates& states);
  void split_fragments();
  void adopt_split(std::vector<Fragment> next, const std::vector<std::uint32_t>& previous,
                   const std::vector<char>& formed, std::uint32_t first_changed,
                   const std::vector<std::uint32_t>& cut);
  void form_fragment(Fragment& f, const std::vector<Vec2>& world_pos,
                     const std::vector<double>& world_angle,
                     const std::vector<BodyVelocity>& world_vel, double frame_angle);
  std::shared_ptr<const FragmentForceSolver>
  make_force_solver(const std::vector<std::uint32_t>& bodies,
                    const std::vector<std::uint32_t>& glue, const std::vector<Vec2>& pos,
                    const std::vector<double>& ang) const;
  std::shared_ptr<const FragmentForceSolver>
  local_force_solver(const Fragment& f, const std::vector<std::uint32_t>& glue,
                     const std::vector<std::uint32_t>& extra) const;

  // --- interface forces: stage 8 (fragment_world_forces.cpp) --------------------------------
  void interface_force_stage(FragmentStepReport& report);
  // The wrench each particle must receive from its interfaces, world frame; the joint rows'
  // impulses go to their interfaces on the way.
  void required_wrenches(std::vector<Wrench>& required);
  // The joint rows' impulses into their interfaces (what required_wrenches records of them).
  void record_joint_impulses();
  // One fragment's least-energy solve (and its closed-crack active set) into its interfaces and
  // forces_; safe to run concurrently for different fragments.
  void fragment_forces(std::size_t fragment, const std::vector<Wrench>& required, double& residual,
                       double& imbalance, std::size_t& new_factors, std::size_t& crack_stalls);

  // --- the saved state (fragment_world_state.cpp) -------------------------------------------
  std::vector<double> particle_masses() const; ///< kg, per particle (the state's definition)
  void save_particles(StateWriter& out) const;
  void save_fragments(StateWriter& out) const;
  void save_after_step(StateWriter& out) const;
  void restore_particles(StateReader& in);
  std::vector<Fragment> restore_fragments(StateReader& in, std::vector<InverseMass>& inv);
  void check_fragment_interfaces(const std::vector<Fragment>& fragments) const;
  void restore_after_step(StateReader& in);

  Transform particle_transform(std::uint32_t b, const Transform& fragment) const;
  Transform fragment_transform(std::uint32_t f) const;
  std::int64_t interface_of(std::uint32_t a, std::uint32_t b) const;

  FragmentWorldOptions options_;
  /// The fragments' velocities and inverse masses (the bodies of the contact problem), the
  /// interfaces, the contact problem and the clock: what the step skeleton reads and writes
  /// (step_core.hpp).
  detail::StepCore core_;
  // particles (bodies of the narrow phase), cold
  std::vector<Particle> particles_;
  std::vector<Polygon> polygon_;
  std::vector<BodyKind> kind_;
  std::vector<std::uint32_t> fragment_of_; ///< per particle
  /// Per particle, its world position (m) and angle (rad) when its fragment's force system was
  /// built (make_force_solver's input): what restore_state rebuilds that system from.
  std::vector<Vec2> formed_position_;
  std::vector<double> formed_angle_;
  std::vector<std::uint32_t> joint_interfaces_; ///< intact interfaces between fragments
  // fragments (bodies of the contact problem), cold; their hot part is core_'s
  std::vector<Fragment> fragments_;
  /// The fragments' velocities and inverse masses of the last solve, kept when a split after it
  /// renumbered the fragments (solved_kept_), for last_local_problem().
  std::vector<BodyVelocity> solved_velocity_;
  std::vector<InverseMass> solved_inv_mass_;
  bool solved_kept_ = false;
  bool topology_dirty_ = true;
  /// Since the last regrouping only interfaces broke (no body, interface or restored state):
  /// the fragments they cut may be regrouped alone (incremental_split).
  bool split_ready_ = false;
  std::size_t regrouped_broken_ = 0; ///< core_.broken's size at the last regrouping
  BodyStates split_states_;          ///< per body, filled for the bodies of cut fragments
  std::unique_ptr<detail::WorkerPool> force_pool_; ///< the force stage's threads (time only)
  std::vector<Transform> predicted_fragment_;
  std::vector<Transform> predicted_particle_;
  std::vector<BodyVelocity> v_begin_;
  std::vector<double> angle_begin_; ///< per fragment, rad
  std::vector<law::Force> forces_;  ///< per interface, last step, tension positive
  std::size_t factorizations_ = 0;
};

/// Throws std::invalid_argument describing the first invalid option.
void validate(const FragmentWorldOptions& options);

/// "defer" | "resolve", "joint" | "rigid"; throw std::invalid_argument otherwise.
FracturePolicy parse_fracture_policy(std::string_view name);
HingePolicy parse_hinge_policy(std::string_view name);
CrackForces parse_crack_forces(std::string_view name);

} // namespace fracture::solver
