#include "fracture/solver/nscd.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace fracture::solver {
namespace {

using Clock = std::chrono::steady_clock;

// Adds the seconds since `start` to `slot` and restarts the clock.
inline void lap(Clock::time_point& start, double& slot) {
  const Clock::time_point now = Clock::now();
  slot += std::chrono::duration<double>(now - start).count();
  start = now;
}

inline std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

bool finite(Vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

// Shortest text that reads back as the same double ("0.3", not "0.29999999999999999").
std::string num(double x) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, x).ptr;
  return std::string(buffer, end);
}

} // namespace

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
  CentredPolygon cp;
  try {
    cp = make_convex_polygon(def.vertices);
  } catch (const std::invalid_argument& e) {
    bad(who + ": " + e.what());
  }
  if (!finite(def.velocity) || !std::isfinite(def.angular_velocity) ||
      !std::isfinite(def.angle)) {
    bad(who + ": initial velocity or angle is not finite");
  }
  double mass = 0.0, inertia = 0.0;
  InverseMass inv;
  if (def.kind == BodyKind::dynamic) {
    if (!(def.density > 0.0 && std::isfinite(def.density))) {
      bad(who + ": density must be > 0 kg/m^3, got " + num(def.density));
    }
    mass = def.density * cp.mass.area * options_.thickness;
    inertia = def.density * cp.mass.polar_area_moment * options_.thickness;
    if (!(mass > 0.0 && inertia > 0.0 && std::isfinite(mass) && std::isfinite(1.0 / inertia))) {
      bad(who + ": mass " + num(mass) + " kg or inertia " + num(inertia) +
          " kg m^2 is not positive and finite");
    }
    inv = {1.0 / mass, 1.0 / inertia};
  }
  // Apply the initial rotation about the centroid to the body-frame polygon: the body frame
  // is the input frame translated to the centroid; `angle` rotates it.
  position_.push_back(cp.centroid);
  angle_.push_back(def.angle);
  polygon_.push_back(std::move(cp.polygon));
  kind_.push_back(def.kind);
  mass_.push_back(mass);
  inertia_.push_back(inertia);
  inv_mass_.push_back(inv);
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
  const std::size_t n = body_count();
  if (def.body_a >= n || def.body_b >= n || def.body_a == def.body_b) {
    bad(who + ": bodies " + std::to_string(def.body_a) + ", " + std::to_string(def.body_b) +
        " are not two distinct existing bodies");
  }
  if (kind_[def.body_a] != BodyKind::dynamic && kind_[def.body_b] != BodyKind::dynamic) {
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
  const double area = def.length * options_.thickness;
  try {
    law::validate(def.material, area, def.damage);
  } catch (const std::invalid_argument& e) {
    bad(who + ": " + e.what());
  }
  if (interface_of(def.body_a, def.body_b) >= 0) bad(who + ": the two bodies are already glued");

  GluedInterface g;
  g.body_a = def.body_a;
  g.body_b = def.body_b;
  const Transform xa = transform(def.body_a);
  const Transform xb = transform(def.body_b);
  g.anchor_a = apply_inverse(xa, def.point);
  g.anchor_b = apply_inverse(xb, def.point);
  g.normal_a = inverse_rotate(xa.q, def.normal);
  g.area = area;
  g.compliance = def.compliance;
  g.material = def.material;
  g.damage = def.damage;
  interfaces_.push_back(g);
  const auto index = static_cast<std::uint32_t>(interfaces_.size() - 1);
  const auto key = pair_key(def.body_a, def.body_b);
  interface_by_pair_.insert(
      std::lower_bound(interface_by_pair_.begin(), interface_by_pair_.end(),
                       std::make_pair(key, 0u)),
      {key, index});
  return index;
}

std::int64_t World::interface_of(std::uint32_t a, std::uint32_t b) const {
  const auto key = pair_key(a, b);
  const auto it = std::lower_bound(interface_by_pair_.begin(), interface_by_pair_.end(),
                                   std::make_pair(key, 0u));
  if (it != interface_by_pair_.end() && it->first == key) return it->second;
  return -1;
}

void World::set_imposed_velocity(std::uint32_t body, Vec2 v, double w) {
  if (body >= body_count() || kind_[body] != BodyKind::imposed_velocity) {
    bad("set_imposed_velocity: body " + std::to_string(body) + " is not velocity-driven");
  }
  if (!finite(v) || !std::isfinite(w)) bad("set_imposed_velocity: velocity is not finite");
  imposed_[body] = {v.x, v.y, w};
}

void World::set_applied_force(std::uint32_t body, Vec2 f, double torque) {
  if (body >= body_count() || kind_[body] != BodyKind::dynamic) {
    bad("set_applied_force: body " + std::to_string(body) + " is not dynamic");
  }
  if (!finite(f) || !std::isfinite(torque)) bad("set_applied_force: force is not finite");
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
      v.vx += h * inv_mass_[i].mass * f.x;
      v.vy += h * inv_mass_[i].mass * f.y;
      v.w += h * inv_mass_[i].inertia * applied_torque_[i];
      break;
    }
    case BodyKind::imposed_velocity:
      v = imposed_[i];
      v_begin_[i] = imposed_[i];
      break;
    case BodyKind::fixed: break;
    }
    const BodyVelocity& v0 = v_begin_[i];
    const double s = h * (1.0 - theta);
    predicted_[i] = {position_[i] + s * Vec2{v0.vx, v0.vy},
                     Rotation::from_angle(angle_[i] + s * v0.w)};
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
    Aabb b = polygon_box(polygon_[i], predicted[i]);
    b.lower = b.lower - Vec2{margin, margin};
    b.upper = b.upper + Vec2{margin, margin};
    boxes_[i] = b;
    displacement_[i] = options_.dt * Vec2{velocity_[i].vx, velocity_[i].vy};
  }
  broad_phase_.update(boxes_, displacement_);
}

