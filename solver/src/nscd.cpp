#include "fracture/solver/nscd.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "step_common.hpp"

namespace fracture::solver {

using detail::bad;
using detail::Clock;
using detail::finite;
using detail::lap;
using detail::num;

Profile& Profile::operator+=(const Profile& o) {
  free_velocity += o.free_velocity;
  broad_phase += o.broad_phase;
  narrow_phase += o.narrow_phase;
  prepare += o.prepare;
  warm_start += o.warm_start;
  iterate += o.iterate;
  integrate += o.integrate;
  update_damage += o.update_damage;
  store_impulses += o.store_impulses;
  total += o.total;
  return *this;
}

void validate(const WorldOptions& o) {
  if (!(o.dt > 0.0 && std::isfinite(o.dt))) bad("NSCD: dt must be > 0 s, got " + num(o.dt));
  if (o.allow_unstable_theta) {
    if (!(o.theta > 0.0 && o.theta <= 1.0)) {
      bad("NSCD: theta must be in (0, 1] even with allow_unstable_theta, got " + num(o.theta));
    }
  } else if (!(o.theta >= 0.5 && o.theta <= 1.0)) {
    bad("NSCD: theta must be in [0.5, 1], got " + num(o.theta) +
        " (theta < 0.5 makes the Moreau–Jean scheme create energy)");
  }
  if (!(o.thickness > 0.0 && std::isfinite(o.thickness))) {
    bad("NSCD: thickness must be > 0 m, got " + num(o.thickness));
  }
  if (!(o.friction >= 0.0 && std::isfinite(o.friction))) {
    bad("NSCD: friction must be >= 0, got " + num(o.friction));
  }
  if (!(o.anticipation_distance >= 0.0 && std::isfinite(o.anticipation_distance))) {
    bad("NSCD: anticipation_distance must be >= 0 m, got " + num(o.anticipation_distance));
  }
  if (!(o.reference_face_tolerance >= 0.0)) bad("NSCD: reference_face_tolerance must be >= 0");
  if (!(o.overlap_correction >= 0.0 && o.overlap_correction <= 1.0)) {
    bad("NSCD: overlap_correction must be in [0, 1], got " + num(o.overlap_correction));
  }
  if (!(o.overlap_slop >= 0.0 && std::isfinite(o.overlap_slop))) {
    bad("NSCD: overlap_slop must be >= 0 m, got " + num(o.overlap_slop));
  }
  if (!(o.interface_drift_correction >= 0.0 && o.interface_drift_correction <= 1.0)) {
    bad("NSCD: interface_drift_correction must be in [0, 1], got " +
        num(o.interface_drift_correction));
  }
  if (!finite(o.gravity)) bad("NSCD: gravity is not finite");
  validate(o.nlgs);
}

World::World(const WorldOptions& options) : options_(options), broad_phase_(options.broad_phase) {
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
  inv_mass_.push_back(m.inv);
  const BodyVelocity v{def.kind == BodyKind::fixed ? 0.0 : def.velocity.x,
                       def.kind == BodyKind::fixed ? 0.0 : def.velocity.y,
                       def.kind == BodyKind::fixed ? 0.0 : def.angular_velocity};
  velocity_.push_back(v);
  imposed_.push_back(v);
  applied_force_.push_back({});
  applied_torque_.push_back(0.0);
  const auto index = static_cast<std::uint32_t>(position_.size() - 1);
  broad_phase_.add(polygon_box(polygon_.back(), transform(index)));
  return index;
}

std::uint32_t World::add_interface(const InterfaceDef& def) {
  const std::string who = "interface " + std::to_string(interfaces_.size());
  const double area = detail::checked_interface_area(
      def, body_count(), [this](std::uint32_t b) { return kind_[b]; }, options_.thickness,
      interface_by_pair_, who);
  interfaces_.push_back(
      detail::make_glued_interface(def, transform(def.body_a), transform(def.body_b), area));
  const auto index = static_cast<std::uint32_t>(interfaces_.size() - 1);
  detail::insert_interface(interface_by_pair_, def.body_a, def.body_b, index);
  return index;
}

std::int64_t World::interface_of(std::uint32_t a, std::uint32_t b) const {
  return detail::find_interface(interface_by_pair_, a, b);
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

StepReport World::step() {
  StepReport report;
  report.step = step_;
  Profile& prof = report.profile;
  const Clock::time_point begin = Clock::now();
  Clock::time_point clock = begin;
  const double h = options_.dt;
  const double theta = options_.theta;
  const std::size_t n = body_count();

  // Stage 1 — free velocity v_free = v- + h M^-1 F, and the predicted configuration
  // q_m = q- + h (1 - theta) v- on which contacts are detected.
  v_begin_.assign(velocity_.begin(), velocity_.end());
  predicted_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    BodyVelocity& v = velocity_[i];
    switch (kind_[i]) {
    case BodyKind::dynamic: {
      const Vec2 f = applied_force_[i] + mass_[i] * options_.gravity;
      detail::add_free_velocity(v, inv_mass_[i], f, applied_torque_[i], h);
      break;
    }
    case BodyKind::imposed_velocity:
      v = imposed_[i];
      v_begin_[i] = imposed_[i];
      break;
    case BodyKind::fixed: break;
    }
    predicted_[i] = detail::predicted_transform(position_[i], angle_[i], v_begin_[i], h, theta);
  }
  lap(clock, prof.free_velocity);

  // Stage 2 — broad phase on the predicted configuration.
  broad_phase_stage(predicted_);
  lap(clock, prof.broad_phase);

  // Stage 3 — narrow phase: manifolds of candidate pairs, minus intact glued pairs.
  narrow_phase_stage(predicted_);
  lap(clock, prof.narrow_phase);

  // Stage 4 — prepare: rows of intact interfaces then contact points (arms, W, bias).
  prepare_stage(predicted_);
  lap(clock, prof.prepare);

  // Stage 5 — warm start from the previous step's impulses.
  warm_start_stage();
  lap(clock, prof.warm_start);

  // Stage 6 — iterate: NLGS on the Signorini–Coulomb and bilateral rows.
  report.solve = solve_nlgs(rows_, velocity_, inv_mass_, options_.nlgs);
  lap(clock, prof.iterate);

  // Stage 7 — integrate q+ = q- + h ((1 - theta) v- + theta v+); stop on non-finite state.
  integrate_stage(v_begin_);
  lap(clock, prof.integrate);

  // Stage 8 — update damage with this step's interface forces; fractures at the step's end.
  {
    // Interface rows come first, in the order of the intact interfaces.
    std::size_t row = 0;
    for (GluedInterface& g : interfaces_) {
      if (!g.intact) continue;
      g.impulse_n = rows_[row].impulse_n;
      g.impulse_t = rows_[row].impulse_t;
      ++row;
    }
  }
  report.broken_this_step =
      update_interface_damage(interfaces_, h, options_.damage_update, step_, broken_);
  lap(clock, prof.update_damage);

  // Stage 9 — store contact impulses for the next warm start.
  store_impulses_stage();
  lap(clock, prof.store_impulses);

  report.contact_points = rows_.size() - interface_rows_;
  report.interface_rows = interface_rows_;
  prof.total = std::chrono::duration<double>(Clock::now() - begin).count();
  total_profile_ += prof;
  time_ += h;
  ++step_;
  return report;
}

void World::broad_phase_stage(std::span<const Transform> predicted) {
  const std::size_t n = body_count();
  boxes_.resize(n);
  displacement_.resize(n);
  const double margin = options_.anticipation_distance;
  for (std::size_t i = 0; i < n; ++i) {
    boxes_[i] = detail::widened_box(polygon_[i], predicted[i], margin);
    displacement_[i] = options_.dt * Vec2{velocity_[i].vx, velocity_[i].vy};
  }
  broad_phase_.update(boxes_, displacement_);
}

void World::narrow_phase_stage(std::span<const Transform> predicted) {
  keys_.clear();
  manifolds_.clear();
  const ManifoldOptions mo = detail::manifold_options(options_);
  for (const BodyPair& p : broad_phase_.pairs()) {
    if (kind_[p.first] != BodyKind::dynamic && kind_[p.second] != BodyKind::dynamic) continue;
    // Tight boxes first: the fat ones overlap far more often than the polygons.
    if (!overlaps(boxes_[p.first], boxes_[p.second])) continue;
    const std::int64_t glued = interface_of(p.first, p.second);
    if (glued >= 0 && interfaces_[static_cast<std::size_t>(glued)].intact) continue;
    const Manifold m = collide_polygons(polygon_[p.first], predicted[p.first],
                                        polygon_[p.second], predicted[p.second], mo);
    if (m.count == 0) continue;
    manifolds_.push_back(m);
    // One key per point; the manifold index is recovered from the running count.
    detail::append_contact_keys(keys_, p.first, p.second, m);
  }
}

void World::prepare_stage(std::span<const Transform> predicted) {
  const double h = options_.dt;
  const double h_theta = h * options_.theta;
  rows_.clear();
  // Intact interfaces: jump delta_m at the predicted configuration, bias delta_m / (h theta).
  interface_rows_ = 0;
  for (const GluedInterface& g : interfaces_) {
    if (!g.intact) continue;
    const Transform& xa = predicted[g.body_a];
    const Transform& xb = predicted[g.body_b];
    // A compliant interface's jump is its elastic opening (c/S) F: it enters in full. Only a
    // rigid interface's jump is drift, recovered at the rate beta.
    const double beta = g.compliance > 0.0 ? 1.0 : options_.interface_drift_correction;
    Vec2 point;
    ConstraintRow row = detail::interface_row(g, xa, xb, beta, h, h_theta, point);
    row.body_a = g.body_a;
    row.body_b = g.body_b;
    prepare_row(row, point - xa.p, point - xb.p, inv_mass_);
    rows_.push_back(row);
    ++interface_rows_;
  }
  // Contact points.
  std::size_t key = 0;
  for (const Manifold& m : manifolds_) {
    const std::uint64_t pk = keys_[key].pair;
    const auto a = static_cast<std::uint32_t>(pk >> 32);
    const auto b = static_cast<std::uint32_t>(pk & 0xffffffffu);
    const double mu = detail::contact_friction(interfaces_, interface_of(a, b), options_.friction);
    for (int k = 0; k < m.count; ++k, ++key) {
      ConstraintRow row = detail::contact_row(m, k, mu, h_theta, options_);
      row.body_a = a;
      row.body_b = b;
      prepare_row(row, m.points[k].point - predicted[a].p, m.points[k].point - predicted[b].p,
                  inv_mass_);
      rows_.push_back(row);
    }
  }
}

void World::warm_start_stage() {
  // Both key lists are sorted by pair (the broad phase reports sorted pairs).
  detail::warm_start_rows(options_.warm_start, std::span<ConstraintRow>(rows_), interface_rows_,
                          keys_, previous_, velocity_, inv_mass_);
}

void World::integrate_stage(std::span<const BodyVelocity> v_begin) {
  const double h = options_.dt;
  const double theta = options_.theta;
  for (std::size_t i = 0; i < body_count(); ++i) {
    if (kind_[i] == BodyKind::fixed) continue;
    const BodyVelocity& b = velocity_[i];
    if (!detail::integrate_pose(position_[i], angle_[i], v_begin[i], b, h, theta)) {
      throw std::runtime_error("NSCD: non-finite state at step " + std::to_string(step_) +
                               " (t = " + num(time_) + " s) in body " + std::to_string(i) +
                               ": x = (" + num(position_[i].x) + ", " + num(position_[i].y) +
                               "), v = (" + num(b.vx) + ", " + num(b.vy) + ", " + num(b.w) +
                               ")");
    }
  }
}

void World::store_impulses_stage() {
  detail::store_contact_impulses(keys_, std::span<const ConstraintRow>(rows_), interface_rows_,
                                 previous_);
}

std::vector<ContactPoint> World::contacts() const {
  std::vector<ContactPoint> out;
  const double inv_h = 1.0 / options_.dt;
  std::size_t r = interface_rows_;
  for (const Manifold& m : manifolds_) {
    for (int k = 0; k < m.count; ++k, ++r) {
      const ConstraintRow& row = rows_[r];
      out.push_back({row.body_a, row.body_b, m.points[k].point, row.normal, m.points[k].gap,
                     row.impulse_n * inv_h, row.impulse_t * inv_h});
    }
  }
  return out;
}

Vec2 World::constraint_force_on(std::uint32_t body) const {
  Vec2 f;
  for (const ConstraintRow& r : rows_) {
    const Vec2 p = detail::row_impulse(r);
    if (r.body_b == body) f = f + p;
    if (r.body_a == body) f = f - p;
  }
  return (1.0 / options_.dt) * f;
}

World::InterfaceResidual World::interface_residual() const {
  InterfaceResidual out;
  if (interface_rows_ == 0) return out;
  double sum = 0.0;
  for (std::size_t k = 0; k < interface_rows_; ++k) {
    const ConstraintRow& r = rows_[k];
    const Vec2 u = local_velocity(r, velocity_);
    const double en = u.x + r.bias_n + r.compliance * r.impulse_n;
    const double et = u.y + r.bias_t + r.compliance * r.impulse_t;
    const double e2 = en * en + et * et;
    sum += e2;
    out.max = std::max(out.max, std::sqrt(e2));
  }
  out.rms = std::sqrt(sum / static_cast<double>(interface_rows_));
  return out;
}

double World::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < body_count(); ++i) {
    if (kind_[i] != BodyKind::dynamic) continue;
    e += detail::kinetic_energy(mass_[i], inertia_[i], velocity_[i]);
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
    h.mix(velocity_[i].vx);
    h.mix(velocity_[i].vy);
    h.mix(velocity_[i].w);
  }
  return h.value();
}

} // namespace fracture::solver
