#include "fracture/output/fclib_export.hpp"

#include <gtest/gtest.h>

// fclib.h declares C functions without an extern "C" guard of its own.
extern "C" {
#include <fclib.h>
}

#include <cmath>
#include <filesystem>
#include <vector>

#include "fracture/solver/contact_residual.hpp"
#include "fracture/solver/newton_contact.hpp"
#include "solver/contact_problems.hpp"

namespace fracture::output {
namespace {

using solver::testing::ContactProblem;

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / name).string();
}

// Dense copy of an FCLib compressed-column matrix.
std::vector<std::vector<double>> dense(const fclib_matrix& m) {
  std::vector<std::vector<double>> a(static_cast<std::size_t>(m.m),
                                     std::vector<double>(static_cast<std::size_t>(m.n), 0.0));
  EXPECT_EQ(m.nz, -1);
  for (int j = 0; j < m.n; ++j) {
    for (int p = m.p[j]; p < m.p[j + 1]; ++p) {
      a[static_cast<std::size_t>(m.i[p])][static_cast<std::size_t>(j)] += m.x[p];
    }
  }
  return a;
}

TEST(FclibExport, ContactProblemReadsBackWithTheSameResidual) {
  const solver::World world = solver::testing::boxes_in_a_box(3, 2, 1.0, 30);
  ContactProblem p = solver::testing::problem_of(world);
  std::vector<solver::Vec2> warm(p.rows.size());
  for (std::size_t k = 0; k < p.rows.size(); ++k) warm[k] = {p.rows[k].impulse_n, 0.0};
  const std::string path = temp_path("fracture_test_fclib_contacts.hdf5");
  write_fclib_local(path, p.rows, p.v, p.inv, warm, {"boxes", "3 x 2 boxes, mu = 1", "test"});

  fclib_local* problem = fclib_read_local(path.c_str());
  ASSERT_NE(problem, nullptr);
  const std::size_t m = p.rows.size();
  EXPECT_EQ(problem->spacedim, 2);
  ASSERT_EQ(problem->W->m, static_cast<int>(2 * m));
  EXPECT_EQ(problem->V, nullptr);
  const auto w = dense(*problem->W);
  fclib_solution* sol = fclib_read_solution(path.c_str());
  ASSERT_NE(sol, nullptr);
  int guesses = 0;
  fclib_solution* guess = fclib_read_guesses(path.c_str(), &guesses);
  ASSERT_EQ(guesses, 1);
  // The diagonal blocks are the rows' own W_kk; q is the free local velocity; r the impulses.
  const ContactProblem free = solver::testing::cold(p);
  double e2 = 0.0, r2 = 0.0, s2 = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const solver::ConstraintRow& row = p.rows[k];
    EXPECT_NEAR(w[2 * k][2 * k], row.w_nn, 1e-12 * row.w_nn);
    EXPECT_NEAR(w[2 * k + 1][2 * k + 1], row.w_tt, 1e-12 * row.w_nn);
    EXPECT_NEAR(w[2 * k][2 * k + 1], row.w_nt, 1e-12 * row.w_nn);
    const solver::Vec2 u0 = solver::local_velocity(free.rows[k], free.v);
    EXPECT_NEAR(problem->q[2 * k], u0.x + row.bias_n, 1e-12);
    EXPECT_NEAR(problem->q[2 * k + 1], u0.y + row.bias_t, 1e-12);
    EXPECT_EQ(problem->mu[k], row.friction);
    EXPECT_EQ(sol->r[2 * k], row.impulse_n);
    EXPECT_EQ(guess->r[2 * k], row.impulse_n);
    EXPECT_EQ(guess->r[2 * k + 1], 0.0);
    // Natural map from the file alone (same rho as contact_residual).
    double un = problem->q[2 * k], ut = problem->q[2 * k + 1];
    for (std::size_t l = 0; l < 2 * m; ++l) {
      un += w[2 * k][l] * sol->r[l];
      ut += w[2 * k + 1][l] * sol->r[l];
    }
    EXPECT_NEAR(un, sol->u[2 * k], 1e-12);
    const double rho = 2.0 / (w[2 * k][2 * k] + w[2 * k + 1][2 * k + 1]);
    const solver::Vec2 r{sol->r[2 * k], sol->r[2 * k + 1]};
    const solver::Vec2 e =
        r - solver::project_on_coulomb_cone(
                r - rho * solver::Vec2{un + problem->mu[k] * std::abs(ut), ut}, problem->mu[k]);
    e2 += solver::dot(e, e);
    r2 += solver::dot(r, r);
    const double u0n = un - row.w_nn * r.x - row.w_nt * r.y;
    const double u0t = ut - row.w_nt * r.x - row.w_tt * r.y;
    s2 += rho * rho * (u0n * u0n + u0t * u0t);
  }
  const double from_file = std::sqrt(e2) / std::max(std::sqrt(r2), std::sqrt(s2));
  const double from_rows = solver::contact_residual(p.rows, p.v).relative;
  EXPECT_GT(from_rows, 0.0);
  EXPECT_NEAR(from_file, from_rows, 1e-9 * from_rows + 1e-15);
  fclib_delete_solutions(sol, 1);
  fclib_delete_solutions(guess, guesses);
  fclib_delete_local(problem);
  std::filesystem::remove(path);
}

