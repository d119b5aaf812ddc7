#include "fracture/solver/contact/overlap_projection.hpp"

#include <algorithm>
#include <cmath>

namespace fracture::solver {

namespace {

// The rows a projection whose deepest excess is `deficit` can touch: contacts closer than a few
// times that (a body moved by about the deficit cannot close a wider gap), and every interface.
constexpr double kReach = 4.0;

// A contact row's linearised end-of-step gap g+ = gap(q_m) + h theta u_n(v+), m.
double end_gap(const ConstraintRow& row, const RowSite& site, std::span<const BodyVelocity> v,
               double h_theta) {
  return site.gap + h_theta * local_velocity(row, v).x;
}

// The rows that take part and their bounds H^T dq >= bound (m): a contact with room c = g+ +
// slop may close by c if c >= 0, and must open by fraction |c| if c < 0; interfaces are held.
void select_rows(std::span<const ConstraintRow> rows, std::span<const RowSite> sites,
                 std::span<const BodyVelocity> velocity, const OverlapProjectionSettings& s,
                 double reach, OverlapProjectionScratch& scratch) {
  const double h_theta = s.dt * s.theta;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ConstraintRow& row = rows[k];
    if (row.kind == RowKind::contact) {
      if (!(row.w_nn > 0.0)) continue;
      const double room = end_gap(row, sites[k], velocity, h_theta) + s.slop;
      if (room >= reach) continue;
      scratch.rows.push_back(k);
      scratch.bound.push_back(room >= 0.0 ? -room : -s.fraction * room);
    } else {
      scratch.rows.push_back(k);
      scratch.bound.push_back(0.0);
    }
    scratch.impulse.push_back({});
  }
}

// One projected Gauss–Seidel sweep over the rows that take part; returns its largest row
// correction, m.
double sweep(std::span<const ConstraintRow> rows, std::span<const InverseMass> inv_mass,
             OverlapProjectionScratch& scratch) {
  BodyVelocity* moved = scratch.moved.data();
  const InverseMass* inv = inv_mass.data();
  double largest = 0.0;
  for (std::size_t i = 0; i < scratch.rows.size(); ++i) {
    const ConstraintRow& row = rows[scratch.rows[i]];
    const Vec2 u = detail::relative_velocity(row, moved); // relative displacement, m
    Vec2& p = scratch.impulse[i];
    if (row.kind == RowKind::contact) {
      const double next = std::max(p.x + (scratch.bound[i] - u.x) / row.w_nn, 0.0);
      const double dp = next - p.x;
      if (dp == 0.0) continue;
      p.x = next;
      detail::apply_delta(row, dp, 0.0, moved, inv);
      largest = std::max(largest, std::abs(dp) * row.w_nn);
    } else {
      // Both components held: dp = -W_kk^-1 u (the rigid block, without the compliance).
      const double det = row.w_nn * row.w_tt - row.w_nt * row.w_nt;
      if (!(det > 0.0)) continue;
      const double dn = -(row.w_tt * u.x - row.w_nt * u.y) / det;
      const double dt = -(row.w_nn * u.y - row.w_nt * u.x) / det;
      p.x += dn;
      p.y += dt;
      detail::apply_delta(row, dn, dt, moved, inv);
      largest = std::max(largest, std::hypot(u.x, u.y));
    }
  }
  return largest;
}

} // namespace

OverlapProjectionReport
project_overlaps(std::span<const ConstraintRow> rows, std::span<const RowSite> sites,
                 std::span<const BodyVelocity> velocity, std::span<const InverseMass> inv_mass,
                 const OverlapProjectionSettings& s, OverlapProjectionScratch& scratch) {
  OverlapProjectionReport report;
  scratch.moved.assign(velocity.size(), BodyVelocity{});
  scratch.rows.clear();
  scratch.bound.clear();
  scratch.impulse.clear();
  const double h_theta = s.dt * s.theta;

  double deficit = 0.0; // deepest excess over the slop, m
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].kind != RowKind::contact) continue;
    const double g = end_gap(rows[k], sites[k], velocity, h_theta);
    report.deepest_before = std::max(report.deepest_before, -g);
    deficit = std::max(deficit, -(g + s.slop));
  }
  report.deepest_after = report.deepest_before;
  if (!(deficit > 0.0)) return report;
  report.ran = true;

  select_rows(rows, sites, velocity, s, kReach * deficit, scratch);
  report.rows = scratch.rows.size();
  report.converged = false;
  while (report.sweeps < s.max_sweeps) {
    ++report.sweeps;
    if (sweep(rows, inv_mass, scratch) < s.tolerance) {
      report.converged = true;
      break;
    }
  }

  report.deepest_after = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].kind != RowKind::contact) continue;
    const double g = end_gap(rows[k], sites[k], velocity, h_theta) +
                     detail::relative_velocity(rows[k], scratch.moved.data()).x;
    report.deepest_after = std::max(report.deepest_after, -g);
  }
  for (const BodyVelocity& d : scratch.moved) {
    report.largest_move = std::max(report.largest_move, std::hypot(d.vx, d.vy));
  }
  return report;
}

} // namespace fracture::solver
