#include "step_common.hpp"

#include "fracture/solver/contact/contact_residual.hpp"

#include <stdexcept>

namespace fracture::solver::detail {

CentredPolygon checked_body_polygon(const BodyDef& def, const std::string& who) {
  CentredPolygon cp;
  try {
    cp = make_convex_polygon(def.vertices);
  } catch (const std::invalid_argument& e) {
    bad(who + ": " + e.what());
  }
  if (!finite(def.velocity) || !std::isfinite(def.angular_velocity) || !std::isfinite(def.angle)) {
    bad(who + ": initial velocity or angle is not finite");
  }
  return cp;
}

BodyMass checked_body_mass(const BodyDef& def, const MassProperties& shape, double thickness,
                           const std::string& who) {
  BodyMass out;
  if (def.kind != BodyKind::dynamic) return out;
  if (!(def.density > 0.0 && std::isfinite(def.density))) {
    bad(who + ": density must be > 0 kg/m^3, got " + num(def.density));
  }
  out.mass = def.density * shape.area * thickness;
  out.inertia = def.density * shape.polar_area_moment * thickness;
  if (!(out.mass > 0.0 && out.inertia > 0.0 && std::isfinite(out.mass) &&
        std::isfinite(1.0 / out.inertia))) {
    bad(who + ": mass " + num(out.mass) + " kg or inertia " + num(out.inertia) +
        " kg m^2 is not positive and finite");
  }
  out.inv = {1.0 / out.mass, 1.0 / out.inertia};
  return out;
}

GluedInterface make_glued_interface(const InterfaceDef& def, const Transform& xa,
                                    const Transform& xb, double area) {
  GluedInterface g;
  g.body_a = def.body_a;
  g.body_b = def.body_b;
  g.anchor_a = apply_inverse(xa, def.point);
  g.anchor_b = apply_inverse(xb, def.point);
  g.normal_a = inverse_rotate(xa.q, def.normal);
  g.area = area;
  g.compliance = def.compliance;
  g.material = def.material;
  g.damage = def.damage;
  g.unbreakable = def.unbreakable;
  return g;
}

void check_imposed_velocity(std::uint32_t body, bool velocity_driven, Vec2 v, double w) {
  if (!velocity_driven) {
    bad("set_imposed_velocity: body " + std::to_string(body) + " is not velocity-driven");
  }
  if (!finite(v) || !std::isfinite(w)) bad("set_imposed_velocity: velocity is not finite");
}

NlgsReport solve_contact_problem(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
                                 std::span<const InverseMass> inv, const WorldOptions& options,
                                 NewtonBackoff& backoff, std::vector<double>& selection_start,
                                 NewtonPatternCache& pattern, ContactSolveReport& contact) {
  contact = {};
  contact.solver = options.contact_solver;
  NlgsReport out;
  const bool newton_asked = options.contact_solver == ContactSolverKind::newton;
  contact.newton_skipped =
      newton_asked && options.newton_backoff_steps > 0 && backoff.skip_this_solve();
  if (!newton_asked || contact.newton_skipped) {
    out = solve_nlgs(rows, v, inv, options.nlgs);
    contact.residual = contact_residual(rows, v).relative;
    return out;
  }
  NewtonContactOptions newton = options.newton;
  newton.fallback = options.nlgs;
  newton.selection_multipliers = &selection_start;
  newton.pattern_cache = &pattern;
  const NewtonContactReport r = solve_newton_contact(rows, v, inv, newton);
  contact.fell_back = r.fell_back;
  contact.failure = r.failure;
  contact.newton_iterations = r.iterations;
  contact.factorizations = r.factorizations;
  contact.selected = r.selected;
  contact.residual = r.residual;
  // Only a failed attempt's time: a converged attempt (its selection included) is the answer.
  contact.failed_attempt_seconds = r.fell_back ? r.attempt_seconds : 0.0;
  if (options.newton_backoff_steps > 0) backoff.record(r.fell_back, options.newton_backoff_steps);
  if (r.fell_back) return r.nlgs;
  out.iterations = r.iterations;
  out.converged = r.converged;
  return out;
}

void check_applied_force(std::uint32_t body, bool dynamic, Vec2 force, double torque) {
  if (!dynamic) bad("set_applied_force: body " + std::to_string(body) + " is not dynamic");
  if (!finite(force) || !std::isfinite(torque)) bad("set_applied_force: force is not finite");
}

void save_interfaces(StateWriter& out, std::span<const GluedInterface> interfaces) {
  out.tag("interfaces");
  out.size(interfaces.size());
  for (const GluedInterface& g : interfaces) {
    out.u64(body_pair_key(g.body_a, g.body_b));
    out.f64(g.damage);
    out.boolean(g.intact);
    out.f64(g.impulse_n);
    out.f64(g.impulse_t);
    out.i64(g.broken_at_step);
    out.f64(g.critical_damage);
    out.f64(g.fracture_time);
    out.f64(g.broken_at_time);
  }
}

void restore_interfaces(StateReader& in, std::span<GluedInterface> interfaces) {
  in.tag("interfaces");
  in.expect_size(interfaces.size(), "interface");
  for (std::size_t k = 0; k < interfaces.size(); ++k) {
    GluedInterface& g = interfaces[k];
    if (in.u64() != body_pair_key(g.body_a, g.body_b)) {
      throw StateError("state: interface " + std::to_string(k) +
                       " joins other bodies than in this world");
    }
    g.damage = in.f64();
    g.intact = in.boolean();
    g.impulse_n = in.f64();
    g.impulse_t = in.f64();
    g.broken_at_step = in.i64();
    g.critical_damage = in.f64();
    g.fracture_time = in.f64();
    g.broken_at_time = in.f64();
  }
}

namespace {

std::uint64_t definition_hash(std::span<const Polygon> polygons, std::span<const double> masses,
                              std::span<const GluedInterface> interfaces, const WorldOptions& o) {
  StateHash h;
  for (std::size_t b = 0; b < polygons.size(); ++b) {
    for (const Vec2& v : polygons[b].vertices) {
      h.mix(v.x);
      h.mix(v.y);
    }
    h.mix(masses[b]);
  }
  for (const GluedInterface& g : interfaces) {
    for (double x : {g.anchor_a.x, g.anchor_a.y, g.anchor_b.x, g.anchor_b.y, g.normal_a.x,
                     g.normal_a.y, g.area, g.compliance, g.material.sigma0, g.material.r,
                     g.material.m, g.material.eta, g.material.mu}) {
      h.mix(x);
    }
  }
  for (double x : {o.dt, o.theta, o.gravity.x, o.gravity.y, o.friction, o.thickness}) {
    h.mix(x);
  }
  return h.value();
}

} // namespace

void save_definition(StateWriter& out, std::span<const BodyKind> kinds,
                     std::span<const Polygon> polygons, std::span<const double> masses,
                     std::span<const GluedInterface> interfaces, const WorldOptions& options) {
  out.tag("definition");
  out.size(kinds.size());
  for (BodyKind k : kinds) out.u64(static_cast<std::uint64_t>(k));
  out.u64(definition_hash(polygons, masses, interfaces, options));
}

void restore_definition(StateReader& in, std::span<const BodyKind> kinds,
                        std::span<const Polygon> polygons, std::span<const double> masses,
                        std::span<const GluedInterface> interfaces, const WorldOptions& options) {
  in.tag("definition");
  in.expect_size(kinds.size(), "body");
  for (std::size_t b = 0; b < kinds.size(); ++b) {
    if (in.u64() != static_cast<std::uint64_t>(kinds[b])) {
      throw StateError("state: body " + std::to_string(b) + " is of another kind in this world");
    }
  }
  if (in.u64() != definition_hash(polygons, masses, interfaces, options)) {
    throw StateError("state: saved from a world with other bodies, interfaces or options (an "
                     "edited scene or sample)");
  }
}

void save_indices(StateWriter& out, std::span<const std::uint32_t> list) {
  out.size(list.size());
  for (std::uint32_t i : list) out.u64(i);
}

std::vector<std::uint32_t> restore_indices(StateReader& in, std::size_t bound, const char* what) {
  const std::size_t n = in.size(std::min(bound, in.left() / 8), what);
  std::vector<std::uint32_t> list(n);
  for (std::uint32_t& i : list) {
    const std::uint64_t x = in.u64();
    if (x >= bound) {
      throw StateError(std::string("state: ") + what + " index " + std::to_string(x) +
                       ", the world has " + std::to_string(bound));
    }
    i = static_cast<std::uint32_t>(x);
  }
  return list;
}

void save_velocities(StateWriter& out, std::span<const BodyVelocity> v) {
  out.size(v.size());
  for (const BodyVelocity& x : v) {
    out.f64(x.vx);
    out.f64(x.vy);
    out.f64(x.w);
  }
}

std::vector<BodyVelocity> restore_velocities(StateReader& in, std::size_t count) {
  in.expect_size(count, "velocity");
  std::vector<BodyVelocity> v(count);
  for (BodyVelocity& x : v) {
    x.vx = in.f64();
    x.vy = in.f64();
    x.w = in.f64();
  }
  return v;
}

void check_substeps(int substeps) {
  if (substeps < 1 || substeps > kMaxSubsteps) {
    bad("step: substeps must be in [1, " + std::to_string(kMaxSubsteps) + "], got " +
        std::to_string(substeps));
  }
}

} // namespace fracture::solver::detail
