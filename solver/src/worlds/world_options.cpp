#include "fracture/solver/worlds/world_options.hpp"

#include <cmath>
#include <string>

#include "checks.hpp"

namespace fracture::solver {

using detail::bad;
using detail::finite;
using detail::num;

ContactSolverKind parse_contact_solver(std::string_view name) {
  if (name == "nlgs") return ContactSolverKind::nlgs;
  if (name == "newton") return ContactSolverKind::newton;
  bad("contact solver must be 'nlgs' or 'newton', got '" + std::string(name) + "'");
}

GapClosure parse_gap_closure(std::string_view name) {
  if (name == "end_of_step") return GapClosure::end_of_step;
  if (name == "next_prediction") return GapClosure::next_prediction;
  bad("gap closure must be 'end_of_step' or 'next_prediction', got '" + std::string(name) + "'");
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
  if (!(o.overlap_projection >= 0.0 && o.overlap_projection <= 1.0)) {
    bad("NSCD: overlap_projection must be in [0, 1], got " + num(o.overlap_projection));
  }
  if (o.redetections < 0) {
    bad("NSCD: redetections must be >= 0, got " + std::to_string(o.redetections));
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
  if (o.contact_solver == ContactSolverKind::newton) validate(o.newton);
  if (o.newton_backoff_steps < 0) {
    bad("NSCD: newton_backoff_steps must be >= 0, got " + std::to_string(o.newton_backoff_steps));
  }
}

ContactSettings contact_settings(const WorldOptions& o) {
  ContactSettings s;
  s.dt = o.dt;
  s.theta = o.theta;
  s.friction = o.friction;
  s.anticipation_distance = o.anticipation_distance;
  s.reference_face_tolerance = o.reference_face_tolerance;
  s.overlap_correction = o.overlap_correction;
  s.overlap_slop = o.overlap_slop;
  s.gap_at_next_prediction = o.gap_closure == GapClosure::next_prediction;
  return s;
}

} // namespace fracture::solver
