#include "fracture/solver/contact/overlap_projection.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "fracture/solver/worlds/particle_world.hpp"
#include "solver/solver_fixtures.hpp"

namespace fracture::solver {
namespace {

using testing::dynamic_polygon;
using testing::fixed_box;
using testing::rectangle;

WorldOptions defaults() {
  return testing::test_world_options();
}

// Settings that carry a projection to round-off: the analytical answers below are exact.
OverlapProjectionSettings to_round_off() {
  OverlapProjectionSettings s;
  s.tolerance = 1e-13;
  s.max_sweeps = 5000;
  return s;
}

// A vertical column by hand: body 0 immobile (the floor), bodies 1..n boxes of mass `mass`,
// 10 mm wide, each resting on the one below at two points 5 mm either side of the axis with
// gap `gap` (m, < 0: overlap), all at rest. With `lid` an immobile body n + 1 sits on the top one
// the same way. Interface rows may be added by the caller.
struct Column {
  std::vector<ConstraintRow> rows;
  std::vector<RowSite> sites;
  std::vector<BodyVelocity> velocity;
  std::vector<InverseMass> inv;

  Column(int n, double gap, bool lid = false) {
    const double mass = 0.05, inertia = mass * (0.01 * 0.01 + 0.01 * 0.01) / 12.0;
    inv.push_back({});
    for (int k = 0; k < n; ++k) inv.push_back({1.0 / mass, 1.0 / inertia});
    if (lid) inv.push_back({});
    velocity.assign(inv.size(), BodyVelocity{});
    const int top = lid ? n + 1 : n;
    for (int k = 1; k <= top; ++k) {
      for (double side : {-0.005, 0.005}) add_contact(k - 1, k, side, gap);
    }
  }
  // Centroids 10 mm apart, the point half-way: arms (side, +-5 mm).
  void add_contact(int a, int b, double side, double gap) {
    ConstraintRow r;
    r.body_a = static_cast<std::uint32_t>(a);
    r.body_b = static_cast<std::uint32_t>(b);
    r.normal = {0.0, 1.0};
    prepare_row(r, {side, 0.005}, {side, -0.005}, inv);
    rows.push_back(r);
    sites.push_back(
        RowSite{.particle_a = r.body_a, .particle_b = r.body_b, .point = {}, .gap = gap});
  }
  void add_interface(int a, int b) {
    ConstraintRow r;
    r.body_a = static_cast<std::uint32_t>(a);
    r.body_b = static_cast<std::uint32_t>(b);
    r.kind = RowKind::interface;
    r.normal = {1.0, 0.0};
    prepare_row(r, {0.005, 0.0}, {-0.005, 0.0}, inv);
    rows.push_back(r);
    sites.push_back(
        RowSite{.particle_a = r.body_a, .particle_b = r.body_b, .point = {}, .interface = 0});
  }
  OverlapProjectionReport project(const OverlapProjectionSettings& s,
                                  OverlapProjectionScratch& scratch) const {
    return project_overlaps(rows, sites, velocity, inv, s, scratch);
  }
};

// n boxes each 0.1 mm into the one below: box k must rise by k (0.1 mm - slop), the least
// mass-weighted motion that leaves every contact at the slop, and nothing turns.
TEST(OverlapProjection, AStackEachBoxIntoTheOneBelowRisesByTheSumOfTheOverlaps) {
  const int n = 6;
  const Column column(n, -1e-4);
  OverlapProjectionSettings s = to_round_off();
  OverlapProjectionScratch scratch;
  const OverlapProjectionReport r = column.project(s, scratch);
  ASSERT_TRUE(r.ran);
  EXPECT_TRUE(r.converged) << r.sweeps << " sweeps";
  EXPECT_GT(r.sweeps, 1) << "a stack needs sweeps to carry the push up";
  EXPECT_NEAR(r.deepest_before, 1e-4, 1e-15);
  EXPECT_NEAR(r.deepest_after, s.slop, 1e-11);
  EXPECT_EQ(scratch.moved[0].vy, 0.0) << "the floor never moves";
  for (int k = 1; k <= n; ++k) {
    EXPECT_NEAR(scratch.moved[k].vy, k * (1e-4 - s.slop), 1e-11) << "box " << k;
    EXPECT_NEAR(scratch.moved[k].vx, 0.0, 1e-15);
    EXPECT_NEAR(scratch.moved[k].w, 0.0, 1e-10);
  }
  EXPECT_NEAR(r.largest_move, n * (1e-4 - s.slop), 1e-11);

  // Half the excess per step with fraction 0.5.
  s.fraction = 0.5;
  const OverlapProjectionReport half = column.project(s, scratch);
  EXPECT_NEAR(scratch.moved[n].vy, n * 0.5 * (1e-4 - s.slop), 1e-11);
  EXPECT_NEAR(half.deepest_after, s.slop + 0.5 * (1e-4 - s.slop), 1e-11);
}

// Where it breaks down. Out of sweeps, the projection stops part-way and says so (the caller
// counts it: the summary's overlap_projection.capped_steps), with the overlap it left, which
// Gauss–Seidel does not make monotone. Squeezed between two immobile
// bodies, an overlap cannot be removed at all: the sweeps run out, the motion stays bounded
// (each row's correction is exact for that row), and the overlap is reported as left.
TEST(OverlapProjection, OutOfSweepsOrSqueezedBetweenWallsItStopsAndReportsTheOverlapLeft) {
  OverlapProjectionScratch scratch;
  OverlapProjectionSettings s;
  s.max_sweeps = 1;
  const OverlapProjectionReport capped = Column(6, -1e-4).project(s, scratch);
  EXPECT_FALSE(capped.converged);
  EXPECT_EQ(capped.sweeps, 1);
  // One bottom-up sweep lifts box 1 out of the floor into box 2, whose row then pushes both
  // apart: the overlap moves up the stack and can end deeper than it started (1.05e-4 m here).
  EXPECT_GT(capped.deepest_after, s.slop + 1e-6) << "one sweep does not lift a stack of six";

  s.max_sweeps = 500;
  const OverlapProjectionReport squeezed = Column(1, -1e-4, /*lid=*/true).project(s, scratch);
  EXPECT_TRUE(squeezed.ran);
  EXPECT_FALSE(squeezed.converged);
  EXPECT_EQ(squeezed.sweeps, 500);
  EXPECT_GT(squeezed.deepest_after, 4e-5) << "overlaps of both sides cannot both go";
  EXPECT_TRUE(std::isfinite(scratch.moved[1].vy));
  EXPECT_LT(std::abs(scratch.moved[1].vy), 1e-4) << "bounded: at most one overlap's depth";
  EXPECT_EQ(scratch.moved[2].vy, 0.0) << "the lid never moves";
}

// A glued interface is held: a box glued beside the overlapping one is carried with it, the
// interface's jump unchanged; nothing is moved where nothing is deeper than the slop.
TEST(OverlapProjection, HoldsGluedInterfacesAndDoesNothingWithinTheSlop) {
  Column glued(1, -1e-4);
  glued.inv.push_back(glued.inv[1]); // body 2: the same box, glued to the right of body 1
  glued.velocity.push_back({});
  glued.add_interface(1, 2);
  const OverlapProjectionSettings s = to_round_off();
  OverlapProjectionScratch scratch;
  const OverlapProjectionReport r = glued.project(s, scratch);
  ASSERT_TRUE(r.converged);
  const Vec2 jump = detail::relative_velocity(glued.rows.back(), scratch.moved.data());
  EXPECT_NEAR(jump.x, 0.0, 1e-12);
  EXPECT_NEAR(jump.y, 0.0, 1e-12);
  EXPECT_GT(scratch.moved[2].vy, 1e-5) << "the glued box went up with it";
  EXPECT_NEAR(r.deepest_after, s.slop, 1e-11);

  const OverlapProjectionReport none = Column(3, -0.5 * s.slop).project(s, scratch);
  EXPECT_FALSE(none.ran);
  EXPECT_EQ(none.sweeps, 0);
  for (const BodyVelocity& d : scratch.moved) EXPECT_EQ(d.vy, 0.0);
}

// In a world's step: a square 0.2 mm into the floor. The projection leaves the step's velocity
// exactly as without it (no kinetic energy made; the velocity bias of overlap_correction lifts
// the same square at 0.15 m/s) and puts it at the slop in one step, where it stays at rest.
TEST(OverlapProjection, AWorldStepLiftsASquareOutOfTheFloorWithItsVelocityUntouched) {
  auto square = [](double fraction) {
    WorldOptions o = defaults();
    o.overlap_projection = fraction;
    auto w = std::make_unique<World>(o);
    w->add_body(fixed_box(-0.05, -0.01, 0.05, 0.0));
    w->add_body(dynamic_polygon(rectangle(0.0, -0.0002, 0.005, 0.0048)));
    return w;
  };
  auto plain = square(0.0);
  auto projected = square(1.0);
  const StepReport a = plain->step();
  const StepReport b = projected->step();
  EXPECT_FALSE(a.projection.ran);
  ASSERT_TRUE(b.projection.ran);
  EXPECT_TRUE(b.projection.converged);
  EXPECT_EQ(plain->velocity(1).x, projected->velocity(1).x);
  EXPECT_EQ(plain->velocity(1).y, projected->velocity(1).y);
  EXPECT_EQ(plain->angular_velocity(1), projected->angular_velocity(1));
  const WorldOptions o = defaults();
  const double rise = projected->position(1).y - plain->position(1).y;
  EXPECT_NEAR(rise, b.projection.deepest_before - o.overlap_slop, 1e-10);
  EXPECT_NEAR(b.projection.deepest_before, 2e-4, 2e-6);

  double fastest = 0.0;
  for (int k = 0; k < 2000; ++k) {
    projected->step();
    fastest = std::max(fastest, std::abs(projected->velocity(1).y));
  }
  const double bottom = projected->position(1).y - 0.0025;
  EXPECT_GT(bottom, -o.overlap_slop - 1e-7) << "the overlap is down to the slop";
  EXPECT_LT(bottom, 1e-7) << "and no further: the square rests on the floor";
  EXPECT_LT(fastest, 1e-3) << "no separating velocity: gravity's own 5 mm/s per step at most";

  WorldOptions bad = defaults();
  bad.overlap_projection = 1.5;
  EXPECT_THROW(World{bad}, std::invalid_argument);
  bad.overlap_projection = -0.1;
  EXPECT_THROW(World{bad}, std::invalid_argument);
}

} // namespace
} // namespace fracture::solver
