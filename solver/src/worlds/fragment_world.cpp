#include "fracture/solver/worlds/fragment_world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "fracture/solver/worlds/topology.hpp"
#include "step_common.hpp"
#include "step_skeleton.hpp"
#include "worker_pool.hpp"

namespace fracture::solver {

using detail::bad;
using detail::num;

void validate(const FragmentWorldOptions& o) {
  validate(o.world);
  if (o.max_resolves < 1) bad("fragment NSCD: max_resolves must be >= 1");
  if (o.force_threads < 1 || o.force_threads > 256) {
    bad("fragment NSCD: force_threads must be in [1, 256], got " + std::to_string(o.force_threads));
  }
}

FracturePolicy parse_fracture_policy(std::string_view name) {
  if (name == "defer") return FracturePolicy::defer;
  if (name == "resolve") return FracturePolicy::resolve;
  bad("fracture policy must be 'defer' or 'resolve', got '" + std::string(name) + "'");
}

HingePolicy parse_hinge_policy(std::string_view name) {
  if (name == "joint") return HingePolicy::joint;
  if (name == "rigid") return HingePolicy::rigid;
  bad("hinge policy must be 'joint' or 'rigid', got '" + std::string(name) + "'");
}

CrackForces parse_crack_forces(std::string_view name) {
  if (name == "coulomb") return CrackForces::coulomb;
  if (name == "opening") return CrackForces::opening;
  bad("crack forces must be 'coulomb' or 'opening', got '" + std::string(name) + "'");
}

FragmentWorld::FragmentWorld(const FragmentWorldOptions& options)
    : options_(options), core_(options.world.broad_phase, options.world.dt) {
  validate(options_);
}

FragmentWorld::~FragmentWorld() = default;

std::uint32_t FragmentWorld::add_body(const BodyDef& def) {
  const std::string who = "body " + std::to_string(particles_.size());
  CentredPolygon cp = detail::checked_body_polygon(def, who);
  const detail::BodyMass m = detail::checked_body_mass(def, cp.mass, options_.world.thickness, who);
  Particle p;
  p.mass = m.mass;
  p.inertia = m.inertia;
  const BodyVelocity v = def.kind == BodyKind::fixed
                             ? BodyVelocity{}
                             : BodyVelocity{def.velocity.x, def.velocity.y, def.angular_velocity};
  p.imposed = v;
  const auto index = static_cast<std::uint32_t>(particles_.size());
  particles_.push_back(p);
  polygon_.push_back(std::move(cp.polygon));
  kind_.push_back(def.kind);
  fragment_of_.push_back(static_cast<std::uint32_t>(fragments_.size()));
  formed_position_.push_back(cp.centroid);
  formed_angle_.push_back(def.angle);
  // Until the first step every body is its own fragment with its own frame.
  Fragment f;
  f.bodies = {index};
  f.position = cp.centroid;
  f.angle = def.angle;
  f.mass = particles_.back().mass;
  f.inertia = particles_.back().inertia;
  f.kind = def.kind;
  fragments_.push_back(std::move(f));
  core_.velocity.push_back(v);
  core_.inv_mass.push_back(m.inv);
  core_.broad_phase.add(polygon_box(polygon_.back(), transform(index)));
  topology_dirty_ = true;
  split_ready_ = false;
  return index;
}

std::uint32_t FragmentWorld::add_interface(const InterfaceDef& def) {
  const std::string who = "interface " + std::to_string(core_.interfaces.size());
  const double area = detail::checked_interface_area(
      def, body_count(), [this](std::uint32_t b) { return kind_[b]; }, options_.world.thickness,
      core_.interface_by_pair, core_.interfaces, who);
  // The compliance is kept for the record; a fragment is rigid by construction.
  core_.interfaces.push_back(
      detail::make_glued_interface(def, transform(def.body_a), transform(def.body_b), area));
  forces_.push_back({});
  const auto index = static_cast<std::uint32_t>(core_.interfaces.size() - 1);
  core_.interface_by_pair.insert(def.body_a, def.body_b, index);
  topology_dirty_ = true;
  split_ready_ = false;
  return index;
}

std::int64_t FragmentWorld::interface_of(std::uint32_t a, std::uint32_t b) const {
  return core_.interface_by_pair.find(a, b);
}

void FragmentWorld::set_imposed_velocity(std::uint32_t body, Vec2 v, double w) {
  detail::check_imposed_velocity(
      body, body < body_count() && kind_[body] == BodyKind::imposed_velocity, v, w);
  particles_[body].imposed = {v.x, v.y, w};
}

void FragmentWorld::set_applied_force(std::uint32_t body, Vec2 f, double torque) {
  detail::check_applied_force(body, body < body_count() && kind_[body] == BodyKind::dynamic, f,
                              torque);
  particles_[body].force = f;
  particles_[body].torque = torque;
}

Transform FragmentWorld::fragment_transform(std::uint32_t f) const {
  return {fragments_[f].position, Rotation::from_angle(fragments_[f].angle)};
}

Transform FragmentWorld::particle_transform(std::uint32_t b, const Transform& x) const {
  const Particle& p = particles_[b];
  const double angle = std::atan2(x.q.s, x.q.c) + p.local_angle;
  return {apply(x, p.local_position), Rotation::from_angle(angle)};
}

Transform FragmentWorld::transform(std::uint32_t b) const {
  const Particle& p = particles_[b];
  const Fragment& f = fragments_[fragment_of_[b]];
  return {apply(fragment_transform(fragment_of_[b]), p.local_position),
          Rotation::from_angle(f.angle + p.local_angle)};
}

Vec2 FragmentWorld::position(std::uint32_t b) const {
  return apply(fragment_transform(fragment_of_[b]), particles_[b].local_position);
}

double FragmentWorld::angle(std::uint32_t b) const {
  return fragments_[fragment_of_[b]].angle + particles_[b].local_angle;
}

Vec2 FragmentWorld::velocity(std::uint32_t b) const {
  const Particle& p = particles_[b];
  const std::uint32_t f = fragment_of_[b];
  const BodyVelocity& v = core_.velocity[f];
  const Vec2 arm = rotate(Rotation::from_angle(fragments_[f].angle), p.local_position);
  return Vec2{v.vx, v.vy} + v.w * perp(arm);
}

double FragmentWorld::angular_velocity(std::uint32_t b) const {
  return core_.velocity[fragment_of_[b]].w;
}

std::uint32_t FragmentWorld::fragment_of(std::uint32_t b) const {
  return fragment_of_[b];
}

std::span<const std::uint32_t> FragmentWorld::fragment_bodies(std::uint32_t f) const {
  return fragments_[f].bodies;
}

law::Force FragmentWorld::interface_force_of(std::uint32_t k) const {
  return forces_[k];
}

struct FragmentWorld::Snapshot {
  std::vector<Vec2> position; ///< per fragment
  std::vector<double> angle;  ///< per fragment
  std::vector<BodyVelocity> velocity;
  std::vector<double> damage; ///< per interface
};

ParticleState FragmentWorld::particle_state() const {
  return {polygon_, kind_, predicted_particle_, fragment_of_, predicted_fragment_};
}

// What FragmentWorld's step does where the worlds differ (step_skeleton.hpp): the bodies of the
// contact problem are fragments, rigid sets of particles; the intact interfaces between
// fragments are joint rows; the forces of the interfaces inside a fragment are its least-energy
// ones; a fracture splits a fragment, or (resolve) restarts the step.
struct FragmentWorld::StepHooks {
  explicit StepHooks(FragmentWorld& world) : w(world) {}
  FragmentWorld& w;
  const bool resolve = w.options_.fracture == FracturePolicy::resolve;
  // With `resolve`, the state at the start of the step, to restart from after a fracture.
  Snapshot start;

