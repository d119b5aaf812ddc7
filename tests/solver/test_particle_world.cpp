#include "fracture/solver/worlds/particle_world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "solver/solver_fixtures.hpp"

namespace fracture::solver {
namespace {

using testing::dynamic_polygon;
using testing::fixed_box;
using testing::rectangle;

constexpr double kG = 9.81;

WorldOptions defaults() {
  return testing::test_world_options();
}

// --- input checks -------------------------------------------------------------------------

TEST(Nscd, RefusesBadOptions) {
  for (double theta : {0.49, 0.0, 1.01, std::nan("")}) {
    WorldOptions o;
    o.theta = theta;
    EXPECT_THROW(World{o}, std::invalid_argument) << theta;
  }
  try {
    WorldOptions o;
    o.theta = 0.3;
    World w{o};
    FAIL() << "theta = 0.3 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("theta"), std::string::npos);
  }
  for (double dt : {0.0, -1e-3, std::nan(""), std::numeric_limits<double>::infinity()}) {
    WorldOptions o;
    o.dt = dt;
    EXPECT_THROW(World{o}, std::invalid_argument) << dt;
  }
  WorldOptions unstable;
  unstable.theta = 0.3;
  unstable.allow_unstable_theta = true;
  EXPECT_NO_THROW(World{unstable});
  WorldOptions o;
  o.friction = -0.1;
  EXPECT_THROW(World{o}, std::invalid_argument);
}

TEST(Nscd, NonFiniteStateStopsWithStepAndBody) {
  World w(defaults());
  w.add_body(fixed_box(-1, -1, 1, 0));
  // A valid but absurdly light body: 1e300 N overflows its velocity to infinity.
  const auto b = w.add_body(dynamic_polygon(rectangle(0, 0.1, 0.01, 0.11), 1e-290));
  w.step();
  w.set_applied_force(b, {1e300, 0.0}, 0.0);
  try {
    w.step();
    FAIL() << "overflow not detected";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("step 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("body 1"), std::string::npos) << msg;
  }
  EXPECT_THROW(w.set_applied_force(b, {std::nan(""), 0}, 0), std::invalid_argument);
}

// --- free flight and theta ----------------------------------------------------------------

TEST(Nscd, FreeFallIsExactForThetaHalf) {
  World w(defaults());
  const auto b = w.add_body(dynamic_polygon(rectangle(0, 0, 0.01, 0.01)));
  const double y0 = w.position(b).y;
  for (int k = 0; k < 1000; ++k) w.step();
  const double t = w.time();
  EXPECT_NEAR(w.velocity(b).y, -kG * t, 1e-12);
  EXPECT_NEAR(w.position(b).y, y0 - 0.5 * kG * t * t, 1e-12);
}

// Energy in free fall changes by m g^2 h^2 (1/2 - theta) per step... the theta-method's
// position update q+ = q- + h((1-theta) v- + theta v+) misses the exact drop by
// (theta - 1/2) g h^2 per step, so the energy grows exactly when theta < 1/2.
TEST(Nscd, FreeFallEnergyGrowsBelowThetaHalfAndDecaysAbove) {
  for (double theta : {0.3, 0.5, 0.7, 1.0}) {
    WorldOptions o = defaults();
    o.theta = theta;
    o.allow_unstable_theta = theta < 0.5;
    World w(o);
    const auto b = w.add_body(dynamic_polygon(rectangle(0, 0, 0.01, 0.01)));
    const double e0 = w.kinetic_energy() + w.potential_energy();
    const int steps = 400;
    for (int k = 0; k < steps; ++k) w.step();
    const double de = w.kinetic_energy() + w.potential_energy() - e0;
    const double expected = steps * w.mass(b) * kG * kG * o.dt * o.dt * (0.5 - theta);
    EXPECT_NEAR(de, expected, 1e-9 * w.mass(b) * kG * 1.0) << theta;
    if (theta < 0.5) {
      EXPECT_GT(de, 0.0);
    }
    if (theta > 0.5) {
      EXPECT_LT(de, 0.0);
    }
  }
}

// --- incline: stick below tan(alpha) = mu, slide above with g (sin - mu cos) --------------

double incline_acceleration(double alpha, double mu) {
  WorldOptions o = defaults();
  o.gravity = {kG * std::sin(alpha), -kG * std::cos(alpha)}; // tilted gravity = tilted plane
  o.friction = mu;
  World w(o);
  w.add_body(fixed_box(-1.0, -0.01, 1.0, 0.0));
  const auto b = w.add_body(dynamic_polygon(rectangle(0.0, 0.0, 0.005, 0.005)));
  const int steps = 400;
  for (int k = 0; k < steps; ++k) w.step();
  EXPECT_NEAR(w.angular_velocity(b), 0.0, 1e-6);
  EXPECT_NEAR(w.velocity(b).y, 0.0, 1e-6);
  return w.velocity(b).x / w.time();
}

TEST(Nscd, BlockOnInclineSticksBelowTheFrictionAngle) {
  const double mu = 0.5;
  for (double alpha : {0.1, 0.3, 0.45}) { // tan(0.45) = 0.483 < 0.5
    EXPECT_NEAR(incline_acceleration(alpha, mu), 0.0, 1e-6) << alpha;
  }
}

TEST(Nscd, BlockOnInclineSlidesAboveWithTheCoulombAcceleration) {
  const double mu = 0.5;
  for (double alpha : {0.5, 0.7, 1.0}) { // tan(0.5) = 0.546 > 0.5
    const double expected = kG * (std::sin(alpha) - mu * std::cos(alpha));
    EXPECT_NEAR(incline_acceleration(alpha, mu) / expected, 1.0, 0.01) << alpha;
  }
}

// --- stack at rest, no bounce ---------------------------------------------------------------

TEST(Nscd, StackStaysAtRestOverTenThousandSteps) {
  WorldOptions o = defaults();
  o.nlgs.tolerance = 1e-6;
  o.nlgs.max_iterations = 500;
  World w(o);
  const auto floor = w.add_body(fixed_box(-0.05, -0.01, 0.05, 0.0));
  const int layers = 5;
  const double s = 0.005;
  double weight = 0.0;
  for (int k = 0; k < layers; ++k) {
    const double x = 0.0003 * (k % 2); // slightly staggered
    const auto b = w.add_body(dynamic_polygon(rectangle(x, k * s, x + s, (k + 1) * s)));
    weight += w.mass(b) * kG;
  }
  std::vector<Vec2> start;
  for (std::uint32_t b = 1; b <= layers; ++b) start.push_back(w.position(b));
  for (int step = 0; step < 10000; ++step) {
    w.step();
  }
  double drift = 0.0;
  for (std::uint32_t b = 1; b <= layers; ++b) {
    drift = std::max(drift, length(w.position(b) - start[b - 1]));
    EXPECT_LT(std::abs(w.angle(b)), 1e-5) << "rad";
  }
  // Penetration: the top of the stack is where the layers say it is.
  const double top = w.position(layers).y + 0.5 * s;
  const double min_gap = top - layers * s;
  EXPECT_LT(drift, 1e-6) << "metres over 5 s";
  EXPECT_GT(min_gap, -1e-6) << "accumulated penetration, metres";
  const Vec2 floor_force = w.constraint_force_on(floor);
  EXPECT_NEAR(-floor_force.y / weight, 1.0, 1e-4); // the floor carries the whole weight
  EXPECT_NEAR(floor_force.x / weight, 0.0, 1e-4);
  EXPECT_LT(w.kinetic_energy(), 1e-12);
}

// Drops a 5 mm square at 1 m/s from `height` above the floor.
struct Impact {
  double lowest = 1.0;                  ///< lowest bottom over the run, m
  double bottom_after_impact = 0.0;     ///< bottom 10 steps after the first contact, m
  double final_bottom = 0.0;            ///< m
  double highest_velocity_after = -1.0; ///< largest upward velocity after contact, m/s
  double final_velocity = 1.0;          ///< m/s
};
Impact drop(double height, double theta) {
  WorldOptions o = defaults();
  o.theta = theta;
  World w(o);
  w.add_body(fixed_box(-0.05, -0.01, 0.05, 0.0));
  BodyDef d = dynamic_polygon(rectangle(0.0, height, 0.005, height + 0.005));
  d.velocity = {0.0, -1.0};
  const auto b = w.add_body(d);
  Impact out;
  int touched_at = -1;
  for (int k = 0; k < 400; ++k) {
    w.step();
    const double bottom = w.position(b).y - 0.0025;
    out.lowest = std::min(out.lowest, bottom);
    if (touched_at < 0 && w.rows().size() > 0 && w.constraint_force_on(b).y > 0) touched_at = k;
    if (touched_at >= 0) {
      out.highest_velocity_after = std::max(out.highest_velocity_after, w.velocity(b).y);
    }
    if (k == touched_at + 10) out.bottom_after_impact = bottom;
    out.final_bottom = bottom;
  }
  EXPECT_GE(touched_at, 0);
  out.final_velocity = w.velocity(b).y;
  return out;
}

// No bounce: the shock law is inelastic (u_n+ = 0 at an active contact), so after impact the
// body never moves up. Penetration: with theta = 1 an anticipated contact closes the gap
// exactly; with theta = 0.5 the step that closes the gap leaves the body with the approach
// velocity g_m/(h theta), and the next predicted configuration overshoots by h (1 - theta) of
// it, at most h (1 - theta) |v| (0.25 mm here). It never grows afterwards (no push-out: that
// would be a bounce).
TEST(Nscd, ImpactIsInelasticWithoutBounce) {
  const double h = 5e-4, v = 1.0;
  for (double height : {0.0002, 0.0003, 0.00045}) {
    const Impact implicit = drop(height, 1.0);
    EXPECT_LE(implicit.highest_velocity_after, 1e-9) << height;
    EXPECT_GT(implicit.lowest, -1e-9) << height;
    EXPECT_NEAR(implicit.final_velocity, 0.0, 1e-9) << height;

    const Impact half = drop(height, 0.5);
    EXPECT_LE(half.highest_velocity_after, 1e-9) << height;
    EXPECT_GT(half.lowest, -h * 0.5 * v * 1.01) << height;
    EXPECT_NEAR(half.final_bottom, half.bottom_after_impact, 1e-9) << "penetration grew";
    EXPECT_NEAR(half.final_velocity, 0.0, 1e-9) << height;
  }
}

// Faster than the anticipation distance per step: a 5 mm square at 10 m/s, 3.2 mm above the
// floor (h v = 5 mm per step, anticipation 0.5 mm). At the first step's predicted configuration
// (theta = 0.5) the gap is 0.7 mm: beyond the fixed anticipation (with it alone the pair would
// enter the problem only once the square is 1.8 mm into the floor, and the velocity-level law
// would keep that: 4.3 mm deep). With the reach (the relative displacement h |v| = 5 mm) the
// row is there at the first step: U_n >= -gap / (h theta) lands the square on the floor at
// v+ = -2.8 m/s, and the next step's predicted configuration overshoots by h (1 - theta) of that,
// gap (1 - theta) / theta = 0.7 mm, which stays (the scheme's own overshoot, at most
// h (1 - theta) |v|: ImpactIsInelasticWithoutBounce).
TEST(Nscd, AFastApproachIsAnticipatedByTheMotionOfTheStep) {
  const WorldOptions o = defaults();
  World w(o);
  w.add_body(fixed_box(-0.05, -0.01, 0.05, 0.0));
  BodyDef d = dynamic_polygon(rectangle(0.0, 0.0032, 0.005, 0.0082));
  d.velocity = {0.0, -10.0};
  const auto b = w.add_body(d);
  double lowest = 1.0;
  for (int k = 0; k < 40; ++k) {
    w.step();
    lowest = std::min(lowest, w.position(b).y - 0.0025);
  }
  EXPECT_LT(std::abs(w.velocity(b).y), 1e-6) << "at rest on the floor";
  const double overshoot = o.dt * (1.0 - o.theta) * 10.0; // 2.5 mm
  EXPECT_GT(lowest, -overshoot * 1.001);
  const double gap = 0.0032 - o.dt * o.theta * 10.0; // at the first predicted configuration
  EXPECT_NEAR(lowest, -gap * (1.0 - o.theta) / o.theta, 1e-6) << "the landing step's overshoot";
}

// The same landing with the gap closed at the next step's prediction (GapClosure::
// next_prediction: U_n >= -gap / h). The landing step leaves gap (1 - theta) open at its end and
// the velocity -gap / h, so the next prediction lands on the floor (gap 0 to round-off) and the
// square stops there: no overshoot, no bounce at any step, at rest after it. At theta = 1 both
// rules are the same bias (h theta = h) and the same bits.
TEST(Nscd, AGapClosedAtTheNextPredictionLandsWithoutOvershoot) {
  const auto land = [](WorldOptions o) {
    World w(o);
    w.add_body(fixed_box(-0.05, -0.01, 0.05, 0.0));
    BodyDef d = dynamic_polygon(rectangle(0.0, 0.0032, 0.005, 0.0082));
    d.velocity = {0.0, -10.0};
    const auto b = w.add_body(d);
    struct Landing {
      double lowest = 1.0, upward = 0.0, rest_speed = 0.0;
      std::uint64_t hash = 0;
    } r;
    for (int k = 0; k < 40; ++k) {
      w.step();
      r.lowest = std::min(r.lowest, w.position(b).y - 0.0025);
      r.upward = std::max(r.upward, w.velocity(b).y);
    }
    r.rest_speed = std::abs(w.velocity(b).y);
    r.hash = w.state_hash();
    return r;
  };
  WorldOptions o = defaults();
  o.gap_closure = GapClosure::next_prediction;
  const auto next = land(o);
  EXPECT_GT(next.lowest, -1e-9) << "no overshoot into the floor";
  EXPECT_LE(next.upward, 1e-9) << "no bounce";
  EXPECT_LT(next.rest_speed, 1e-6) << "at rest on the floor";
  o.gap_closure = GapClosure::end_of_step;
  const auto end = land(o);
  EXPECT_LT(end.lowest, -6e-4) << "the end-of-step rule's landing overshoot (0.7 mm)";
  o.theta = 1.0;
  const auto end_theta1 = land(o);
  o.gap_closure = GapClosure::next_prediction;
  EXPECT_EQ(land(o).hash, end_theta1.hash) << "at theta = 1 the two rules are one";
  EXPECT_EQ(parse_gap_closure("next_prediction"), GapClosure::next_prediction);
  EXPECT_THROW(parse_gap_closure("midway"), std::invalid_argument);
}

// Where the reach breaks down: it is the displacement at the start of the step, so a body set in
// motion by another contact within the step is not anticipated. Without gravity, square A at
// 10 m/s hits square B at rest, 1 mm from a wall: B's reach is zero, its gap to the wall beyond
// the anticipation distance, and the impact sets both moving at 5 m/s, which takes B
// h theta 5 m/s = 1.25 mm on, 0.25 mm into the wall, in the same step. The next step has the row
// (gap < 0) and stops B, after the scheme's overshoot h (1 - theta) 5 m/s: 1.5 mm deep, by hand.
// The overlap stays, reported as the contact's negative gap.
TEST(Nscd, ABodySetInMotionWithinTheStepIsNotAnticipated) {
  WorldOptions o = defaults();
  o.gravity = {0.0, 0.0};
  World w(o);
  w.add_body(fixed_box(0.011, -0.05, 0.02, 0.05)); // wall, face at x = 0.011
  BodyDef a = dynamic_polygon(rectangle(-0.0053, 0.0, -0.0003, 0.005));
  a.velocity = {10.0, 0.0};
  const auto ia = w.add_body(a);
  const auto ib = w.add_body(dynamic_polygon(rectangle(0.005, 0.0, 0.010, 0.005)));
  (void)ia;
  double deepest = 0.0;
  for (int k = 0; k < 20; ++k) {
    w.step();
    for (const ContactPoint& c : w.contacts()) {
      if (c.body_a == 0 || c.body_b == 0) deepest = std::max(deepest, -c.gap);
    }
  }
  const double right_face = w.position(ib).x + 0.0025;
  EXPECT_NEAR(right_face - 0.011, 1.5e-3, 1e-6) << "B went into the wall";
  EXPECT_NEAR(deepest, right_face - 0.011, 1e-9) << "and the contact reports the overlap";
}

// The remedy of the breakdown above (WorldOptions::redetections): after the impact step's
// solve B moves h 5 m/s = 2.5 mm, past its zero reach, so stages 2-6 run again with that motion
// as B's reach; the wall, 1 mm away, is then a row, and the solve holds B to closing the gap by
// the step's end: A and B go on together at gap / (h theta) = 4 m/s. What is left is the
// end-of-step rule's overshoot of the next prediction, gap (1 - theta) / theta = 1 mm by hand,
// against 1.5 mm without. The redetection solves once more, in the impact step alone (in the step
// after it, the stop finds the points it had: that solve is kept). Where no particle outruns its
// reach (the landing of a square anticipated by its own motion) the steps are the same to the bit.
TEST(Nscd, ARedetectionPutsWhatABodySetInMotionMeetsIntoTheStep) {
  const auto impact = [](int redetections, int* solves_again) {
    WorldOptions o = defaults();
    o.gravity = {0.0, 0.0};
    o.redetections = redetections;
    World w(o);
    w.add_body(fixed_box(0.011, -0.05, 0.02, 0.05));
    BodyDef a = dynamic_polygon(rectangle(-0.0053, 0.0, -0.0003, 0.005));
    a.velocity = {10.0, 0.0};
    w.add_body(a);
    const auto ib = w.add_body(dynamic_polygon(rectangle(0.005, 0.0, 0.010, 0.005)));
    *solves_again = 0;
    for (int k = 0; k < 20; ++k) *solves_again += w.step().redetections;
    return w.position(ib).x + 0.0025 - 0.011; // B's depth in the wall, m
  };
  int again_off = 0, again_on = 0;
  EXPECT_NEAR(impact(0, &again_off), 1.5e-3, 1e-6) << "the breakdown, as above";
  EXPECT_EQ(again_off, 0);
  EXPECT_NEAR(impact(1, &again_on), 1.0e-3, 1e-6) << "the overshoot of the next prediction alone";
  EXPECT_EQ(again_on, 1) << "one solve more, in the impact step";

  const auto land = [](int redetections, int* solves_again) {
    WorldOptions o = defaults();
    o.redetections = redetections;
    World w(o);
    w.add_body(fixed_box(-0.05, -0.01, 0.05, 0.0));
    BodyDef d = dynamic_polygon(rectangle(0.0, 0.0032, 0.005, 0.0082));
    d.velocity = {0.0, -10.0};
    w.add_body(d);
    *solves_again = 0;
    for (int k = 0; k < 40; ++k) *solves_again += w.step().redetections;
    return w.state_hash();
  };
  int land_again = 0;
  const std::uint64_t plain = land(0, &land_again);
  EXPECT_EQ(land(2, &land_again), plain)
      << "the landing stops where its motion reached: no new point";
  EXPECT_EQ(land_again, 0);
  WorldOptions bad = defaults();
  bad.redetections = -1;
  EXPECT_THROW(World{bad}, std::invalid_argument);
}

// A square that starts 0.2 mm into the floor. The velocity-level law (overlap_correction = 0,
// the default) keeps the overlap for ever: nothing pushes bodies apart, which is what lets an
// unconverged NLGS accumulate overlap under a long held load (docs/oedometer.md). With a
// correction fraction beta the overlap beyond the slop shrinks by (1 - beta) per step at a
// separation speed beta (overlap - slop) / (h theta) (0.15 m/s here at first), and the body
// comes to rest within the slop.
TEST(Nscd, OverlapCorrectionRemovesAnOverlapThatTheVelocityLawKeeps) {
  auto settle = [](double beta, double* fastest_up) {
    WorldOptions o = defaults();
    o.overlap_correction = beta;
    World w(o);
    w.add_body(fixed_box(-0.05, -0.01, 0.05, 0.0));
    const auto b = w.add_body(dynamic_polygon(rectangle(0.0, -0.0002, 0.005, 0.0048)));
    *fastest_up = 0.0;
    for (int k = 0; k < 2000; ++k) {
      w.step();
      *fastest_up = std::max(*fastest_up, w.velocity(b).y);
    }
    EXPECT_LT(std::abs(w.velocity(b).y), 1e-6) << "beta " << beta << ": at rest";
    return w.position(b).y - 0.0025; // bottom, m
  };
  double up0 = 0.0, up = 0.0;
  EXPECT_NEAR(settle(0.0, &up0), -0.0002, 1e-7) << "the velocity-level law keeps the overlap";
  EXPECT_LT(up0, 1e-9);
  const double bottom = settle(0.2, &up);
  const WorldOptions o = defaults();
  EXPECT_GT(bottom, -o.overlap_slop - 1e-7) << "overlap reduced to the slop";
  EXPECT_LT(bottom, 1e-5) << "the body did not fly off";
  EXPECT_LE(up, 0.2 * (0.0002 - o.overlap_slop) / (o.dt * o.theta) * 1.001);
  EXPECT_GT(up, 0.0);

  WorldOptions bad = defaults();
  bad.overlap_correction = 1.5;
  EXPECT_THROW(World{bad}, std::invalid_argument);
  bad = defaults();
  bad.overlap_slop = -1e-6;
  EXPECT_THROW(World{bad}, std::invalid_argument);
}

struct EnergyRecord {
  double initial = 0, final = 0;
  double largest_increase = -1e300; ///< largest single-step increase, J
  double total_increase = 0;        ///< sum of the positive step increments, J
};

EnergyRecord pile_energy(double theta, int steps) {
  WorldOptions o = defaults();
  o.theta = theta;
  o.allow_unstable_theta = theta < 0.5;
  o.nlgs.tolerance = 1e-6;
  o.nlgs.max_iterations = 300;
  World w(o);
  testing::add_small_pile(w, 40, 8, 0.06, 7);
  EnergyRecord r;
  r.initial = w.kinetic_energy() + w.potential_energy();
  double previous = r.initial;
  for (int k = 0; k < steps; ++k) {
    w.step();
    const double e = w.kinetic_energy() + w.potential_energy();
    r.largest_increase = std::max(r.largest_increase, e - previous);
    r.total_increase += std::max(0.0, e - previous);
    previous = e;
  }
  r.final = previous;
  return r;
}

// 40 frictional polygons falling into a box (mu = 0.5), 600 steps: the pile falls, impacts and
// settles. theta = 1 never creates energy; theta = 0.5 only in isolated impact steps by at most
// ~2e-6 of the initial energy (the friction and anticipation terms of the discrete energy
// balance have no sign); theta = 0.3 creates energy on every falling step (m g^2 h^2 / 5 each).
TEST(Nscd, PileEnergyNeverGrowsForThetaAtLeastHalf) {
  const EnergyRecord half = pile_energy(0.5, 600);
  const EnergyRecord implicit = pile_energy(1.0, 600);
  const EnergyRecord below = pile_energy(0.3, 600);
  EXPECT_LT(half.final, 0.7 * half.initial);
  EXPECT_LT(implicit.largest_increase, 0.0);
  EXPECT_LT(half.largest_increase, 5e-6 * half.initial);
  EXPECT_LT(half.total_increase, 2e-5 * half.initial);
  // The "where methods fail" case: below 1/2 the scheme creates energy, systematically.
  EXPECT_GT(below.total_increase, 50.0 * half.total_increase);
  EXPECT_GT(below.largest_increase, 1e-5 * below.initial);
}

// --- driven bodies ----------------------------------------------------------------------------

// A velocity-driven platen pushes a block along a frictional floor: the platen follows its
// imposed motion exactly, whatever the contact force, and the block moves with it.
TEST(Nscd, ImposedVelocityPlatenPushesABlock) {
  WorldOptions o = defaults();
  o.nlgs.tolerance = 1e-10;
  World w(o);
  w.add_body(fixed_box(-0.5, -0.005, 0.5, 0));
  BodyDef platen;
  platen.kind = BodyKind::imposed_velocity;
  platen.vertices = rectangle(-0.011, 0.0005, -0.001, 0.0045); // 1 mm left of the block
  platen.velocity = {0.1, 0.0};
  const auto p = w.add_body(platen);
  const auto block = w.add_body(dynamic_polygon(rectangle(0, 0, 0.005, 0.005)));
  const double x0 = w.position(p).x;
  for (int k = 0; k < 400; ++k) w.step();
  EXPECT_NEAR(w.position(p).x, x0 + 0.1 * w.time(), 1e-12);
  EXPECT_NEAR(w.velocity(block).x, 0.1, 1e-6);
  // in contact: centroids 5 + 2.5 mm apart, less the impact overshoot h (1 - theta) |v|
  const double apart = w.position(block).x - w.position(p).x;
  EXPECT_LE(apart, 0.0075 + 1e-12);
  EXPECT_GE(apart, 0.0075 - o.dt * (1.0 - o.theta) * 0.1 - 1e-12);
  EXPECT_THROW(w.set_imposed_velocity(block, {0, 0}, 0), std::invalid_argument);
  w.set_imposed_velocity(p, {0.0, 0.0}, 0.0);
  for (int k = 0; k < 400; ++k) w.step();
  EXPECT_NEAR(w.velocity(block).x, 0.0, 1e-9); // friction stops it once the platen stops
}

// --- determinism --------------------------------------------------------------------------

std::uint64_t pile_hash(RowOrder order, int threads = 1, int steps = 300,
                        ContactSolverKind solver = ContactSolverKind::nlgs) {
  WorldOptions o = defaults();
  o.contact_solver = solver;
  o.nlgs.tolerance = 1e-5;
  o.nlgs.max_iterations = 100;
  o.nlgs.order = order;
  o.nlgs.threads = threads;
  World w(o);
  testing::add_small_pile(w, 30, 6, 0.045, 11);
  for (int k = 0; k < steps; ++k) w.step();
  return w.state_hash();
}

TEST(Nscd, FinalStateHashIsBitIdenticalRunAfterRun) {
  const std::uint64_t a = pile_hash(RowOrder::fixed);
  EXPECT_EQ(a, pile_hash(RowOrder::fixed));
  const std::uint64_t s = pile_hash(RowOrder::shuffled);
  EXPECT_EQ(s, pile_hash(RowOrder::shuffled));
  EXPECT_NE(a, s); // the order matters, so the hash is sensitive to it
  // Fixed value of this reference scene (x86-64, IEEE double, no fast-math). Change it only
  // with a commit that says why the trajectory changed, with the old and the new value (past
  // changes: docs/notebook/solver.md, "The pinned hashes"). The hash covers positions, angles,
  // velocities, the interfaces and the contact warm start.
  RecordProperty("hash", std::to_string(a));
  EXPECT_EQ(a, 317334936399687842u) << "reference hash: " << a;
}

// The same reference pile with the newton contact solver (default NewtonContactOptions, its
// NLGS fallback the options above). Obtained by running this test on x86-64 (g++ 12, Release,
// no fast-math) and pinning what it printed. It changes with anything that changes the
// trajectory: solver/src/contact/newton_*.cpp (iterations, selection, stopping rule, fallback),
// its default options (the backoff, whose counters the hash covers, and the selection's rules:
// docs/newton.md), the rows' build order or warm start, and whatever changes the NLGS hash
// above. Change it only with a commit that says why, with the old and the new value (past
// changes: docs/notebook/solver.md, "The pinned hashes"). Measured when first pinned: 224 of the
// 300 steps selected the least-energy impulses, 10 fell back to NLGS.
TEST(Nscd, FinalStateHashWithNewtonIsBitIdenticalAndFixed) {
  const std::uint64_t a = pile_hash(RowOrder::fixed, 1, 300, ContactSolverKind::newton);
  EXPECT_EQ(a, pile_hash(RowOrder::fixed, 1, 300, ContactSolverKind::newton));
  EXPECT_NE(a, pile_hash(RowOrder::fixed));
  RecordProperty("hash", std::to_string(a));
  EXPECT_EQ(a, 4255616715980326461u) << "reference hash: " << a;
}

// The partitioned order is one fixed Gauss–Seidel order whatever the number of threads: the
// parts share no mobile body, so sweeping them at once changes nothing.
TEST(Nscd, PartitionedOrderGivesTheSameStateOnOneAndTwoThreads) {
  // (a short run: on a problem this small the threads mostly wait at the barriers)
  const std::uint64_t one = pile_hash(RowOrder::partitioned, 1, 60);
  EXPECT_EQ(one, pile_hash(RowOrder::partitioned, 2, 60));
  EXPECT_NE(one, pile_hash(RowOrder::fixed, 1, 60));
}

} // namespace
} // namespace fracture::solver
