#include "fracture/solver/contact_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace fracture::solver {
namespace {

// Row between a static body 0 and a unit point mass 1 (no rotation: zero arms), W = I / m.
struct PointOnGround {
  std::vector<BodyVelocity> v{{}, {}};
  std::vector<InverseMass> inv{{0.0, 0.0}, {1.0 / 2.0, 0.0}}; // m = 2 kg
  ConstraintRow row;
  PointOnGround(double mu, RowKind kind = RowKind::contact) {
    row.body_a = 0;
    row.body_b = 1;
    row.kind = kind;
    row.normal = {0.0, 1.0};
    row.friction = mu;
    prepare_row(row, {}, {}, inv);
  }
};

TEST(LocalSolver, OpenStickAndSlideCases) {
  PointOnGround p(0.5);
  EXPECT_DOUBLE_EQ(p.row.w_nn, 0.5);
  EXPECT_DOUBLE_EQ(p.row.w_tt, 0.5);
  EXPECT_DOUBLE_EQ(p.row.w_nt, 0.0);
  // Separating: no impulse.
  Vec2 r = solve_signorini_coulomb(p.row, 0.1, 3.0);
  EXPECT_EQ(r.x, 0.0);
  EXPECT_EQ(r.y, 0.0);
  // Approaching slowly sideways: stick, r = -W^-1 U0 = -m U0.
  r = solve_signorini_coulomb(p.row, -1.0, 0.3);
  EXPECT_DOUBLE_EQ(r.x, 2.0);
  EXPECT_DOUBLE_EQ(r.y, -0.6);
  // Fast sideways: slide on the cone edge, opposing the motion, and U_n = 0.
  r = solve_signorini_coulomb(p.row, -1.0, 3.0);
  EXPECT_DOUBLE_EQ(r.x, 2.0);
  EXPECT_DOUBLE_EQ(r.y, -1.0);
  r = solve_signorini_coulomb(p.row, -1.0, -3.0);
  EXPECT_DOUBLE_EQ(r.y, 1.0);
  // Frictionless: no tangential impulse.
  PointOnGround smooth(0.0);
  r = solve_signorini_coulomb(smooth.row, -1.0, 3.0);
  EXPECT_DOUBLE_EQ(r.x, 2.0);
  EXPECT_DOUBLE_EQ(r.y, 0.0);
}

TEST(LocalSolver, SlideWithCouplingSatisfiesTheLaw) {
  // A box corner: arms make W_nt != 0. Check the result against the law directly.
  std::vector<InverseMass> inv{{0.0, 0.0}, {1.0, 1.0 / 0.05}};
  ConstraintRow row;
  row.body_a = 0;
  row.body_b = 1;
  row.normal = {0.0, 1.0};
  row.friction = 0.4;
  prepare_row(row, {}, {0.2, -0.1}, inv);
  ASSERT_NE(row.w_nt, 0.0);
  for (double u0t : {-5.0, -0.5, -0.05, 0.0, 0.05, 0.5, 5.0}) {
    const double u0n = -1.0;
    const Vec2 r = solve_signorini_coulomb(row, u0n, u0t);
    const double un = u0n + row.w_nn * r.x + row.w_nt * r.y;
    const double ut = u0t + row.w_nt * r.x + row.w_tt * r.y;
    EXPECT_GE(r.x, 0.0);
    EXPECT_NEAR(un, 0.0, 1e-12);
    EXPECT_LE(std::abs(r.y), row.friction * r.x * (1 + 1e-12));
    if (std::abs(r.y) < row.friction * r.x * (1 - 1e-9)) {
      EXPECT_NEAR(ut, 0.0, 1e-12) << u0t; // stick
    } else {
      EXPECT_LE(ut * r.y, 1e-12) << u0t; // slide: friction opposes the sliding velocity
    }
  }
}

TEST(LocalSolver, BilateralWithComplianceSolvesTheShiftedSystem) {
  PointOnGround p(0.0, RowKind::interface);
  p.row.compliance = 1.5;
  prepare_row(p.row, {}, {}, p.inv);
  const Vec2 r = solve_bilateral(p.row, 2.0, -1.0);
  // (W + C) r = -U0 with W + C = 2 I.
  EXPECT_DOUBLE_EQ(r.x, -1.0);
  EXPECT_DOUBLE_EQ(r.y, 0.5);
}

TEST(Nlgs, BoxOnGroundConvergesToTheWeight) {
  // A square of mass 1 kg resting on two points; free velocity -g h; the impulses must cancel
  // it exactly (u = 0) and share the weight equally by symmetry.
  const double h = 1e-3, g = 9.81;
  std::vector<InverseMass> inv{{0.0, 0.0}, {1.0, 6.0}}; // I = 1/6 kg m^2 (side 1 m)
  std::vector<BodyVelocity> v{{}, {0.0, -g * h, 0.0}};
  std::vector<ConstraintRow> rows(2);
  for (int k = 0; k < 2; ++k) {
    rows[k].body_a = 0;
    rows[k].body_b = 1;
    rows[k].normal = {0.0, 1.0};
    rows[k].friction = 0.5;
    prepare_row(rows[k], {}, {k == 0 ? -0.5 : 0.5, -0.5}, inv);
  }
  NlgsOptions o;
  o.tolerance = 1e-10;
  o.max_iterations = 1000;
  const NlgsReport rep = solve_nlgs(rows, v, inv, o);
  EXPECT_TRUE(rep.converged);
  EXPECT_LT(rep.quad, 1e-10) << rep.iterations;
  EXPECT_GT(rep.iterations, 2) << rep.quad;
  EXPECT_NEAR(rows[0].impulse_n + rows[1].impulse_n, g * h, 1e-12);
  EXPECT_NEAR(rows[0].impulse_n, rows[1].impulse_n, 1e-9 * g * h);
  EXPECT_NEAR(v[1].vy, 0.0, 1e-12);
  EXPECT_NEAR(v[1].w, 0.0, 1e-9);
}

TEST(Nlgs, ShuffledOrderAndRelaxationReachTheSameSolution) {
  const double h = 1e-3, g = 9.81;
  std::vector<InverseMass> inv{{0.0, 0.0}, {1.0, 6.0}};
  auto make_rows = [&] {
    std::vector<ConstraintRow> rows(2);
    for (int k = 0; k < 2; ++k) {
      rows[k].body_a = 0;
      rows[k].body_b = 1;
      rows[k].normal = {0.0, 1.0};
      rows[k].friction = 0.5;
      prepare_row(rows[k], {}, {k == 0 ? -0.5 : 0.5, -0.5}, inv);
    }
    return rows;
  };
  for (auto [order, omega] : {std::pair{RowOrder::shuffled, 1.0},
                              {RowOrder::fixed, 0.7},
                              {RowOrder::fixed, 1.3},
                              {RowOrder::partitioned, 1.0}}) {
    std::vector<BodyVelocity> v{{}, {0.2 * g * h, -g * h, 0.0}};
    auto rows = make_rows();
    NlgsOptions o;
    o.tolerance = 1e-10;
    o.max_iterations = 2000;
    o.order = order;
    o.relaxation = omega;
    o.threads = 2;
    o.norm = ConvergenceNorm::both;
    const NlgsReport rep = solve_nlgs(rows, v, inv, o);
    EXPECT_TRUE(rep.converged) << omega;
    EXPECT_NEAR(rows[0].impulse_n + rows[1].impulse_n, g * h, 1e-11) << omega;
    EXPECT_NEAR(v[1].vx, 0.0, 1e-11) << omega; // friction 0.5 > 0.2: sticks
  }
}

TEST(Nlgs, IterationCapAndCheckEveryAreHonoured) {
  std::vector<InverseMass> inv{{0.0, 0.0}, {1.0, 6.0}};
  std::vector<BodyVelocity> v{{}, {0.0, -0.01, 0.0}};
  std::vector<ConstraintRow> rows(2);
  for (int k = 0; k < 2; ++k) {
    rows[k].body_a = 0;
    rows[k].body_b = 1;
    rows[k].normal = {0.0, 1.0};
    rows[k].friction = 0.5;
    prepare_row(rows[k], {}, {k == 0 ? -0.5 : 0.5, -0.5}, inv);
  }
  NlgsOptions o;
  o.tolerance = 1e-300;
  o.max_iterations = 7;
  o.check_every = 3;
  o.record_history = true;
  const NlgsReport rep = solve_nlgs(rows, v, inv, o);
  EXPECT_EQ(rep.iterations, 7);
  EXPECT_FALSE(rep.converged);
  EXPECT_EQ(rep.quad_history.size(), 3u); // checks at 3, 6 and the last sweep (7)
  NlgsOptions bad;
  bad.relaxation = 2.0;
  EXPECT_THROW(solve_nlgs(rows, v, inv, bad), std::invalid_argument);
  bad = {};
  bad.max_iterations = 0;
  EXPECT_THROW(solve_nlgs(rows, v, inv, bad), std::invalid_argument);
}

} // namespace
} // namespace fracture::solver
