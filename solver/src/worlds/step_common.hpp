// What the two NSCD steppers share: World (particle level, particle_world.cpp) and FragmentWorld
// (fragment level, fragment_world.cpp). Internal to solver/src; no public header includes it.
//
// Each helper is what both steppers did inline, with the same arithmetic in the same order, so
// either solver gives the same bits as before. The helpers work on one body, row or list and
// leave the choice of bodies (particles or fragments) and of arms to the caller.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "checks.hpp"
#include "fracture/solver/bodies/body.hpp"
#include "fracture/solver/contact/contact_problem.hpp"
#include "fracture/solver/contact/newton_contact.hpp"
#include "fracture/solver/law/interface.hpp"
#include "fracture/solver/state_archive.hpp"
#include "fracture/solver/worlds/step_core.hpp"
#include "fracture/solver/worlds/step_profile.hpp"
#include "fracture/solver/worlds/world_options.hpp"

namespace fracture::solver::detail {

using Clock = std::chrono::steady_clock;

// Process CPU time (every thread), s.
inline double process_cpu_seconds() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The clocks of a step's stages: lap() adds the wall and CPU seconds since the last lap to the
// stage's slots of `profile` and restarts both.
struct StageClock {
  Clock::time_point wall = Clock::now();
  double cpu = process_cpu_seconds();
  void lap(Profile& profile, Stage stage) {
    const Clock::time_point now = Clock::now();
    const double cpu_now = process_cpu_seconds();
    profile[stage] += std::chrono::duration<double>(now - wall).count();
    profile.cpu[static_cast<std::size_t>(stage)] += cpu_now - cpu;
    wall = now;
    cpu = cpu_now;
  }
};

// save_state / restore_state parts both worlds share (state_archive.hpp). Each restore checks
// what the world's definition fixes (the interfaces' body pairs, the body count and kinds) and
// throws StateError naming what differs.
void save_interfaces(StateWriter& out, std::span<const GluedInterface> interfaces);
void restore_interfaces(StateReader& in, std::span<GluedInterface> interfaces);
// The definition a state belongs to: each body's kind, polygon and mass, each interface's
// geometry and material, and the options of the physics (dt, theta, gravity, friction,
// thickness). restore throws StateError when the world it is read into was built otherwise (an
// edited scene or sample). The solver's settings (contact solver, tolerances) are not part of
// it: a state may be continued with other ones (`fracture run --branch`).
void save_definition(StateWriter& out, std::span<const BodyKind> kinds,
                     std::span<const Polygon> polygons, std::span<const double> masses,
                     std::span<const GluedInterface> interfaces, const WorldOptions& options);
void restore_definition(StateReader& in, std::span<const BodyKind> kinds,
                        std::span<const Polygon> polygons, std::span<const double> masses,
                        std::span<const GluedInterface> interfaces, const WorldOptions& options);
void save_indices(StateWriter& out, std::span<const std::uint32_t> list);
// A list of indices below `bound` (bodies, interfaces), at most `bound` long.
std::vector<std::uint32_t> restore_indices(StateReader& in, std::size_t bound, const char* what);
void save_velocities(StateWriter& out, std::span<const BodyVelocity> v);
std::vector<BodyVelocity> restore_velocities(StateReader& in, std::size_t count);

// --- building -------------------------------------------------------------------------------

// The convex polygon of a body definition, with its initial velocity and angle checked finite.
// Errors start with `who` ("body 3").
CentredPolygon checked_body_polygon(const BodyDef& def, const std::string& who);

struct BodyMass {
  double mass = 0.0, inertia = 0.0; ///< kg, kg m^2 about the centroid (0 for immobile bodies)
  InverseMass inv;                  ///< 0 for immobile bodies
};
// Mass, inertia and their inverses of a body of thickness `thickness`; zero for fixed and
// velocity-driven bodies. Throws for a density, mass or inertia that is not positive and finite.
BodyMass checked_body_mass(const BodyDef& def, const MassProperties& shape, double thickness,
                           const std::string& who);

// Checks the body indices and kinds (kind_of(b) gives a body's kind), geometry, compliance and
// law of an interface definition, and that its bodies are not glued yet (unless both this and
// the interface already there, among `existing`, are unbreakable). Returns its area
// S = length x thickness, m^2. Errors start with `who` ("interface 7").
template <class KindOf>
double checked_interface_area(const InterfaceDef& def, std::size_t bodies, KindOf kind_of,
                              double thickness, const InterfacePairs& index,
                              std::span<const GluedInterface> existing, const std::string& who) {
  if (def.body_a >= bodies || def.body_b >= bodies || def.body_a == def.body_b) {
    bad(who + ": bodies " + std::to_string(def.body_a) + ", " + std::to_string(def.body_b) +
        " are not two distinct existing bodies");
  }
  if (kind_of(def.body_a) != BodyKind::dynamic && kind_of(def.body_b) != BodyKind::dynamic) {
    bad(who + ": glues two immobile bodies");
  }
  if (!finite(def.point) || !finite(def.normal) || std::abs(length(def.normal) - 1.0) > 1e-9) {
    bad(who + ": point must be finite and normal a unit vector");
  }
  if (!(def.length > 0.0 && std::isfinite(def.length))) {
    bad(who + ": length must be > 0 m, got " + num(def.length));
  }
  if (!(def.compliance >= 0.0 && std::isfinite(def.compliance))) {
    bad(who + ": compliance must be >= 0 m^3/N, got " + num(def.compliance));
  }
  const double area = def.length * thickness;
  try {
    law::validate(def.material, area, def.damage);
  } catch (const std::invalid_argument& e) {
    bad(who + ": " + e.what());
  }
  if (const std::int64_t k = index.find(def.body_a, def.body_b);
      k >= 0 && !(def.unbreakable && existing[static_cast<std::size_t>(k)].unbreakable)) {
    bad(who + ": the two bodies are already glued");
  }
  return area;
}

// The glued interface of `def` between bodies placed at xa and xb: anchors in each body's
// frame, normal in a's frame, area S.
GluedInterface make_glued_interface(const InterfaceDef& def, const Transform& xa,
                                    const Transform& xb, double area);

// Checks set_imposed_velocity's arguments; `velocity_driven`: the body exists and is
// imposed_velocity.
void check_imposed_velocity(std::uint32_t body, bool velocity_driven, Vec2 v, double w);
// Checks set_applied_force's arguments; `dynamic`: the body exists and is dynamic.
void check_applied_force(std::uint32_t body, bool dynamic, Vec2 force, double torque);

/// The substeps of World::step(int) and FragmentWorld::step(int): invalid_argument outside
/// [1, kMaxSubsteps].
inline constexpr int kMaxSubsteps = 64;
void check_substeps(int substeps);

// --- stepping -------------------------------------------------------------------------------

// Stage 6: the contact solver the options ask for on rows whose warm start is applied to v.
// Returns the NLGS-shaped report (iterations are Newton's when it converged) and fills
// `contact`, the natural-map residual included. `backoff` is the world's newton backoff state
// (WorldOptions::newton_backoff_steps), `selection_start` the newton selection's dual
// multipliers from the last attempt (NewtonContactOptions::selection_multipliers); both updated
// here.
NlgsReport solve_contact_problem(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
                                 std::span<const InverseMass> inv, const WorldOptions& options,
                                 NewtonBackoff& backoff, std::vector<double>& selection_start,
                                 NewtonPatternCache& pattern, ContactSolveReport& contact);

// The predicted configuration q_m = q- + h (1 - theta) v- of a body (or fragment) at q-.
inline Transform predicted_transform(Vec2 position, double angle, const BodyVelocity& v0, double h,
                                     double theta) {
  const double s = h * (1.0 - theta);
  return {position + s * Vec2{v0.vx, v0.vy}, Rotation::from_angle(angle + s * v0.w)};
}

// Free velocity: v += h M^-1 (force, torque).
inline void add_free_velocity(BodyVelocity& v, const InverseMass& inv, Vec2 force, double torque,
                              double h) {
  v.vx += h * inv.mass * force.x;
  v.vy += h * inv.mass * force.y;
  v.w += h * inv.inertia * torque;
}

// q+ = q- + h ((1 - theta) a + theta b) for one pose (a: v-, b: v+). Returns whether the new
// pose and b are finite.
inline bool integrate_pose(Vec2& position, double& angle, const BodyVelocity& a,
                           const BodyVelocity& b, double h, double theta) {
  position.x += h * ((1.0 - theta) * a.vx + theta * b.vx);
  position.y += h * ((1.0 - theta) * a.vy + theta * b.vy);
  angle += h * ((1.0 - theta) * a.w + theta * b.w);
  return finite(position) && std::isfinite(angle) && std::isfinite(b.vx) && std::isfinite(b.vy) &&
         std::isfinite(b.w);
}

// Kinetic energy 1/2 (m |v|^2 + I w^2) of one body, J.
inline double kinetic_energy(double mass, double inertia, const BodyVelocity& v) {
  return 0.5 * (mass * (v.vx * v.vx + v.vy * v.vy) + inertia * v.w * v.w);
}

// FNV-1a hash of the bit patterns of a sequence of doubles and integers (the state_hash of both
// worlds).
class StateHash {
public:
  void mix(double x) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    mix(bits);
  }
  void mix(std::uint64_t bits) {
    for (int k = 0; k < 8; ++k) {
      hash_ ^= (bits >> (8 * k)) & 0xffu;
      hash_ *= 0x100000001b3ULL;
    }
  }
  std::uint64_t value() const { return hash_; }
  // Everything of the interfaces a step depends on: damage, intact, last impulses (the warm
  // start of their rows), and the contact warm start.
  void mix_interfaces(std::span<const GluedInterface> interfaces) {
    for (const GluedInterface& g : interfaces) {
      mix(g.damage);
      mix(static_cast<std::uint64_t>(g.intact ? 1 : 0));
      mix(g.impulse_n);
      mix(g.impulse_t);
    }
  }
  // The newton backoff state, mixed only when the backoff is on (hashes of runs without it
  // are those of before it existed).
  // The counters exist only for a newton run with the backoff on (an NLGS run's hash does not
  // depend on the backoff setting it never uses).
  void mix_backoff(const NewtonBackoff& b, const WorldOptions& options) {
    if (options.newton_backoff_steps == 0 || options.contact_solver != ContactSolverKind::newton) {
      return;
    }
    mix(static_cast<std::uint64_t>(b.failures_in_a_row));
    mix(static_cast<std::uint64_t>(b.skip_left));
  }
  void mix_warm_start(const ContactProblem& problem) {
    problem.visit_warm_start([this](auto x) { mix(x); });
  }

private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

} // namespace fracture::solver::detail