  // Stage 0 — topology: fragments as the rigidly held components (rebuild_fragments).
  void topology() {
    if (w.topology_dirty_) w.rebuild_fragments();
    if (resolve) {
      for (const Fragment& f : w.fragments_) {
        start.position.push_back(f.position);
        start.angle.push_back(f.angle);
      }
      start.velocity = w.core_.velocity;
      for (const GluedInterface& g : w.core_.interfaces) start.damage.push_back(g.damage);
    }
  }
  // Stage 1 — of every fragment, and q_m of fragments and particles.
  void free_velocity() { w.free_velocity_stage(); }
  ParticleState particles() const { return w.particle_state(); }
  // Stage 2 — boxes swept by the fragment's rigid motion.
  void displacement(std::vector<Vec2>& d) const {
    const double h = w.options_.world.dt;
    d.resize(w.body_count());
    for (std::uint32_t b = 0; b < d.size(); ++b) {
      const std::uint32_t f = w.fragment_of_[b];
      const BodyVelocity& v = w.core_.velocity[f];
      const Vec2 arm = w.predicted_particle_[b].p - w.predicted_fragment_[f].p;
      d[b] = h * (Vec2{v.vx, v.vy} + v.w * perp(arm));
    }
  }
  // Stage 4 — rows on fragment bodies: joint rows (bilateral, as World's interfaces, closing
  // their whole jump each step), then contact points.
  std::span<const std::uint32_t> interface_rows() const { return w.joint_interfaces_; }
  double rigid_beta() const { return 1.0; }
  void integrate() { w.integrate_stage(); }
  void displace(std::span<const BodyVelocity> dq) {
    for (std::size_t f = 0; f < w.fragments_.size(); ++f) {
      Fragment& fr = w.fragments_[f];
      if (fr.kind != BodyKind::dynamic) continue;
      fr.position = fr.position + Vec2{dq[f].vx, dq[f].vy};
      fr.angle += dq[f].w;
    }
  }
  // Stage 8 — interface forces: particle balances, least complementary energy per fragment.
  void interface_forces(FragmentStepReport& report) { w.interface_force_stage(report); }
  // Stage 9 — a broken interface carries no force; its fragment is regrouped (stage 10). With
  // `resolve` the step restarts without it, at most max_resolves passes in all.
  bool after_damage(std::size_t broken, FragmentStepReport& report) {
    const std::vector<std::uint32_t>& all = w.core_.broken;
    for (std::size_t i = all.size() - broken; i < all.size(); ++i) w.forces_[all[i]] = {};
    if (broken > 0) w.topology_dirty_ = true;
    return broken > 0 && resolve && report.passes < w.options_.max_resolves;
  }
  // Stage 10 (resolve) — restart the step without the interfaces that just broke.
  void restart(FragmentStepReport& report) {
    w.restart_step(start);
    ++report.passes;
  }
  // Stage 10 — split fragments whose interfaces broke (defer: with the end-of-step state).
  // The rows keep the solve's fragment numbering: its bodies are kept for last_local_problem.
  void split() {
    w.solved_kept_ = w.topology_dirty_;
    if (w.solved_kept_) {
      w.solved_velocity_ = w.core_.velocity;
      w.solved_inv_mass_ = w.core_.inv_mass;
      w.rebuild_fragments();
    }
  }
  void finish(FragmentStepReport& report) { report.fragments = w.fragments_.size(); }
};

FragmentStepReport FragmentWorld::step() {
  FragmentStepReport report;
  StepHooks hooks(*this);
  detail::run_step(hooks, core_, options_.world, report);
  return report;
}

FragmentStepReport FragmentWorld::step(int substeps) {
  detail::check_substeps(substeps);
  if (substeps == 1) return step();
  return detail::run_substeps<FragmentStepReport>(core_, options_.world.dt, substeps,
                                                  [this] { return step(); });
}

// Back to the state at the start of the step, damage included, with the fragments regrouped
// without the interfaces that broke; `start` becomes the regrouped state.
void FragmentWorld::restart_step(Snapshot& start) {
  for (std::size_t f = 0; f < fragments_.size(); ++f) {
    fragments_[f].position = start.position[f];
    fragments_[f].angle = start.angle[f];
  }
  core_.velocity = start.velocity;
  for (std::size_t k = 0; k < core_.interfaces.size(); ++k) {
    if (core_.interfaces[k].intact) core_.interfaces[k].damage = start.damage[k];
  }
  rebuild_fragments();
  start.position.clear();
  start.angle.clear();
  for (const Fragment& f : fragments_) {
    start.position.push_back(f.position);
    start.angle.push_back(f.angle);
  }
  start.velocity = core_.velocity;
}

// Predicted configuration q_m = q- + h (1 - theta) v- of fragments and particles, then the free
// velocity V_free = V- + h M^-1 F, F the fragment's weight, applied forces and their moments
// about X_f at q_m (the same arms the particle balance of stage 8 uses).
void FragmentWorld::free_velocity_stage() {
  const WorldOptions& o = options_.world;
  const double h = o.dt;
  const std::size_t nf = fragments_.size();
  v_begin_.resize(nf);
  angle_begin_.resize(nf);
  predicted_fragment_.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    if (fragments_[f].kind == BodyKind::imposed_velocity) {
      core_.velocity[f] = particles_[fragments_[f].bodies.front()].imposed;
    }
    v_begin_[f] = core_.velocity[f];
    angle_begin_[f] = fragments_[f].angle;
    predicted_fragment_[f] = detail::predicted_transform(
        fragments_[f].position, fragments_[f].angle, v_begin_[f], h, o.theta);
  }
  predicted_particle_.resize(body_count());
  for (std::uint32_t b = 0; b < body_count(); ++b) {
    predicted_particle_[b] = particle_transform(b, predicted_fragment_[fragment_of_[b]]);
  }
  for (std::size_t f = 0; f < nf; ++f) {
    const Fragment& fr = fragments_[f];
    if (fr.kind != BodyKind::dynamic) continue;
    Vec2 force = fr.mass * o.gravity;
    double torque = 0.0;
    for (std::uint32_t b : fr.bodies) {
      const Particle& p = particles_[b];
      if (p.force.x == 0.0 && p.force.y == 0.0 && p.torque == 0.0) continue;
      force = force + p.force;
      torque += p.torque + cross(predicted_particle_[b].p - predicted_fragment_[f].p, p.force);
    }
    detail::add_free_velocity(core_.velocity[f], core_.inv_mass[f], force, torque, h);
  }
}

