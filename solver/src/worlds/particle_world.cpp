#include "fracture/solver/worlds/particle_world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "step_common.hpp"
#include "step_skeleton.hpp"

namespace fracture::solver {

using detail::bad;
using detail::finite;
using detail::num;

World::World(const WorldOptions& options)
    : options_(options), core_(options.broad_phase, options.dt) {
  validate(options_);
}

std::uint32_t World::add_body(const BodyDef& def) {
  const std::string who = "body " + std::to_string(position_.size());
  CentredPolygon cp = detail::checked_body_polygon(def, who);
  const detail::BodyMass m = detail::checked_body_mass(def, cp.mass, options_.thickness, who);
  // Apply the initial rotation about the centroid to the body-frame polygon: the body frame
  // is the input frame translated to the centroid; `angle` rotates it.
  position_.push_back(cp.centroid);
  angle_.push_back(def.angle);
  polygon_.push_back(std::move(cp.polygon));
  kind_.push_back(def.kind);
  mass_.push_back(m.mass);
  inertia_.push_back(m.inertia);
  core_.inv_mass.push_back(m.inv);
  const BodyVelocity v{def.kind == BodyKind::fixed ? 0.0 : def.velocity.x,
                       def.kind == BodyKind::fixed ? 0.0 : def.velocity.y,
                       def.kind == BodyKind::fixed ? 0.0 : def.angular_velocity};
  core_.velocity.push_back(v);
  imposed_.push_back(v);
  applied_force_.push_back({});
  applied_torque_.push_back(0.0);
  const auto index = static_cast<std::uint32_t>(position_.size() - 1);
  core_.broad_phase.add(polygon_box(polygon_.back(), transform(index)));
  return index;
}

std::uint32_t World::add_interface(const InterfaceDef& def) {
  const std::string who = "interface " + std::to_string(core_.interfaces.size());
  const double area = detail::checked_interface_area(
      def, body_count(), [this](std::uint32_t b) { return kind_[b]; }, options_.thickness,
      core_.interface_by_pair, core_.interfaces, who);
  core_.interfaces.push_back(
      detail::make_glued_interface(def, transform(def.body_a), transform(def.body_b), area));
  const auto index = static_cast<std::uint32_t>(core_.interfaces.size() - 1);
  core_.interface_by_pair.insert(def.body_a, def.body_b, index);
  return index;
}

std::int64_t World::interface_of(std::uint32_t a, std::uint32_t b) const {
  return core_.interface_by_pair.find(a, b);
}

void World::set_imposed_velocity(std::uint32_t body, Vec2 v, double w) {
  detail::check_imposed_velocity(
      body, body < body_count() && kind_[body] == BodyKind::imposed_velocity, v, w);
  imposed_[body] = {v.x, v.y, w};
}

void World::set_applied_force(std::uint32_t body, Vec2 f, double torque) {
  detail::check_applied_force(body, body < body_count() && kind_[body] == BodyKind::dynamic, f,
                              torque);
  applied_force_[body] = f;
  applied_torque_[body] = torque;
}

Transform World::transform(std::uint32_t b) const {
  return {position_[b], Rotation::from_angle(angle_[b])};
}

// What World's step does where the worlds differ (step_skeleton.hpp): every particle is its own
// body of the contact problem.
struct World::StepHooks {
  World& w;

