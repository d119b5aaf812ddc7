#include "fracture/solver/contact/contact_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <utility>
#include <vector>

#include "fracture/solver/contact/contact_residual.hpp"
#include "solver/contact_problems.hpp"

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

// A unit square (mass 1 kg, I = 1/6 kg m^2, body 1) resting on the static body 0 at its two
// bottom corners, friction 0.5.
std::vector<ConstraintRow> box_on_two_points(const std::vector<InverseMass>& inv) {
  std::vector<ConstraintRow> rows(2);
  for (int k = 0; k < 2; ++k) {
    rows[k].body_a = 0;
    rows[k].body_b = 1;
    rows[k].normal = {0.0, 1.0};
    rows[k].friction = 0.5;
    prepare_row(rows[k], {}, {k == 0 ? -0.5 : 0.5, -0.5}, inv);
  }
  return rows;
}

TEST(Nlgs, BoxOnGroundConvergesToTheWeight) {
  // A square of mass 1 kg resting on two points; free velocity -g h; the impulses must cancel
  // it exactly (u = 0) and share the weight equally by symmetry.
  const double h = 1e-3, g = 9.81;
  std::vector<InverseMass> inv{{0.0, 0.0}, {1.0, 6.0}}; // I = 1/6 kg m^2 (side 1 m)
  std::vector<BodyVelocity> v{{}, {0.0, -g * h, 0.0}};
  std::vector<ConstraintRow> rows = box_on_two_points(inv);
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
  auto make_rows = [&] { return box_on_two_points(inv); };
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
  std::vector<ConstraintRow> rows = box_on_two_points(inv);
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

// NLGS on a copy of `start`, checked every 10 sweeps, with the norm, tolerance and cap given
// (the variant options are set by the caller on `o`); returns the report and the solved copy.
std::pair<NlgsReport, testing::ContactProblem> solve_copy(const testing::ContactProblem& start,
                                                          NlgsOptions o, ConvergenceNorm norm,
                                                          double tolerance, int cap) {
  testing::ContactProblem p = start;
  o.norm = norm;
  o.tolerance = tolerance;
  o.max_iterations = cap;
  o.check_every = 10;
  const NlgsReport rep = solve_nlgs(p.rows, p.v, p.inv, o);
  return {rep, std::move(p)};
}

// The residual norm stops NLGS on the natural-map residual of the iterate, the measure that
// does not trust the solver. On a hyperstatic packing (64 boxes in a box, 2 points per face,
// mu = 1) the law holds long before Quad, the drift over a sweep, settles: NLGS keeps moving the
// impulses along the null space of W without changing the velocities.
TEST(Nlgs, ResidualNormStopsWhenTheLawHoldsAndReportsTheTrueResidual) {
  const testing::ContactProblem start =
      testing::cold(testing::problem_of(testing::boxes_in_a_box(8, 8, 1.0, 60)));
  auto run = [&](ConvergenceNorm norm, double tolerance, int cap) {
    const auto [rep, p] = solve_copy(start, {}, norm, tolerance, cap);
    return std::pair{rep, contact_residual(p.rows, p.v).relative};
  };
  const auto [by_residual, residual_after] = run(ConvergenceNorm::residual, 1e-8, 20000);
  ASSERT_TRUE(by_residual.converged) << by_residual.residual;
  EXPECT_LT(residual_after, 1e-8);
  EXPECT_DOUBLE_EQ(by_residual.residual, residual_after); // the report is the state's residual
  EXPECT_EQ(by_residual.iterations % 10, 0);              // checked every 10 sweeps only
  // Quad to the same figure needs more sweeps, and its answer is no closer to the law.
  const auto [by_quad, quad_residual] = run(ConvergenceNorm::quad, 1e-8, 20000);
  EXPECT_GT(by_quad.iterations, by_residual.iterations) << by_quad.quad;
  EXPECT_GT(quad_residual, 0.0);
  // Below the reachable floor it runs to the cap, says so, and reports where it ended.
  const auto [capped, capped_residual] = run(ConvergenceNorm::residual, 1e-300, 50);
  EXPECT_FALSE(capped.converged);
  EXPECT_EQ(capped.iterations, 50);
  EXPECT_DOUBLE_EQ(capped.residual, capped_residual);
  EXPECT_GT(capped_residual, 1e-8);
}

// Skipping open rows is exact where no open row would close: the skipped visits would have
// changed nothing (zero impulse in, zero out), so the answer and the sweep count are the same
// bits. A resting stack (340 of 468 rows open) and a settled pile (105 of 198).
TEST(Nlgs, SkippingOpenRowsChangesNothingWhereNoRowCloses) {
  for (const testing::ContactProblem& start :
       {testing::problem_of(testing::boxes_in_a_box(8, 8, 1.0, 60)),
        testing::problem_of(testing::settled_pile(60, 10, 1.0, 300))}) {
    auto run = [&](bool skip) {
      NlgsOptions o;
      o.skip_open_rows = skip;
      auto [rep, p] = solve_copy(start, o, ConvergenceNorm::residual, 1e-9, 20000);
      return std::pair{rep.iterations, std::move(p)};
    };
    const auto [plain_sweeps, plain] = run(false);
    const auto [skip_sweeps, skipped] = run(true);
    EXPECT_EQ(plain_sweeps, skip_sweeps);
    for (std::size_t b = 0; b < plain.v.size(); ++b) {
      EXPECT_EQ(plain.v[b].vx, skipped.v[b].vx) << b;
      EXPECT_EQ(plain.v[b].vy, skipped.v[b].vy) << b;
      EXPECT_EQ(plain.v[b].w, skipped.v[b].w) << b;
    }
    for (std::size_t k = 0; k < plain.rows.size(); ++k)
      EXPECT_EQ(plain.rows[k].impulse_n, skipped.rows[k].impulse_n) << k;
  }
}

// A skipping sweep decides which rows are open from a byte per row that the solver keeps up to
// date, not from the row itself. Its twin decides from the rows: the same 40 sweeps as a chain of
// solves of one sweep (each skipping sweep starts afresh from the rows) and of two (the record
// and check sweeps, 9-10, 19-20, ...), which must give the same bits. From a resting stack's warm
// start with every other box kicked up and the others down, so that rows open and close on every
// kind of sweep.
TEST(Nlgs, SkippingDecidesFromTheRowsAsTheyAreAtEachVisit) {
  testing::ContactProblem start = testing::problem_of(testing::boxes_in_a_box(8, 8, 1.0, 60));
  for (std::size_t b = 0; b < start.v.size(); ++b) {
    if (start.inv[b].mass != 0.0) start.v[b].vy += b % 2 == 0 ? 0.05 : -0.05; // m/s
  }
  NlgsOptions o;
  o.skip_open_rows = true;
  o.norm = ConvergenceNorm::residual;
  o.tolerance = 1e-300; // never converged: every solve runs its sweeps
  o.check_every = 10;
  o.max_iterations = 40;
  testing::ContactProblem whole = start;
  const NlgsReport rep = solve_nlgs(whole.rows, whole.v, whole.inv, o);
  ASSERT_EQ(rep.iterations, 40);
  ASSERT_GT(rep.row_visits, 0u);
  ASSERT_LT(rep.row_visits, 40u * start.rows.size()); // some sweeps did skip

  testing::ContactProblem chain = start;
  std::uint64_t visits = 0;
  NlgsOptions one = o;
  one.check_every = 1000000; // checks only at a solve's last sweep, records at the one before
  for (int sweep = 1; sweep <= 40;) {
    one.max_iterations = sweep % 10 == 9 ? 2 : 1; // 9-10: record then check; else skipping
    visits += solve_nlgs(chain.rows, chain.v, chain.inv, one).row_visits;
    sweep += one.max_iterations;
  }
  EXPECT_EQ(visits, rep.row_visits);
  std::size_t closed = 0;
  for (std::size_t k = 0; k < start.rows.size(); ++k) {
    EXPECT_EQ(whole.rows[k].impulse_n, chain.rows[k].impulse_n) << k;
    EXPECT_EQ(whole.rows[k].impulse_t, chain.rows[k].impulse_t) << k;
    closed += whole.rows[k].impulse_n != 0.0;
  }
  EXPECT_GT(closed, 0u);
  for (std::size_t b = 0; b < start.v.size(); ++b) {
    EXPECT_EQ(whole.v[b].vx, chain.v[b].vx) << b;
    EXPECT_EQ(whole.v[b].vy, chain.v[b].vy) << b;
    EXPECT_EQ(whole.v[b].w, chain.v[b].w) << b;
  }
}

// The report counts the row updates (NlgsReport::row_visits, the work the iterate stage's time is
// divided by): every row of every sweep without skipping; with it, from a converged warm start
// (no row changes side), the closed rows on the sweeps that skip and every row on the record
// sweep (9) and the check sweep (10) where it converges.
TEST(Nlgs, RowVisitsCountTheRowsUpdatedAndLeaveOutTheSkippedOpenOnes) {
  testing::ContactProblem start = testing::problem_of(testing::boxes_in_a_box(8, 8, 1.0, 60));
  const auto [first, converged] = solve_copy(start, {}, ConvergenceNorm::residual, 1e-9, 20000);
  ASSERT_TRUE(first.converged);
  const std::uint64_t rows = converged.rows.size();
  EXPECT_EQ(first.row_visits, rows * static_cast<std::uint64_t>(first.iterations));
  std::uint64_t closed = 0;
  for (const ConstraintRow& r : converged.rows) closed += r.impulse_n != 0.0 || r.impulse_t != 0.0;
  ASSERT_GT(closed, 0u);
  ASSERT_LT(closed, rows);
  NlgsOptions skip;
  skip.skip_open_rows = true;
  const auto [again, p] = solve_copy(converged, skip, ConvergenceNorm::residual, 1e-9, 20000);
  ASSERT_TRUE(again.converged);
  ASSERT_EQ(again.iterations, 10);
  EXPECT_EQ(again.row_visits, 8 * closed + 2 * rows);
}

// Where skipping breaks down: from a cold start every row is "open", so the sweeps before the
// first measured one do nothing at all; the rows are solved from the sweep before a check on,
// and the answer is judged on every row, so it is still the law's (one check period late).
TEST(Nlgs, SkippingOpenRowsFromAColdStartWaitsForTheFirstMeasuredSweep) {
  const double h = 1e-3, g = 9.81;
  std::vector<InverseMass> inv{{0.0, 0.0}, {1.0, 6.0}};
  auto make_rows = [&] { return box_on_two_points(inv); };
  NlgsOptions o;
  o.skip_open_rows = true;
  o.check_every = 10;
  o.max_iterations = 1; // checks start at sweep 2, so sweep 1 measures nothing
  std::vector<BodyVelocity> v{{}, {0.0, -g * h, 0.0}};
  auto rows = make_rows();
  EXPECT_FALSE(solve_nlgs(rows, v, inv, o).converged);
  EXPECT_EQ(v[1].vy, -g * h); // untouched: both rows skipped
  EXPECT_EQ(rows[0].impulse_n, 0.0);
  {
    NlgsOptions plain = o;
    plain.skip_open_rows = false;
    std::vector<BodyVelocity> w = v;
    auto visited = make_rows();
    solve_nlgs(visited, w, inv, plain);
    EXPECT_GT(visited[0].impulse_n, 0.0); // the same sweep without skipping does act
  }
  o.norm = ConvergenceNorm::residual;
  o.tolerance = 1e-12;
  o.max_iterations = 1000;
  const NlgsReport rep = solve_nlgs(rows, v, inv, o);
  EXPECT_TRUE(rep.converged);
  EXPECT_NEAR(rows[0].impulse_n + rows[1].impulse_n, g * h, 1e-12);
  EXPECT_NEAR(v[1].vy, 0.0, 1e-12);
}

// NNCG on a stack of boxes just after they were dropped (mu = 1, moving): it reaches residual
// 1e-9 in ~460 sweeps where plain NLGS is still at ~1.5e-6 after 5000; from a resting stack's
// warm start, 1e-10 in 410 sweeps against 16,360.
TEST(Nlgs, NncgReachesTheLawInFewerSweepsOnAStack) {
  for (const int steps : {6, 60}) {
    const testing::ContactProblem start =
        testing::problem_of(testing::boxes_in_a_box(8, 8, 1.0, steps));
    auto run = [&](Acceleration a) {
      NlgsOptions o;
      o.acceleration = a;
      return solve_copy(start, o, ConvergenceNorm::residual, 1e-9, 20000);
    };
    const auto [plain, p] = run(Acceleration::none);
    const auto [nncg, q] = run(Acceleration::nncg);
    ASSERT_TRUE(nncg.converged) << steps;
    EXPECT_LT(contact_residual(q.rows, q.v).relative, 1e-9);
    EXPECT_LT(10 * nncg.iterations, plain.iterations) << steps;
    for (const ConstraintRow& r : q.rows) { // the answer is a projected sweep's: in the cones
      EXPECT_GE(r.impulse_n, 0.0);
      EXPECT_LE(std::abs(r.impulse_t), r.friction * r.impulse_n * (1 + 1e-12));
    }
  }
}

// Where NNCG breaks down: on a settled 60-polygon pile at mu = 1 NLGS meets a residual floor of
// ~2e-9 and NNCG meets the same one (no gain); the solve says so (not converged, at the cap)
// and returns the last projected sweep, inside the cones. And combinations measured to stall
// on the paper sample's contact problems are refused.
TEST(Nlgs, NncgAtAResidualFloorSaysSoAndBadCombinationsAreRefused) {
  testing::ContactProblem p = testing::problem_of(testing::settled_pile(60, 10, 1.0, 150));
  NlgsOptions o;
  o.norm = ConvergenceNorm::residual;
  o.tolerance = 1e-10;
  o.max_iterations = 2000;
  o.check_every = 10;
  o.acceleration = Acceleration::nncg;
  const NlgsReport rep = solve_nlgs(p.rows, p.v, p.inv, o);
  EXPECT_FALSE(rep.converged);
  EXPECT_EQ(rep.iterations, 2000);
  EXPECT_DOUBLE_EQ(rep.residual, contact_residual(p.rows, p.v).relative);
  EXPECT_GT(rep.residual, 1e-10);
  EXPECT_LT(rep.residual, 1e-7);
  for (const ConstraintRow& r : p.rows) {
    EXPECT_GE(r.impulse_n, 0.0);
    EXPECT_LE(std::abs(r.impulse_t), r.friction * r.impulse_n * (1 + 1e-12));
  }
  const std::vector<std::function<void(NlgsOptions&)>> bad_changes = {
      [](NlgsOptions& b) { b.skip_open_rows = true; }, [](NlgsOptions& b) { b.relaxation = 1.3; },
      [](NlgsOptions& b) { b.order = RowOrder::symmetric; },
      [](NlgsOptions& b) { b.order = RowOrder::partitioned; }};
  for (const auto& bad : bad_changes) {
    NlgsOptions b = o;
    bad(b);
    EXPECT_THROW(validate(b), std::invalid_argument);
  }
}

// The sweep against its textbook twin: every row visited in order, U0 = U - W r + b, the exact
// local solve, the change applied to both bodies, Quad from the drift of each row's velocity
// since its previous visit (checked after every sweep from the second). The solver visits an
// open contact that stays open (no impulse, separating) without the solve and the update that
// would change nothing; the twin does the whole visit. Same bits expected: impulses, velocities,
// sweep count and Quad, on hot starts with most rows open and on a cold start whose rows close
// during the iteration.
struct TextbookNlgs {
  int iterations = 0;
  double quad = 0.0;
  bool converged = false;
};

TextbookNlgs textbook_nlgs(testing::ContactProblem& p, double tolerance, int cap) {
  std::vector<Vec2> last(p.rows.size());
  TextbookNlgs out;
  for (int iter = 1; iter <= cap; ++iter) {
    const bool check = iter >= 2;
    double sum_du2 = 0.0, sum_wr2 = 0.0;
    for (std::size_t k = 0; k < p.rows.size(); ++k) {
      ConstraintRow& row = p.rows[k];
      const Vec2 u = local_velocity(row, p.v);
      const double u0n = u.x - row.w_nn * row.impulse_n - row.w_nt * row.impulse_t + row.bias_n;
      const double u0t = u.y - row.w_nt * row.impulse_n - row.w_tt * row.impulse_t + row.bias_t;
      const Vec2 r = row.kind == RowKind::contact ? solve_signorini_coulomb(row, u0n, u0t)
                                                  : solve_bilateral(row, u0n, u0t);
      const double dr_n = r.x - row.impulse_n;
      const double dr_t = r.y - row.impulse_t;
      const Vec2 t = perp(row.normal);
      const double px = dr_n * row.normal.x + dr_t * t.x;
      const double py = dr_n * row.normal.y + dr_t * t.y;
      const InverseMass ia = p.inv[row.body_a];
      const InverseMass ib = p.inv[row.body_b];
      if (ia.mass != 0.0 || ia.inertia != 0.0) {
        BodyVelocity& a = p.v[row.body_a];
        a.vx -= ia.mass * px;
        a.vy -= ia.mass * py;
        a.w -= ia.inertia * (row.ra_n * dr_n + row.ra_t * dr_t);
      }
      if (ib.mass != 0.0 || ib.inertia != 0.0) {
        BodyVelocity& b = p.v[row.body_b];
        b.vx += ib.mass * px;
        b.vy += ib.mass * py;
        b.w += ib.inertia * (row.rb_n * dr_n + row.rb_t * dr_t);
      }
      row.impulse_n = r.x;
      row.impulse_t = r.y;
      if (check) {
        const Vec2 du = u - last[k];
        sum_du2 += dot(du, du);
        const double wrn = row.w_nn * r.x + row.w_nt * r.y;
        const double wrt = row.w_nt * r.x + row.w_tt * r.y;
        sum_wr2 += wrn * wrn + wrt * wrt;
      }
      last[k] = {u.x + row.w_nn * dr_n + row.w_nt * dr_t, u.y + row.w_nt * dr_n + row.w_tt * dr_t};
    }
    out.iterations = iter;
    if (!check) continue;
    out.quad = sum_wr2 > 0.0 ? std::sqrt(sum_du2 / sum_wr2) : (sum_du2 > 0.0 ? 1.0 : 0.0);
    if (out.quad < tolerance) {
      out.converged = true;
      break;
    }
  }
  return out;
}

TEST(Nlgs, TheSweepIsTheTextbookGaussSeidelBitForBit) {
  const testing::ContactProblem boxes = testing::problem_of(testing::boxes_in_a_box(8, 8, 1.0, 60));
  const testing::ContactProblem pile = testing::problem_of(testing::settled_pile(60, 10, 1.0, 300));
  std::size_t open_rows = 0;
  for (const ConstraintRow& r : boxes.rows) open_rows += r.impulse_n == 0.0 && r.impulse_t == 0.0;
  ASSERT_GT(open_rows, boxes.rows.size() / 2); // the shortcut is taken on most rows
  for (const auto& [name, start] : {std::pair{"boxes, hot", boxes}, std::pair{"pile, hot", pile},
                                    std::pair{"boxes, cold", testing::cold(boxes)}}) {
    for (const int cap : {7, 400}) {
      testing::ContactProblem twin = start;
      const TextbookNlgs expected = textbook_nlgs(twin, 1e-9, cap);
      testing::ContactProblem p = start;
      NlgsOptions o;
      o.norm = ConvergenceNorm::quad;
      o.tolerance = 1e-9;
      o.max_iterations = cap;
      o.check_every = 1;
      const NlgsReport rep = solve_nlgs(p.rows, p.v, p.inv, o);
      EXPECT_EQ(rep.iterations, expected.iterations) << name << ", cap " << cap;
      EXPECT_EQ(rep.converged, expected.converged) << name << ", cap " << cap;
      EXPECT_EQ(rep.quad, expected.quad) << name << ", cap " << cap;
      for (std::size_t k = 0; k < p.rows.size(); ++k) {
        ASSERT_EQ(p.rows[k].impulse_n, twin.rows[k].impulse_n) << name << ", row " << k;
        ASSERT_EQ(p.rows[k].impulse_t, twin.rows[k].impulse_t) << name << ", row " << k;
      }
      for (std::size_t b = 0; b < p.v.size(); ++b) {
        ASSERT_EQ(p.v[b].vx, twin.v[b].vx) << name << ", body " << b;
        ASSERT_EQ(p.v[b].vy, twin.v[b].vy) << name << ", body " << b;
        ASSERT_EQ(p.v[b].w, twin.v[b].w) << name << ", body " << b;
      }
    }
  }
}

} // namespace
} // namespace fracture::solver