void FragmentWorld::integrate_stage() {
  const double h = options_.world.dt;
  const double theta = options_.world.theta;
  for (std::size_t f = 0; f < fragments_.size(); ++f) {
    Fragment& fr = fragments_[f];
    if (fr.kind == BodyKind::fixed) continue;
    if (!detail::integrate_pose(fr.position, fr.angle, v_begin_[f], core_.velocity[f], h, theta)) {
      throw std::runtime_error("fragment NSCD: non-finite state at step " +
                               std::to_string(core_.step) + " (t = " + num(core_.time) +
                               " s) in the fragment of body " + std::to_string(fr.bodies.front()) +
                               " (" + std::to_string(fr.bodies.size()) + " bodies)");
    }
  }
}

std::size_t FragmentWorld::advance_at_rest(double duration) {
  if (!(duration > 0.0 && std::isfinite(duration))) {
    bad("advance_at_rest: duration must be > 0 s, got " + num(duration));
  }
  const std::size_t broken = advance_interface_damage(core_.interfaces, options_.world.dt, duration,
                                                      core_.step - 1, core_.time, core_.broken);
  for (std::size_t i = core_.broken.size() - broken; i < core_.broken.size(); ++i)
    forces_[core_.broken[i]] = {};
  if (broken > 0) topology_dirty_ = true; // the next step regroups the fragments
  core_.time += duration;
  return broken;
}

