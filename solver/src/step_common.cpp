#include "step_common.hpp"

#include "fracture/solver/contact_residual.hpp"

#include <charconv>
#include <stdexcept>

namespace fracture::solver::detail {

void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

std::string num(double x) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, x).ptr;
  return std::string(buffer, end);
}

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
                                 NewtonBackoff& backoff, ContactSolveReport& contact) {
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
  const NewtonContactReport r = solve_newton_contact(rows, v, inv, newton);
  contact.fell_back = r.fell_back;
  contact.failure = r.failure;
  contact.newton_iterations = r.iterations;
  contact.factorizations = r.factorizations;
  contact.selected = r.selected;
  contact.residual = r.residual;
  contact.failed_attempt_seconds = r.attempt_seconds;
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

} // namespace fracture::solver::detail