TEST(FclibExport, InterfaceRowsGoToTheMixedPart) {
  // Body 1 on the floor (contact), body 2 glued to body 1 (rigid interface), no gravity work:
  // just the algebra: V^T r + R lambda + s = 0 must hold at the exported answer.
  ContactProblem p;
  p.inv = {{0.0, 0.0}, {1.0, 6.0}, {2.0, 12.0}};
  p.v = {{}, {0.01, -0.02, 0.1}, {0.0, -0.03, -0.2}};
  solver::ConstraintRow c;
  c.body_b = 1;
  c.normal = {0.0, 1.0};
  c.friction = 0.5;
  solver::prepare_row(c, {}, {0.2, -0.5}, p.inv);
  solver::ConstraintRow g;
  g.body_a = 1;
  g.body_b = 2;
  g.kind = solver::RowKind::interface;
  g.normal = {0.0, 1.0};
  g.compliance = 0.3;
  solver::prepare_row(g, {0.1, 0.5}, {0.1, -0.25}, p.inv);
  p.rows = {c, g};
  solver::NewtonContactOptions o;
  o.tolerance = 1e-10;
  o.compliance = 1e-6;
  const auto rep = solver::solve_newton_contact(p.rows, p.v, p.inv, o);
  ASSERT_TRUE(rep.converged) << rep.failure;
  const std::string path = temp_path("fracture_test_fclib_mixed.hdf5");
  write_fclib_local(path, p.rows, p.v, p.inv, {}, {});
  fclib_local* problem = fclib_read_local(path.c_str());
  ASSERT_NE(problem, nullptr);
  ASSERT_NE(problem->V, nullptr);
  ASSERT_NE(problem->R, nullptr);
  fclib_solution* sol = fclib_read_solution(path.c_str());
  ASSERT_NE(sol, nullptr);
  ASSERT_NE(sol->l, nullptr);
  const auto v = dense(*problem->V);
  const auto r = dense(*problem->R);
  EXPECT_NEAR(r[0][0], p.rows[1].w_nn + 0.3, 1e-12);
  for (int i = 0; i < 2; ++i) {
    double eq = problem->s[i];
    for (int j = 0; j < 2; ++j)
      eq += v[static_cast<std::size_t>(j)][static_cast<std::size_t>(i)] * sol->r[j];
    for (int j = 0; j < 2; ++j)
      eq += r[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] * sol->l[j];
    EXPECT_NEAR(eq, 0.0, 1e-9) << i;
  }
  EXPECT_EQ(sol->l[0], p.rows[1].impulse_n);
  fclib_delete_solutions(sol, 1);
  fclib_delete_local(problem);
  std::filesystem::remove(path);
}

TEST(FclibExport, RejectsWhatFclibWouldAbortOn) {
  ContactProblem p;
  EXPECT_THROW(write_fclib_local(temp_path("x.hdf5"), p.rows, p.v, p.inv, {}, {}),
               std::invalid_argument);
  p.inv = {{0.0, 0.0}, {1.0, 1.0}};
  p.v = {{}, {}};
  solver::ConstraintRow row;
  row.body_b = 5; // out of range
  p.rows = {row};
  EXPECT_THROW(write_fclib_local(temp_path("x.hdf5"), p.rows, p.v, p.inv, {}, {}),
               std::invalid_argument);
}

} // namespace
} // namespace fracture::output