void World::narrow_phase_stage(std::span<const Transform> predicted) {
  keys_.clear();
  manifolds_.clear();
  ManifoldOptions mo;
  mo.anticipation_distance = options_.anticipation_distance;
  mo.reference_face_tolerance = options_.reference_face_tolerance;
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
    for (int k = 0; k < m.count; ++k) {
      keys_.push_back({pair_key(p.first, p.second), m.points[k].feature, 0.0, 0.0});
    }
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
    const Vec2 pa = apply(xa, g.anchor_a);
    const Vec2 pb = apply(xb, g.anchor_b);
    const Vec2 point = 0.5 * (pa + pb);
    ConstraintRow row;
    row.kind = RowKind::interface;
    row.body_a = g.body_a;
    row.body_b = g.body_b;
    row.normal = rotate(xa.q, g.normal_a);
    const Vec2 jump = pb - pa;
    // A compliant interface's jump is its elastic opening (c/S) F: it enters in full. Only a
    // rigid interface's jump is drift, recovered at the rate beta.
    const double beta = g.compliance > 0.0 ? 1.0 : options_.interface_drift_correction;
    row.bias_n = beta * dot(jump, row.normal) / h_theta;
    row.bias_t = beta * dot(jump, perp(row.normal)) / h_theta;
    row.compliance = g.compliance / (g.area * h * h_theta);
    row.impulse_n = g.impulse_n;
    row.impulse_t = g.impulse_t;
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
    const std::int64_t glued = interface_of(a, b);
    const double mu = glued >= 0 ? interfaces_[static_cast<std::size_t>(glued)].material.mu
                                 : options_.friction;
    for (int k = 0; k < m.count; ++k, ++key) {
      ConstraintRow row;
      row.kind = RowKind::contact;
      row.body_a = a;
      row.body_b = b;
      row.normal = m.normal;
      row.friction = mu;
      row.bias_n = std::max(m.points[k].gap, 0.0) / h_theta;
      prepare_row(row, m.points[k].point - predicted[a].p, m.points[k].point - predicted[b].p,
                  inv_mass_);
      rows_.push_back(row);
    }
  }
}

void World::warm_start_stage() {
  if (!options_.warm_start) {
    for (ConstraintRow& r : rows_) r.impulse_n = r.impulse_t = 0.0;
    return;
  }
  // Both key lists are sorted by pair (the broad phase reports sorted pairs): merge-walk.
  std::size_t j = 0;
  for (std::size_t k = 0; k < keys_.size(); ++k) {
    const ContactKey& key = keys_[k];
    while (j < previous_.size() && previous_[j].pair < key.pair) ++j;
    ConstraintRow& row = rows_[interface_rows_ + k];
    for (std::size_t i = j; i < previous_.size() && previous_[i].pair == key.pair; ++i) {
      if (previous_[i].feature == key.feature) {
        row.impulse_n = previous_[i].impulse_n;
        row.impulse_t = previous_[i].impulse_t;
        break;
      }
    }
  }
  apply_impulses(rows_, velocity_, inv_mass_);
}

void World::integrate_stage(std::span<const BodyVelocity> v_begin) {
  const double h = options_.dt;
  const double theta = options_.theta;
  for (std::size_t i = 0; i < body_count(); ++i) {
    if (kind_[i] == BodyKind::fixed) continue;
    const BodyVelocity& a = v_begin[i];
    const BodyVelocity& b = velocity_[i];
    position_[i].x += h * ((1.0 - theta) * a.vx + theta * b.vx);
    position_[i].y += h * ((1.0 - theta) * a.vy + theta * b.vy);
    angle_[i] += h * ((1.0 - theta) * a.w + theta * b.w);
    if (!std::isfinite(position_[i].x) || !std::isfinite(position_[i].y) ||
        !std::isfinite(angle_[i]) || !std::isfinite(b.vx) || !std::isfinite(b.vy) ||
        !std::isfinite(b.w)) {
      throw std::runtime_error("NSCD: non-finite state at step " + std::to_string(step_) +
                               " (t = " + num(time_) + " s) in body " + std::to_string(i) +
                               ": x = (" + num(position_[i].x) + ", " + num(position_[i].y) +
                               "), v = (" + num(b.vx) + ", " + num(b.vy) + ", " + num(b.w) +
                               ")");
    }
  }
}

void World::store_impulses_stage() {
  for (std::size_t k = 0; k < keys_.size(); ++k) {
    keys_[k].impulse_n = rows_[interface_rows_ + k].impulse_n;
    keys_[k].impulse_t = rows_[interface_rows_ + k].impulse_t;
  }
  previous_.swap(keys_);
}

Vec2 World::constraint_force_on(std::uint32_t body) const {
  Vec2 f;
  for (const ConstraintRow& r : rows_) {
    const Vec2 p = r.impulse_n * r.normal + r.impulse_t * perp(r.normal);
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
    const BodyVelocity& v = velocity_[i];
    e += 0.5 * (mass_[i] * (v.vx * v.vx + v.vy * v.vy) + inertia_[i] * v.w * v.w);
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
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto mix = [&h](double x) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    for (int k = 0; k < 8; ++k) {
      h ^= (bits >> (8 * k)) & 0xffu;
      h *= 0x100000001b3ULL;
    }
  };
  for (std::size_t i = 0; i < body_count(); ++i) {
    mix(position_[i].x);
    mix(position_[i].y);
    mix(angle_[i]);
    mix(velocity_[i].vx);
    mix(velocity_[i].vy);
    mix(velocity_[i].w);
  }
  return h;
}

} // namespace fracture::solver