  // Stage 0 — topology: every particle is a body of the contact problem; nothing to group.
  void topology() {}
  void free_velocity() { w.free_velocity_stage(); }
  // No body map: arms from each particle's own predicted centroid.
  ParticleState particles() const { return {w.polygon_, w.kind_, w.predicted_, {}, w.predicted_}; }
  // Boxes swept by h v.
  void displacement(std::vector<Vec2>& d) const {
    const std::vector<BodyVelocity>& v = w.core_.velocity;
    d.resize(w.body_count());
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = w.options_.dt * Vec2{v[i].vx, v[i].vy};
  }
  // Stage 4 — a row for every intact interface, closing interface_drift_correction of a rigid
  // one's jump per step.
  std::span<const std::uint32_t> interface_rows() {
    w.intact_.clear();
    for (std::uint32_t k = 0; k < w.core_.interfaces.size(); ++k) {
      if (w.core_.interfaces[k].intact) w.intact_.push_back(k);
    }
    return w.intact_;
  }
  double rigid_beta() const { return w.options_.interface_drift_correction; }
  void integrate() { w.integrate_stage(); }
  void displace(std::span<const BodyVelocity> dq) {
    for (std::size_t i = 0; i < w.body_count(); ++i) {
      if (w.kind_[i] != BodyKind::dynamic) continue;
      w.position_[i] = w.position_[i] + Vec2{dq[i].vx, dq[i].vy};
      w.angle_[i] += dq[i].w;
    }
  }
  // Stage 8 — interface forces: each intact interface's row impulse.
  void interface_forces(StepReport&) {
    const ContactProblem& problem = w.core_.problem;
    const std::span<const ConstraintRow> rows = problem.rows();
    const std::span<const RowSite> sites = problem.sites();
    for (std::size_t k = 0; k < problem.interface_rows(); ++k) {
      GluedInterface& g = w.core_.interfaces[static_cast<std::size_t>(sites[k].interface)];
      g.impulse_n = rows[k].impulse_n;
      g.impulse_t = rows[k].impulse_t;
    }
  }
  // Stage 9 — the interfaces broken at the step's end take effect from the next step on.
  bool after_damage(std::size_t, StepReport&) { return false; }
  void restart(StepReport&) {}
  // Stage 10 — split: nothing to do; a broken interface's pair is an ordinary contact pair
  // from the next step on.
  void split() {}
  void finish(StepReport&) {}
};

StepReport World::step() {
  StepReport report;
  StepHooks hooks{*this};
  detail::run_step(hooks, core_, options_, report);
  return report;
}

StepReport World::step(int substeps) {
  detail::check_substeps(substeps);
  if (substeps == 1) return step();
  return detail::run_substeps<StepReport>(core_, options_.dt, substeps, [this] { return step(); });
}

// v_free = v- + h M^-1 F per particle, and the predicted configuration q_m = q- + h (1 - theta) v-.
void World::free_velocity_stage() {
  const double h = options_.dt;
  const double theta = options_.theta;
  const std::size_t n = body_count();
  std::vector<BodyVelocity>& velocity = core_.velocity;
  v_begin_.assign(velocity.begin(), velocity.end());
  predicted_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    BodyVelocity& v = velocity[i];
    switch (kind_[i]) {
    case BodyKind::dynamic: {
      const Vec2 f = applied_force_[i] + mass_[i] * options_.gravity;
      detail::add_free_velocity(v, core_.inv_mass[i], f, applied_torque_[i], h);
      break;
    }
    case BodyKind::imposed_velocity:
      v = imposed_[i];
      v_begin_[i] = imposed_[i];
      break;
    case BodyKind::fixed:
      break;
    }
    predicted_[i] = detail::predicted_transform(position_[i], angle_[i], v_begin_[i], h, theta);
  }
}

void World::integrate_stage() {
  const double h = options_.dt;
  const double theta = options_.theta;
  for (std::size_t i = 0; i < body_count(); ++i) {
    if (kind_[i] == BodyKind::fixed) continue;
    const BodyVelocity& b = core_.velocity[i];
    if (!detail::integrate_pose(position_[i], angle_[i], v_begin_[i], b, h, theta)) {
      throw std::runtime_error("NSCD: non-finite state at step " + std::to_string(core_.step) +
                               " (t = " + num(core_.time) + " s) in body " + std::to_string(i) +
                               ": x = (" + num(position_[i].x) + ", " + num(position_[i].y) +
                               "), v = (" + num(b.vx) + ", " + num(b.vy) + ", " + num(b.w) + ")");
    }
  }
}

std::size_t World::advance_at_rest(double duration) {
  if (!(duration > 0.0 && std::isfinite(duration))) {
    bad("advance_at_rest: duration must be > 0 s, got " + num(duration));
  }
  const std::size_t broken = advance_interface_damage(core_.interfaces, options_.dt, duration,
                                                      core_.step - 1, core_.time, core_.broken);
  core_.time += duration;
  return broken;
}