double FragmentWorld::next_fracture_in() const {
  return solver::next_fracture_in(core_.interfaces, options_.world.dt);
}

LocalProblem FragmentWorld::last_local_problem() const {
  if (solved_kept_) return core_.problem.local_problem(solved_velocity_, solved_inv_mass_);
  return core_.problem.local_problem(core_.velocity, core_.inv_mass);
}

std::vector<ContactPoint> FragmentWorld::contacts() const {
  return core_.problem.contact_points(core_.solve_dt);
}

Vec2 FragmentWorld::constraint_force_on(std::uint32_t body) const {
  return core_.problem.force_on(body, core_.solve_dt);
}

double FragmentWorld::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t f = 0; f < fragments_.size(); ++f) {
    if (fragments_[f].kind != BodyKind::dynamic) continue;
    e += detail::kinetic_energy(fragments_[f].mass, fragments_[f].inertia, core_.velocity[f]);
  }
  return e;
}

std::uint64_t FragmentWorld::state_hash() const {
  detail::StateHash hash;
  for (std::uint32_t b = 0; b < body_count(); ++b) {
    const Vec2 x = position(b);
    const Vec2 v = velocity(b);
    hash.mix(x.x);
    hash.mix(x.y);
    hash.mix(angle(b));
    hash.mix(v.x);
    hash.mix(v.y);
    hash.mix(angular_velocity(b));
  }
  hash.mix_interfaces(core_.interfaces);
  hash.mix_warm_start(core_.problem);
  hash.mix_backoff(core_.newton_backoff, options_.world);
  return hash.value();
}

} // namespace fracture::solver
