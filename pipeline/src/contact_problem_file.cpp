#include "fracture/pipeline/contact_problem_file.hpp"

#include <stdexcept>

namespace fracture::pipeline {

void write_contact_problem(const std::filesystem::path& run_dir, const std::string& name,
                           const solver::LocalProblem& p, const std::string& title,
                           const std::string& solved_by) {
  output::FclibLocal f = fclib_of(p);
  f.title = title;
  f.description = "local 2D frictional contact problem U = W r + q of one Moreau-Jean step; "
                  "r: impulses (N s), U: formal local velocities (m/s), normal component first";
  f.math_info =
      "W = H^T M^-1 H positive semi-definite (hyperstatic packings: rank-deficient); "
      "solution from " +
      solved_by +
      (p.joint_rows > 0 ? "; " + std::to_string(p.joint_rows) +
                              " joint rows left out, their impulses frozen in q"
                        : "") +
      (p.velocity_form_missing.empty() ? "" : "; no /fracture_rows: " + p.velocity_form_missing);
  const std::filesystem::path dir = run_dir / "contact_problems";
  std::filesystem::create_directories(dir);
  output::write_fclib_local(dir / (name + ".hdf5"), f);
}

output::FclibLocal fclib_of(const solver::LocalProblem& p) {
  output::FclibLocal f;
  f.contacts = static_cast<int>(p.contacts);
  f.column_start = p.column_start;
  f.row_index = p.row_index;
  f.value = p.value;
  f.q = p.q;
  f.mu = p.mu;
  f.guess_r = p.guess;
  f.solution_r = p.r;
  f.solution_u = p.u;
  if (p.rows.empty() && p.inverse_mass.empty()) return f;
  output::FclibRows r;
  const std::size_t n = p.rows.size();
  for (auto& field : r.row) field.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const solver::ConstraintRow& row = p.rows[k];
    r.body_a.push_back(row.body_a);
    r.body_b.push_back(row.body_b);
    r.kind.push_back(row.kind == solver::RowKind::interface ? 1 : 0);
    const solver::Vec2 start =
        k < p.row_start.size() ? p.row_start[k] : solver::Vec2{row.impulse_n, row.impulse_t};
    const double values[] = {row.normal.x, row.normal.y, row.ra_n,      row.ra_t,
                             row.rb_n,     row.rb_t,     row.w_nn,      row.w_nt,
                             row.w_tt,     row.inv_nn,   row.inv_nt,    row.inv_tt,
                             row.bias_n,   row.bias_t,   row.friction,  row.compliance,
                             start.x,      start.y,      row.impulse_n, row.impulse_t};
    static_assert(std::size(values) == output::kFclibRowFields.size());
    for (std::size_t c = 0; c < r.row.size(); ++c) r.row[c][k] = values[c];
  }
  for (std::size_t b = 0; b < p.inverse_mass.size(); ++b) {
    const solver::BodyVelocity v =
        b < p.free_velocity.size() ? p.free_velocity[b] : solver::BodyVelocity{};
    const double values[] = {p.inverse_mass[b].mass, p.inverse_mass[b].inertia, v.vx, v.vy, v.w};
    static_assert(std::size(values) == output::kFclibBodyFields.size());
    for (std::size_t c = 0; c < r.body.size(); ++c) r.body[c].push_back(values[c]);
  }
  f.rows = std::move(r);
  return f;
}

RowProblem row_problem(const output::FclibLocal& f, const std::filesystem::path& path) {
  if (!f.rows) {
    throw std::runtime_error("FCLib file " + path.string() +
                             ": no /fracture_rows group (only the local form W, q, mu): our "
                             "solvers need the rows and body masses; re-export it with this "
                             "version of fracture");
  }
  const output::FclibRows& r = *f.rows;
  RowProblem p;
  p.rows.resize(r.rows());
  p.solution.resize(r.rows());
  for (std::size_t k = 0; k < r.rows(); ++k) {
    solver::ConstraintRow& row = p.rows[k];
    const auto at = [&](std::size_t c) { return r.row[c][k]; };
    row.body_a = static_cast<std::uint32_t>(r.body_a[k]);
    row.body_b = static_cast<std::uint32_t>(r.body_b[k]);
    row.kind = r.kind[k] == 1 ? solver::RowKind::interface : solver::RowKind::contact;
    p.interface_rows += r.kind[k] == 1 ? 1 : 0;
    row.normal = {at(0), at(1)};
    row.ra_n = at(2);
    row.ra_t = at(3);
    row.rb_n = at(4);
    row.rb_t = at(5);
    row.w_nn = at(6);
    row.w_nt = at(7);
    row.w_tt = at(8);
    row.inv_nn = at(9);
    row.inv_nt = at(10);
    row.inv_tt = at(11);
    row.bias_n = at(12);
    row.bias_t = at(13);
    row.friction = at(14);
    row.compliance = at(15);
    row.impulse_n = at(16);
    row.impulse_t = at(17);
    p.solution[k] = {at(18), at(19)};
  }
  for (std::size_t b = 0; b < r.bodies(); ++b) {
    p.inv.push_back({r.body[0][b], r.body[1][b]});
    p.v.push_back({r.body[2][b], r.body[3][b], r.body[4][b]});
  }
  solver::apply_impulses(p.rows, p.v, p.inv);
  return p;
}

RowProblem at_solution(RowProblem p) {
  // Back to v_free, then the solution's impulses applied.
  std::vector<solver::ConstraintRow> undo = p.rows;
  for (solver::ConstraintRow& row : undo) {
    row.impulse_n = -row.impulse_n;
    row.impulse_t = -row.impulse_t;
  }
  solver::apply_impulses(undo, p.v, p.inv);
  for (std::size_t k = 0; k < p.rows.size(); ++k) {
    p.rows[k].impulse_n = p.solution[k].x;
    p.rows[k].impulse_t = p.solution[k].y;
  }
  solver::apply_impulses(p.rows, p.v, p.inv);
  return p;
}

} // namespace fracture::pipeline