double World::next_fracture_in() const {
  return solver::next_fracture_in(core_.interfaces, options_.dt);
}

LocalProblem World::last_local_problem() const {
  return core_.problem.local_problem(core_.velocity, core_.inv_mass);
}

std::vector<ContactPoint> World::contacts() const {
  return core_.problem.contact_points(core_.solve_dt);
}

Vec2 World::constraint_force_on(std::uint32_t body) const {
  return core_.problem.force_on(body, core_.solve_dt);
}

World::InterfaceResidual World::interface_residual() const {
  InterfaceResidual out;
  const std::size_t interface_rows = core_.problem.interface_rows();
  if (interface_rows == 0) return out;
  double sum = 0.0;
  for (std::size_t k = 0; k < interface_rows; ++k) {
    const ConstraintRow& r = core_.problem.rows()[k];
    const Vec2 u = local_velocity(r, core_.velocity);
    const double en = u.x + r.bias_n + r.compliance * r.impulse_n;
    const double et = u.y + r.bias_t + r.compliance * r.impulse_t;
    const double e2 = en * en + et * et;
    sum += e2;
    out.max = std::max(out.max, std::sqrt(e2));
  }
  out.rms = std::sqrt(sum / static_cast<double>(interface_rows));
  return out;
}

double World::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < body_count(); ++i) {
    if (kind_[i] != BodyKind::dynamic) continue;
    e += detail::kinetic_energy(mass_[i], inertia_[i], core_.velocity[i]);
  }
  return e;
}

double World::potential_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < body_count(); ++i) {
    if (kind_[i] == BodyKind::dynamic) e -= mass_[i] * dot(options_.gravity, position_[i]);
  }
  return e;
}

std::uint64_t World::state_hash() const {
  detail::StateHash h;
  for (std::size_t i = 0; i < body_count(); ++i) {
    h.mix(position_[i].x);
    h.mix(position_[i].y);
    h.mix(angle_[i]);
    h.mix(core_.velocity[i].vx);
    h.mix(core_.velocity[i].vy);
    h.mix(core_.velocity[i].w);
  }
  h.mix_interfaces(core_.interfaces);
  h.mix_warm_start(core_.problem);
  h.mix_backoff(core_.newton_backoff, options_);
  return h.value();
}

void World::save_state(StateWriter& out) const {
  out.tag(kStateTag);
  detail::save_definition(out, kind_, polygon_, mass_, core_.interfaces, options_);
  detail::save_interfaces(out, core_.interfaces);
  out.tag("bodies' state");
  for (std::size_t b = 0; b < body_count(); ++b) {
    out.vec2(position_[b]);
    out.f64(angle_[b]);
    out.vec2(applied_force_[b]);
    out.f64(applied_torque_[b]);
    out.f64(imposed_[b].vx);
    out.f64(imposed_[b].vy);
    out.f64(imposed_[b].w);
  }
  detail::save_velocities(out, core_.velocity);
  detail::save_indices(out, core_.broken);
  core_.problem.save_warm_start(out);
  detail::save_clock(out, core_);
}

void World::restore_state(StateReader& in) {
  const std::size_t n = body_count();
  in.tag(kStateTag);
  detail::restore_definition(in, kind_, polygon_, mass_, core_.interfaces, options_);
  detail::restore_interfaces(in, core_.interfaces);
  in.tag("bodies' state");
  for (std::size_t b = 0; b < n; ++b) {
    position_[b] = in.vec2();
    angle_[b] = in.f64();
    applied_force_[b] = in.vec2();
    applied_torque_[b] = in.f64();
    imposed_[b].vx = in.f64();
    imposed_[b].vy = in.f64();
    imposed_[b].w = in.f64();
  }
  core_.velocity = detail::restore_velocities(in, n);
  core_.broken = detail::restore_indices(in, core_.interfaces.size(), "broken interface");
  core_.problem.restore_warm_start(in);
  detail::restore_clock(in, core_);
}

} // namespace fracture::solver
