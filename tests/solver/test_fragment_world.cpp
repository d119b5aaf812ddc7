// Fragment-level NSCD (solver/src/worlds/fragment_world.cpp): fragments, interface forces from the
// particle balances, splitting, and the particle-level World as the brute-force twin.
#include "fracture/solver/worlds/fragment_world.hpp"

#include <gtest/gtest.h>

#include "orderings.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "fracture/solver/worlds/event_jump.hpp"
#include "solver/solver_fixtures.hpp"

namespace fracture::solver {
namespace {

using testing::fixed_box;
using testing::rectangle;

// A grid of glued rectangular particles: columns x rows cells of the given widths and heights
// (metres) with their lower-left corner at `origin`. Interfaces are the shared edges.
struct GridGrain {
  std::vector<BodyDef> bodies;
  std::vector<InterfaceDef> interfaces;
  std::vector<std::pair<int, int>> cell; // (column, row) of each body
  double total_mass = 0.0;
};

GridGrain grid_grain(const std::vector<double>& widths, const std::vector<double>& heights,
                     Vec2 origin, law::Material material, double density = 2600.0) {
  GridGrain g;
  const int nc = static_cast<int>(widths.size());
  const int nr = static_cast<int>(heights.size());
  std::vector<double> x(nc + 1, origin.x), y(nr + 1, origin.y);
  for (int i = 0; i < nc; ++i) x[i + 1] = x[i] + widths[i];
  for (int j = 0; j < nr; ++j) y[j + 1] = y[j] + heights[j];
  auto index = [nc](int i, int j) { return static_cast<std::uint32_t>(j * nc + i); };
  for (int j = 0; j < nr; ++j) {
    for (int i = 0; i < nc; ++i) {
      BodyDef d;
      d.vertices = rectangle(x[i], y[j], x[i + 1], y[j + 1]);
      d.density = density;
      g.bodies.push_back(d);
      g.cell.push_back({i, j});
      g.total_mass += density * widths[i] * heights[j];
    }
  }
  for (int j = 0; j < nr; ++j) {
    for (int i = 0; i < nc; ++i) {
      if (i + 1 < nc) {
        InterfaceDef f;
        f.body_a = index(i, j);
        f.body_b = index(i + 1, j);
        f.point = {x[i + 1], 0.5 * (y[j] + y[j + 1])};
        f.normal = {1.0, 0.0};
        f.length = heights[j];
        f.material = material;
        g.interfaces.push_back(f);
      }
      if (j + 1 < nr) {
        InterfaceDef f;
        f.body_a = index(i, j);
        f.body_b = index(i, j + 1);
        f.point = {0.5 * (x[i] + x[i + 1]), y[j + 1]};
        f.normal = {0.0, 1.0};
        f.length = widths[i];
        f.material = material;
        g.interfaces.push_back(f);
      }
    }
  }
  return g;
}

law::Material strong() {
  law::Material m;
  m.sigma0 = 1e9; // nothing breaks
  m.eta = 1.0;
  return m;
}

template <class W> void add_grain(W& world, const GridGrain& g, std::uint32_t first_body) {
  for (const BodyDef& d : g.bodies) world.add_body(d);
  for (InterfaceDef f : g.interfaces) {
    f.body_a += first_body;
    f.body_b += first_body;
    world.add_interface(f);
  }
}

// Force on body b from interface g (World's convention: impulse on b), newtons, world frame.
template <class W>
Vec2 interface_force_on(const W& world, const GluedInterface& g, std::uint32_t b) {
  const double h = world.options().dt;
  const Vec2 n = rotate(Rotation::from_angle(world.angle(g.body_a)), g.normal_a);
  const Vec2 on_b = (1.0 / h) * (g.impulse_n * n + g.impulse_t * perp(n));
  return b == g.body_b ? on_b : -on_b;
}

TEST(FragmentWorld, RefusesBadOptionsAndPolicies) {
  FragmentWorldOptions o;
  o.max_resolves = 0;
  EXPECT_THROW(FragmentWorld{o}, std::invalid_argument);
  o = {};
  o.world.dt = -1.0;
  EXPECT_THROW(FragmentWorld{o}, std::invalid_argument);
  EXPECT_EQ(parse_fracture_policy("resolve"), FracturePolicy::resolve);
  EXPECT_EQ(parse_hinge_policy("rigid"), HingePolicy::rigid);
  EXPECT_THROW(parse_fracture_policy("later"), std::invalid_argument);
  EXPECT_THROW(parse_hinge_policy("hinge"), std::invalid_argument);
  EXPECT_EQ(parse_crack_forces("opening"), CrackForces::opening);
  EXPECT_EQ(parse_crack_forces("coulomb"), CrackForces::coulomb);
  EXPECT_THROW(parse_crack_forces("cone"), std::invalid_argument);
}

TEST(FragmentWorld, GluedParticlesFormOneFragmentWithTheirMassCentroidAndInertia) {
  FragmentWorldOptions o;
  o.hinges = HingePolicy::rigid; // a grid of pinned rectangles is a mechanism (test below)
  FragmentWorld world(o);
  const GridGrain g = grid_grain({0.004, 0.006, 0.005}, {0.005, 0.003}, {0.0, 0.0}, strong());
  add_grain(world, g, 0);
  const std::uint32_t loose =
      world.add_body(testing::dynamic_polygon(rectangle(0.1, 0, 0.11, 0.01)));
  world.step();
  ASSERT_EQ(world.fragment_count(), 2u);
  EXPECT_EQ(world.fragment_bodies(world.fragment_of(0)).size(), 6u);
  EXPECT_EQ(world.fragment_bodies(world.fragment_of(loose)).size(), 1u);
  const std::uint32_t f = world.fragment_of(0);
  EXPECT_NEAR(world.fragment_mass(f), g.total_mass, 1e-12 * g.total_mass);
  // Centroid and polar inertia of the 0.015 x 0.008 rectangle it tiles (uniform density),
  // after one step of free fall: x unchanged, inertia of a rectangle m (a^2 + b^2) / 12.
  EXPECT_NEAR(world.fragment_centroid(f).x, 0.0075, 1e-12);
  const double m = g.total_mass;
  EXPECT_NEAR(world.fragment_inertia(f), m * (0.015 * 0.015 + 0.008 * 0.008) / 12.0,
              1e-12 * m * 1e-4);
  EXPECT_EQ(world.factorizations(), 1u);
  // Free fall is the rigid motion of the whole: every particle has the same velocity.
  for (std::uint32_t b = 0; b < 6; ++b) {
    EXPECT_NEAR(world.velocity(b).y, -9.81 * world.options().dt, 1e-15);
  }
}

// Bricks in running bond: row j has `per_row` bricks of width w (odd rows shifted by w/2, one
// brick fewer), heights per row. Each brick is glued to its side neighbours and to the two
// bricks it overlaps above and below (interfaces at the centre of each overlap), so the grain is
// rigid with pins alone (a plain grid of rectangles pinned at edge midpoints is a mechanism).
GridGrain brick_grain(int per_row, double w, const std::vector<double>& heights, Vec2 origin,
                      law::Material material, double density = 2600.0) {
  GridGrain g;
  struct Brick {
    double x0, x1, y0, y1;
    int row;
  };
  std::vector<Brick> bricks;
  double y = origin.y;
  for (int j = 0; j < static_cast<int>(heights.size()); ++j) {
    const double shift = (j % 2) * 0.5 * w;
    const int count = per_row - (j % 2);
    for (int i = 0; i < count; ++i) {
      bricks.push_back(
          {origin.x + shift + i * w, origin.x + shift + (i + 1) * w, y, y + heights[j], j});
    }
    y += heights[j];
  }
  for (const Brick& b : bricks) {
    BodyDef d;
    d.vertices = rectangle(b.x0, b.y0, b.x1, b.y1);
    d.density = density;
    g.bodies.push_back(d);
    g.cell.push_back({0, b.row});
    g.total_mass += density * (b.x1 - b.x0) * (b.y1 - b.y0);
  }
  for (std::uint32_t a = 0; a < bricks.size(); ++a) {
    for (std::uint32_t b = a + 1; b < bricks.size(); ++b) {
      const Brick& p = bricks[a];
      const Brick& q = bricks[b];
      InterfaceDef f;
      f.body_a = a;
      f.body_b = b;
      f.material = material;
      if (p.row == q.row && std::abs(p.x1 - q.x0) < 1e-12) {
        f.point = {p.x1, 0.5 * (p.y0 + p.y1)};
        f.normal = {1.0, 0.0};
        f.length = p.y1 - p.y0;
      } else if (q.row == p.row + 1) {
        const double lo = std::max(p.x0, q.x0), hi = std::min(p.x1, q.x1);
        if (hi - lo < 1e-12) continue;
        f.point = {0.5 * (lo + hi), p.y1};
        f.normal = {0.0, 1.0};
        f.length = hi - lo;
      } else {
        continue;
      }
      g.interfaces.push_back(f);
    }
  }
  return g;
}

// A glued grain at rest on a wall under gravity: every particle balanced by its interfaces and
// contacts, and across a horizontal cut the interfaces carry the weight above it. The balance
// is exact (to round-off) whatever NLGS left in the contact forces: the interface forces are
// computed from each particle's own balance, which includes m a over the step.
// The particle world's redetection test (Nscd.ARedetectionPutsWhatABodySetInMotionMeetsIntoTheStep)
// on fragments: unglued squares are one-particle fragments, whose motion the fragment hook
// gives (rotation included). The same depths by hand, 1.5 mm without and 1.0 mm with one
// redetection, which solves once more, in the impact step alone.
TEST(FragmentWorld, ARedetectionPutsWhatAFragmentSetInMotionMeetsIntoTheStep) {
  const auto impact = [](int redetections, int* solves_again) {
    FragmentWorldOptions o;
    o.world = testing::test_world_options();
    o.world.gravity = {0.0, 0.0};
    o.world.redetections = redetections;
    FragmentWorld world(o);
    world.add_body(fixed_box(0.011, -0.05, 0.02, 0.05));
    BodyDef a = testing::dynamic_polygon(rectangle(-0.0053, 0.0, -0.0003, 0.005));
    a.velocity = {10.0, 0.0};
    world.add_body(a);
    const auto b = world.add_body(testing::dynamic_polygon(rectangle(0.005, 0.0, 0.010, 0.005)));
    *solves_again = 0;
    for (int k = 0; k < 20; ++k) *solves_again += world.step().redetections;
    return world.position(b).x + 0.0025 - 0.011;
  };
  int off = 0, on = 0;
  EXPECT_NEAR(impact(0, &off), 1.5e-3, 1e-6);
  EXPECT_EQ(off, 0);
  EXPECT_NEAR(impact(1, &on), 1.0e-3, 1e-6);
  EXPECT_EQ(on, 1);
}

TEST(FragmentWorld, GrainAtRestOnAWallCarriesTheWeightAboveEveryCut) {
  FragmentWorldOptions o;
  FragmentWorld world(o);
  const std::vector<double> heights{0.005, 0.004, 0.006, 0.0045};
  const GridGrain g = brick_grain(4, 0.006, heights, {0.0, 0.0}, strong());
  const std::uint32_t floor = world.add_body(fixed_box(-0.01, -0.01, 0.04, 0.0));
  add_grain(world, g, 1);
  FragmentStepReport report;
  std::vector<Vec2> v_before(world.body_count());
  for (int s = 0; s < 400; ++s) {
    for (std::uint32_t b = 0; b < world.body_count(); ++b) v_before[b] = world.velocity(b);
    report = world.step();
  }
  ASSERT_EQ(world.fragment_count(), 2u);
  EXPECT_LT(std::abs(world.velocity(1).y), 1e-6); // at rest
  EXPECT_LT(report.force_residual, 1e-9);         // no mechanism in the brick grain
  EXPECT_LT(report.force_imbalance, 1e-9);        // the wrenches are self-balanced
  const double h = o.world.dt;
  const double weight = g.total_mass * 9.81;
  auto inertia_force = [&](std::uint32_t b) {
    return (world.mass(b) / h) * (world.velocity(b) - v_before[b]);
  };
  // 1. Every particle: interfaces + contacts + weight = m a, to 1e-9 of the grain's weight.
  for (std::uint32_t b = 1; b < world.body_count(); ++b) {
    Vec2 sum = world.constraint_force_on(b) + world.mass(b) * o.world.gravity - inertia_force(b);
    for (const GluedInterface& gi : world.interfaces()) {
      if (gi.body_a == b || gi.body_b == b) sum = sum + interface_force_on(world, gi, b);
    }
    EXPECT_LT(length(sum), 1e-9 * weight) << "body " << b;
  }
  // 2. Cuts between rows: the rows above weigh what the interfaces across the cut carry (less
  // their m a, below 1e-6 W at rest).
  for (int cut = 1; cut < static_cast<int>(heights.size()); ++cut) {
    double above = 0.0;
    Vec2 inertia;
    for (std::uint32_t b = 0; b < g.bodies.size(); ++b) {
      if (g.cell[b].second >= cut) {
        above += world.mass(b + 1) * 9.81;
        inertia = inertia + inertia_force(b + 1);
      }
    }
    Vec2 carried;
    int crossing = 0;
    for (const GluedInterface& gi : world.interfaces()) {
      if (g.cell[gi.body_a - 1].second == cut - 1 && g.cell[gi.body_b - 1].second == cut) {
        carried = carried + interface_force_on(world, gi, gi.body_b);
        ++crossing;
      }
    }
    EXPECT_GE(crossing, 3);
    EXPECT_NEAR(carried.y - inertia.y, above, 1e-9 * weight) << "cut " << cut;
    EXPECT_NEAR(carried.x - inertia.x, 0.0, 1e-9 * weight) << "cut " << cut;
    EXPECT_NEAR(carried.y, above, 1e-6 * weight) << "cut " << cut;
  }
  // 3. The floor carries the whole weight.
  EXPECT_NEAR(-world.constraint_force_on(floor).y, weight, 1e-6 * weight);
}

// A plain grid of rectangles pinned at edge midpoints is a mechanism. HingePolicy::rigid carries
// it rigidly and says so through force_residual (the part of the particles' wrenches no pin
// forces can balance); joint finds its null modes and solves it at particle level (every
// particle its own fragment, every interface a joint row), where the residual is zero.
TEST(FragmentWorld, PinnedRectangleGridIsAMechanismRigidReportsItJointDissolvesIt) {
  const GridGrain g =
      grid_grain({0.004, 0.006, 0.005, 0.0055}, {0.005, 0.004, 0.006}, {0, 0}, strong());
  for (HingePolicy policy : {HingePolicy::rigid, HingePolicy::joint}) {
    FragmentWorldOptions o;
    o.hinges = policy;
    FragmentWorld world(o);
    world.add_body(fixed_box(-0.01, -0.01, 0.03, 0.0));
    add_grain(world, g, 1);
    double residual = 0.0;
    FragmentStepReport r;
    for (int s = 0; s < 50; ++s) {
      r = world.step();
      residual = std::max(residual, r.force_residual);
    }
    if (policy == HingePolicy::rigid) {
      EXPECT_GT(residual, 1e-3);
      EXPECT_EQ(world.fragment_count(), 2u);
    } else {
      EXPECT_EQ(residual, 0.0);
      EXPECT_EQ(world.fragment_count(), 13u);
      EXPECT_EQ(r.interface_rows, g.interfaces.size());
    }
  }
}

// A hinge between two rigid parts (two brick blocks joined by a single interface) is a bridge:
// with joint it is a joint row between two rigid fragments, each with its own factorisation.
TEST(FragmentWorld, BridgeBetweenTwoRigidBlocksIsAJointRow) {
  FragmentWorldOptions o;
  static_cast<void>(o);
  FragmentWorld world(o);
  const GridGrain left = brick_grain(3, 0.006, {0.005, 0.005, 0.005}, {0.0, 0.0}, strong());
  const GridGrain right = brick_grain(3, 0.006, {0.005, 0.005, 0.005}, {0.018, 0.0}, strong());
  add_grain(world, left, 0);
  const auto first_right = static_cast<std::uint32_t>(world.body_count());
  add_grain(world, right, first_right);
  InterfaceDef hinge;
  hinge.body_a = 2; // bottom row, right brick of the left block: [0.012, 0.018] x [0, 0.005]
  hinge.body_b = first_right;
  hinge.point = {0.018, 0.0025};
  hinge.normal = {1.0, 0.0};
  hinge.length = 0.005;
  hinge.material = strong();
  world.add_interface(hinge);
  const FragmentStepReport r = world.step();
  EXPECT_EQ(world.fragment_count(), 2u);
  EXPECT_EQ(r.interface_rows, 1u);
  EXPECT_EQ(world.factorizations(), 2u);
  EXPECT_NE(world.fragment_of(0), world.fragment_of(first_right));
}

// --- A brick wall pulled at both ends: hyperstatic, symmetric ------------------------------

struct PulledWall {
  GridGrain grain;
  std::vector<std::pair<std::uint32_t, Vec2>> loads; // body, force (N)
};

// Brick wall of `rows` rows; the end bricks of every row are pulled outwards with a force
// proportional to their height (a uniform traction of `stress` Pa on the jagged ends).
PulledWall pulled_wall(int per_row, int rows, double stress, law::Material material,
                       double right_factor = 1.0) {
  PulledWall w;
  std::vector<double> heights(rows, 0.005);
  w.grain = brick_grain(per_row, 0.006, heights, {0.0, 0.0}, material);
  const std::size_t n = w.grain.bodies.size();
  for (std::size_t b = 0; b < n; ++b) {
    const auto& v = w.grain.bodies[b].vertices;
    double x0 = 1e9, x1 = -1e9;
    for (const Vec2& p : v) {
      x0 = std::min(x0, p.x);
      x1 = std::max(x1, p.x);
    }
    const bool left =
        std::none_of(w.grain.interfaces.begin(), w.grain.interfaces.end(),
                     [&](const InterfaceDef& f) { return f.body_b == b && f.normal.x > 0.5; });
    const bool right =
        std::none_of(w.grain.interfaces.begin(), w.grain.interfaces.end(),
                     [&](const InterfaceDef& f) { return f.body_a == b && f.normal.x > 0.5; });
    const double force = stress * 0.005; // traction x brick height x 1 m thickness
    if (left) w.loads.push_back({static_cast<std::uint32_t>(b), {-force, 0.0}});
    if (right) w.loads.push_back({static_cast<std::uint32_t>(b), {right_factor * force, 0.0}});
  }
  return w;
}

WorldOptions no_gravity() {
  WorldOptions o;
  o.gravity = {0.0, 0.0};
  return o;
}

// Interface forces (tension positive) of one step from rest, with the fragment solver.
std::vector<law::Force> fragment_forces_of(const PulledWall& w,
                                           HingePolicy hinges = HingePolicy::joint) {
  FragmentWorldOptions o;
  o.hinges = hinges;
  o.world = no_gravity();
  FragmentWorld world(o);
  add_grain(world, w.grain, 0);
  for (const auto& [b, f] : w.loads) world.set_applied_force(b, f, 0.0);
  world.step();
  std::vector<law::Force> out;
  for (std::uint32_t k = 0; k < world.interfaces().size(); ++k)
    out.push_back(world.interface_force_of(k));
  return out;
}

TEST(FragmentWorld, HyperstaticWallUnderSymmetricLoadHasSymmetricLeastEnergyForces) {
  const PulledWall w = pulled_wall(4, 3, 1e5, strong());
  const std::vector<law::Force> f = fragment_forces_of(w);
  // Mirror x -> W - x maps the wall onto itself; interface k (a -> b) maps to the interface
  // between the mirrored bodies, with N equal and, for horizontal interfaces, T reversed.
  const double width = 4 * 0.006;
  auto centre = [&](std::uint32_t b) {
    Vec2 c;
    for (const Vec2& p : w.grain.bodies[b].vertices) c = c + 0.25 * p;
    return c;
  };
  auto body_at = [&](Vec2 c) {
    for (std::uint32_t b = 0; b < w.grain.bodies.size(); ++b) {
      if (length(centre(b) - c) < 1e-9) return static_cast<int>(b);
    }
    return -1;
  };
  double scale = 0.0;
  for (const law::Force& x : f)
    scale = std::max(scale, std::abs(x.normal) + std::abs(x.tangential));
  ASSERT_GT(scale, 0.0);
  int checked = 0;
  for (std::size_t k = 0; k < w.grain.interfaces.size(); ++k) {
    const InterfaceDef& d = w.grain.interfaces[k];
    const Vec2 ca = centre(d.body_a), cb = centre(d.body_b);
    const int ma = body_at({width - ca.x, ca.y}), mb = body_at({width - cb.x, cb.y});
    ASSERT_GE(ma, 0);
    ASSERT_GE(mb, 0);
    for (std::size_t j = 0; j < w.grain.interfaces.size(); ++j) {
      const InterfaceDef& e = w.grain.interfaces[j];
      const bool same = static_cast<int>(e.body_a) == ma && static_cast<int>(e.body_b) == mb;
      const bool swapped = static_cast<int>(e.body_a) == mb && static_cast<int>(e.body_b) == ma;
      if (!same && !swapped) continue;
      EXPECT_NEAR(f[j].normal, f[k].normal, 1e-9 * scale);
      // Horizontal interfaces keep their a -> b order and the mirror flips the x component of
      // the force; vertical ones swap a and b, which flips the y component's sign of "force on
      // b": T changes sign in both cases.
      EXPECT_NEAR(f[j].tangential, -f[k].tangential, 1e-9 * scale);
      ++checked;
    }
  }
  EXPECT_EQ(checked, static_cast<int>(w.grain.interfaces.size()));
  // Every vertical interface is in tension, and every brick is balanced (checked by the solver's
  // residual, which the fixture's one step leaves at round-off).
  for (std::size_t k = 0; k < w.grain.interfaces.size(); ++k) {
    if (w.grain.interfaces[k].normal.x > 0.5) {
      EXPECT_GT(f[k].normal, 0.0);
    }
  }
  // One row alone (collinear pins, carried rigidly: HingePolicy::rigid) is statically
  // determinate along its axis: each joint carries exactly the pull.
  const PulledWall bar = pulled_wall(5, 1, 1e5, strong());
  for (const law::Force& x : fragment_forces_of(bar, HingePolicy::rigid)) {
    EXPECT_NEAR(x.normal, 1e5 * 0.005, 1e-9 * 500.0);
    EXPECT_NEAR(x.tangential, 0.0, 1e-9 * 500.0);
  }
}

// The particle-level World with glue compliance c / S tends to the fragment solver's forces as
// c -> 0 (the stiff limit of elastic interfaces is the least complementary energy), provided
// NLGS is given the iterations the stiffer system needs.
TEST(FragmentWorld, ParticleWorldWithVanishingComplianceConvergesToFragmentForces) {
  const PulledWall w = pulled_wall(4, 3, 1e5, strong());
  const std::vector<law::Force> reference = fragment_forces_of(w);
  double norm = 0.0;
  for (const law::Force& f : reference) norm += f.normal * f.normal + f.tangential * f.tangential;
  norm = std::sqrt(norm);
  std::vector<double> errors;
  std::vector<int> iterations;
  for (double c : {1e-9, 1e-10, 1e-11, 1e-12}) {
    WorldOptions o = no_gravity();
    o.nlgs.max_iterations = 200000;
    o.nlgs.tolerance = 1e-13;
    World compliant(o);
    for (const BodyDef& d : w.grain.bodies) compliant.add_body(d);
    for (InterfaceDef f : w.grain.interfaces) {
      f.compliance = c;
      compliant.add_interface(f);
    }
    for (const auto& [b, f] : w.loads) compliant.set_applied_force(b, f, 0.0);
    const StepReport r = compliant.step();
    iterations.push_back(r.solve.iterations);
    double err = 0.0;
    for (std::size_t k = 0; k < reference.size(); ++k) {
      const GluedInterface& g = compliant.interfaces()[k];
      const law::Force f = interface_force(g.impulse_n, g.impulse_t, o.dt);
      err += std::pow(f.normal - reference[k].normal, 2) +
             std::pow(f.tangential - reference[k].tangential, 2);
    }
    errors.push_back(std::sqrt(err) / norm);
  }
  for (std::size_t i = 0; i < errors.size(); ++i) {
    std::printf("compliance 1e-%zu m^3/N: relative force error %.3e after %d NLGS sweeps\n", 9 + i,
                errors[i], iterations[i]);
  }
  for (std::size_t i = 1; i < errors.size(); ++i) EXPECT_LT(errors[i], errors[i - 1]);
  EXPECT_LT(errors.back(), 1e-2);
  EXPECT_GT(errors.front(), 1e-3); // the comparison is not vacuous: compliance matters
}

// --- Fracture, splitting, ordering ----------------------------------------------------------

law::Material weak() {
  law::Material m;
  m.sigma0 = 1e5; // Pa
  m.r = 0.5;
  m.m = 1.0;
  m.eta = 0.05; // s
  m.mu = 0.5;
  return m;
}

// A fracture event: the step it ended and the two bodies, in the scene's original numbering.
struct Event {
  std::int64_t step = 0;
  std::uint32_t a = 0, b = 0;
  friend bool operator<(const Event& x, const Event& y) {
    return std::tie(x.step, x.a, x.b) < std::tie(y.step, y.a, y.b);
  }
  friend bool operator==(const Event&, const Event&) = default;
};

// The pulled wall with the pull ramped at `rate` Pa/s, bodies renumbered by `perm` (new index
// of original body i) and interfaces given in `order` (with a and b swapped when `swap[k]`).
// Runs `steps` steps and returns the fracture sequence in original numbering.
struct FractureRun {
  std::vector<Event> events;
  std::int64_t first_contact_step = -1; ///< first step with a contact row (pieces touching)
  /// Events of steps before the first contact.
  std::vector<Event> before_contact() const {
    std::vector<Event> out;
    for (const Event& e : events) {
      if (first_contact_step < 0 || e.step < first_contact_step) out.push_back(e);
    }
    return out;
  }
};

template <class W, class Options>
FractureRun pulled_wall_fractures(const Options& options, const std::vector<std::uint32_t>& perm,
                                  const std::vector<std::uint32_t>& order,
                                  const std::vector<bool>& swap, int steps, double rate) {
  // Loads per unit stress; the right end pulls 15 % harder, so that no two interfaces are
  // mirror images carrying equal forces (a tie that round-off would decide).
  const PulledWall w = pulled_wall(4, 3, 1.0, weak(), 1.15);
  W world(options);
  std::vector<std::uint32_t> original(perm.size());
  for (std::uint32_t i = 0; i < perm.size(); ++i) original[perm[i]] = i;
  for (std::uint32_t j = 0; j < perm.size(); ++j) world.add_body(w.grain.bodies[original[j]]);
  for (std::size_t i = 0; i < order.size(); ++i) {
    InterfaceDef f = w.grain.interfaces[order[i]];
    f.body_a = perm[f.body_a];
    f.body_b = perm[f.body_b];
    if (swap[i]) {
      std::swap(f.body_a, f.body_b);
      f.normal = -f.normal;
    }
    world.add_interface(f);
  }
  std::vector<Event> events;
  std::int64_t first_contact_step = -1;
  for (int s = 0; s < steps; ++s) {
    const double stress = rate * world.time();
    for (const auto& [b, f] : w.loads) world.set_applied_force(perm[b], stress * f, 0.0);
    const auto report = world.step();
    if (report.contact_points > 0 && first_contact_step < 0) first_contact_step = s;
  }
  for (const GluedInterface& g : world.interfaces()) {
    if (g.intact) continue;
    const std::uint32_t a = original[g.body_a], b = original[g.body_b];
    events.push_back({g.broken_at_step, std::min(a, b), std::max(a, b)});
  }
  std::sort(events.begin(), events.end());
  return {events, first_contact_step};
}

using test_support::Ordering;
using test_support::ordering;

std::string describe(const std::vector<Event>& events, std::size_t count = 30) {
  // (a stream, not string concatenation: g++ 12 at -O3 warns falsely on the latter, -Wrestrict)
  std::ostringstream s;
  for (std::size_t i = 0; i < std::min(count, events.size()); ++i) {
    s << "(" << events[i].step << ": " << events[i].a << "-" << events[i].b << ") ";
  }
  s << "... " << events.size() << " in all";
  return s.str();
}

// Interface forces of least complementary energy are unique, so the fragment solver breaks the
// same interfaces at the same steps whatever the numbering of particles and interfaces, the
// orientation of each interface and the NLGS row order. That holds while the rows between
// fragments have a unique solution: once pieces touch (a broken pair is in face contact, next
// to a joint), the contact problem is hyperstatic and its forces, hence later fracture times,
// depend on the order again, by a step or two. The test checks the first part exactly and shows
// the second; the particle-level World depends on the order from the first fracture on.
TEST(FragmentWorld, FractureSequenceDoesNotDependOnParticleInterfaceOrContactOrder) {
  const PulledWall w = pulled_wall(4, 3, 1.0, weak(), 1.15);
  const std::size_t nb = w.grain.bodies.size(), ni = w.grain.interfaces.size();
  const int steps = 700;
  const double rate = 4e5; // Pa/s
  FragmentWorldOptions fo;
  fo.world = no_gravity();
  fo.world.nlgs.tolerance = 1e-10;
  fo.world.nlgs.max_iterations = 5000;
  const Ordering identity = ordering(nb, ni, 0);
  const FractureRun reference = pulled_wall_fractures<FragmentWorld>(
      fo, identity.perm, identity.order, identity.swap, steps, rate);
  ASSERT_GE(reference.before_contact().size(), 2u) << "several fractures before pieces touch";
  ASSERT_GT(reference.first_contact_step, 0);
  std::printf("fragment solver, original order: %s (first contact at step %lld)\n",
              describe(reference.events).c_str(),
              static_cast<long long>(reference.first_contact_step));
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Ordering o = ordering(nb, ni, seed);
    FragmentWorldOptions shuffled = fo;
    shuffled.world.nlgs.order = RowOrder::shuffled; // contact (row) order too
    shuffled.world.nlgs.shuffle_seed = seed;
    const FractureRun run =
        pulled_wall_fractures<FragmentWorld>(shuffled, o.perm, o.order, o.swap, steps, rate);
    EXPECT_EQ(run.first_contact_step, reference.first_contact_step);
    EXPECT_EQ(run.before_contact(), reference.before_contact()) << "seed " << seed;
    std::printf("fragment solver, shuffle %llu:      %s\n", static_cast<unsigned long long>(seed),
                describe(run.events).c_str());
  }
  // The particle-level World (default cap 500, tolerance 1e-4): its interface forces are where
  // NLGS stopped on a hyperstatic cluster, so the order shows from the first fracture on.
  const WorldOptions wo = no_gravity();
  const FractureRun particle =
      pulled_wall_fractures<World>(wo, identity.perm, identity.order, identity.swap, steps, rate);
  ASSERT_FALSE(particle.events.empty());
  std::printf("particle World, original order:  %s\n", describe(particle.events).c_str());
  std::int64_t earliest = particle.events.front().step, latest = earliest;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Ordering o = ordering(nb, ni, seed);
    const FractureRun run = pulled_wall_fractures<World>(wo, o.perm, o.order, o.swap, steps, rate);
    ASSERT_FALSE(run.events.empty());
    std::printf("particle World, shuffle %llu:       %s\n", static_cast<unsigned long long>(seed),
                describe(run.events).c_str());
    earliest = std::min(earliest, run.events.front().step);
    latest = std::max(latest, run.events.front().step);
  }
  std::printf("particle World: first fracture between steps %lld and %lld; fragment solver: %lld\n",
              static_cast<long long>(earliest), static_cast<long long>(latest),
              static_cast<long long>(reference.events.front().step));
  EXPECT_GE(latest - earliest, 10); // the particle World's first fracture moves with the order
}

// A spinning bar breaks under its own centripetal tension; the pieces inherit the rigid
// velocity field (V + w x (X_new - X_f), same w), so momentum and angular momentum are kept.
TEST(FragmentWorld, PiecesOfASplitInheritTheRigidVelocityField) {
  FragmentWorldOptions o;
  o.world = no_gravity();
  o.hinges = HingePolicy::rigid; // a bar of collinear pins is carried rigidly
  FragmentWorld world(o);
  law::Material m = weak();
  m.sigma0 = 50.0;           // Pa: the centripetal tension breaks the bar in its first step
  const double omega = 20.0; // rad/s
  const GridGrain bar = grid_grain({0.01, 0.01, 0.01, 0.01}, {0.01}, {-0.02, -0.005}, m);
  for (BodyDef d : bar.bodies) {
    Vec2 c;
    for (const Vec2& p : d.vertices) c = c + 0.25 * p;
    d.velocity = omega * perp(c);
    d.angular_velocity = omega;
    world.add_body(d);
  }
  for (const InterfaceDef& f : bar.interfaces) world.add_interface(f);
  const FragmentStepReport r = world.step();
  EXPECT_GE(r.broken_this_step, 1u);
  EXPECT_GT(world.fragment_count(), 1u);
  // The centripetal tension is largest at the middle joint: it breaks.
  EXPECT_FALSE(world.interfaces()[1].intact);
  for (std::uint32_t b = 0; b < world.body_count(); ++b) {
    const Vec2 expected = omega * perp(world.position(b));
    EXPECT_NEAR(world.velocity(b).x, expected.x, 1e-12);
    EXPECT_NEAR(world.velocity(b).y, expected.y, 1e-12);
    EXPECT_NEAR(world.angular_velocity(b), omega, 1e-12);
  }
  // The kinetic energy of the free spin is kept through the split.
  double ke = 0.0;
  for (const BodyDef& d : bar.bodies) {
    Vec2 c;
    for (const Vec2& p : d.vertices) c = c + 0.25 * p;
    const double mass = 2600.0 * 1e-4;
    ke += 0.5 * mass * omega * omega * dot(c, c) + 0.5 * (mass * 2e-4 / 12.0) * omega * omega;
  }
  EXPECT_NEAR(world.kinetic_energy(), ke, 1e-12 * ke);
}

// A particle hanging by one interface: `joint` lets it turn about the pin (as the particle-level
// World does), `rigid` carries it with its fragment and reports the unbalanced moment.
TEST(FragmentWorld, HingePoliciesTurnOrCarryAParticleHeldByOneInterface) {
  auto run = [](HingePolicy policy, double& turned, double& residual, std::size_t& joints) {
    FragmentWorldOptions o;
    o.world = no_gravity();
    o.hinges = policy;
    FragmentWorld world(o);
    // A rigid block of bricks in running bond and one square hanging from the right side of
    // the bottom row's right brick (body 1, [0.01, 0.02] x [0, 0.01]) by a single interface.
    const GridGrain block = brick_grain(2, 0.01, {0.01, 0.01, 0.01}, {0.0, 0.0}, strong());
    add_grain(world, block, 0);
    const std::uint32_t hanging =
        world.add_body(testing::dynamic_polygon(rectangle(0.02, 0.0, 0.03, 0.01)));
    InterfaceDef pin;
    pin.body_a = 1;
    pin.body_b = hanging;
    pin.point = {0.02, 0.005};
    pin.normal = {1.0, 0.0};
    pin.length = 0.01;
    pin.material = strong();
    world.add_interface(pin);
    world.set_applied_force(hanging, {0.0, 0.0}, 1e-3); // a torque on the hanging square
    FragmentStepReport r;
    residual = 0.0;
    for (int s = 0; s < 20; ++s) {
      r = world.step();
      residual = std::max(residual, r.force_residual);
    }
    turned = world.angle(hanging) - world.angle(0);
    joints = r.interface_rows;
  };
  double turned = 0, residual = 0;
  std::size_t joints = 0;
  run(HingePolicy::joint, turned, residual, joints);
  EXPECT_EQ(joints, 1u);
  EXPECT_GT(std::abs(turned), 1e-6);
  EXPECT_LT(residual, 1e-9);
  run(HingePolicy::rigid, turned, residual, joints);
  EXPECT_EQ(joints, 0u);
  EXPECT_LT(std::abs(turned), 1e-12);
  EXPECT_GT(residual, 1e-3);
}

// Two particles, one a fixed wall, pulled apart by a ramp: the interface is a joint row in both
// solvers (an interface to a wall never belongs to a fragment), so both break at the same step,
// within two steps of the closed-form rupture time of the ramp (paper §3.1).
TEST(FragmentWorld, InterfaceSceneBreaksAtTheSameStepAsTheParticleWorldAndTheClosedForm) {
  const law::Material m = weak();
  const double rate = 2e6; // Pa/s on S = 0.01 m^2
  auto setup = [&](auto& world) {
    world.add_body(fixed_box(-0.01, 0.0, 0.0, 0.01));
    const std::uint32_t b =
        world.add_body(testing::dynamic_polygon(rectangle(0.0, 0.0, 0.01, 0.01)));
    InterfaceDef f;
    f.body_a = 0;
    f.body_b = b;
    f.point = {0.0, 0.005};
    f.normal = {1.0, 0.0};
    f.length = 0.01;
    f.material = m;
    world.add_interface(f);
    return b;
  };
  FragmentWorldOptions fo;
  fo.world = no_gravity();
  FragmentWorld fragment(fo);
  World particle(no_gravity());
  const std::uint32_t bf = setup(fragment), bp = setup(particle);
  std::int64_t broke_f = -1, broke_p = -1;
  for (int s = 0; s < 4000 && (broke_f < 0 || broke_p < 0); ++s) {
    const double force = rate * 0.01 * (fragment.time() + 0.5 * fo.world.dt);
    fragment.set_applied_force(bf, {force, 0.0}, 0.0);
    particle.set_applied_force(bp, {force, 0.0}, 0.0);
    if (fragment.step().broken_this_step > 0 && broke_f < 0) broke_f = s;
    if (particle.step().broken_this_step > 0 && broke_p < 0) broke_p = s;
  }
  ASSERT_GE(broke_f, 0);
  EXPECT_EQ(broke_f, broke_p);
  const law::AnalyticFracture exact = law::ramp_fracture(m, rate, 0.0);
  EXPECT_NEAR(static_cast<double>(broke_f) * fo.world.dt, exact.rupture_time, 2.0 * fo.world.dt);
}

// Several interfaces breaking in one step. A wall in tension breaks its first joints; the load
// they shed then overloads their neighbours. `defer` breaks those at the next steps (one
// generation per step); `resolve` restarts the step until nothing more breaks, so the whole
// cascade falls in one step. Both reach the same first fracture step.
TEST(FragmentWorld, ResolvePolicyCompletesACascadeWithinTheStepDeferSpreadsIt) {
  auto run = [](FracturePolicy policy, std::int64_t& first, std::size_t& at_first, int& passes) {
    FragmentWorldOptions o;
    o.world = no_gravity();
    o.world.nlgs.tolerance = 1e-10;
    o.fracture = policy;
    FragmentWorld world(o);
    const PulledWall w = pulled_wall(4, 3, 1.0, weak(), 1.15);
    add_grain(world, w.grain, 0);
    first = -1;
    at_first = 0;
    passes = 0;
    for (int s = 0; s < 700 && first < 0; ++s) {
      const double stress = 4e5 * world.time();
      for (const auto& [b, f] : w.loads) world.set_applied_force(b, stress * f, 0.0);
      const FragmentStepReport r = world.step();
      if (r.broken_this_step > 0) {
        first = s;
        at_first = r.broken_this_step;
        passes = r.passes;
      }
    }
  };
  std::int64_t first_defer = 0, first_resolve = 0;
  std::size_t n_defer = 0, n_resolve = 0;
  int passes_defer = 0, passes_resolve = 0;
  run(FracturePolicy::defer, first_defer, n_defer, passes_defer);
  run(FracturePolicy::resolve, first_resolve, n_resolve, passes_resolve);
  EXPECT_EQ(first_defer, first_resolve);
  EXPECT_EQ(passes_defer, 1);
  EXPECT_GT(passes_resolve, 1);
  EXPECT_GT(n_resolve, n_defer);
  std::printf("first fracture step %lld: defer breaks %zu, resolve breaks %zu in %d passes\n",
              static_cast<long long>(first_defer), n_defer, n_resolve, passes_resolve);
}

// A step whose damage update splits fragments after the solve renumbers them; the rows of its
// local problem (the FCLib export) still refer to the solve's fragments, whose velocities and
// inverse masses the world keeps for it (mixed with the new fragments' ones, the exported W and q
// would be wrong).
TEST(FragmentWorld, LocalProblemOfAStepThatSplitsFragmentsIsTheSolvedOne) {
  FragmentWorldOptions o;
  o.world = no_gravity();
  FragmentWorld world(o);
  const PulledWall w = pulled_wall(4, 3, 1.0, weak(), 1.15);
  add_grain(world, w.grain, 0);
  int checked = 0;
  for (int s = 0; s < 900 && checked < 3; ++s) {
    const double stress = 4e5 * world.time();
    for (const auto& [b, f] : w.loads) world.set_applied_force(b, stress * f, 0.0);
    const std::size_t fragments_before = world.fragment_count();
    const FragmentStepReport r = world.step();
    if (r.broken_this_step == 0 || r.contact_points == 0) continue;
    if (world.fragment_count() == fragments_before) continue; // no split, nothing renumbered
    const LocalProblem p = world.last_local_problem();
    EXPECT_TRUE(p.velocity_form_missing.empty()) << "step " << s << ": " << p.velocity_form_missing;
    EXPECT_EQ(p.rows.size(), r.contact_points + r.interface_rows) << "step " << s;
    ++checked;
  }
  EXPECT_GE(checked, 1) << "no step split fragments while it had contact rows";
}

// The interface-force stage runs fragments on force_threads threads; each fragment is
// solved alone, so one and two threads give the same fracture sequence and the same final bits
// on a wall that splits into many fragments (which is when several run at once).
TEST(FragmentWorld, OneAndTwoForceThreadsGiveTheSameFracturesAndBits) {
  const PulledWall w = pulled_wall(4, 3, 1.0, weak(), 1.15);
  const Ordering identity = ordering(w.grain.bodies.size(), w.grain.interfaces.size(), 0);
  std::vector<FractureRun> runs;
  for (int threads : {1, 2}) {
    FragmentWorldOptions fo;
    fo.world = no_gravity();
    fo.force_threads = threads;
    runs.push_back(pulled_wall_fractures<FragmentWorld>(fo, identity.perm, identity.order,
                                                        identity.swap, 700, 4e5));
  }
  ASSERT_GE(runs[0].events.size(), 4u) << "the wall must split into several fragments";
  EXPECT_EQ(runs[0].events, runs[1].events)
      << describe(runs[0].events) << " vs " << describe(runs[1].events);
  auto hash = [](int threads) {
    FragmentWorldOptions o;
    o.force_threads = threads;
    FragmentWorld world(o);
    world.add_body(fixed_box(-0.01, -0.01, 0.04, 0.0));
    for (int k = 0; k < 3; ++k) {
      const GridGrain g =
          brick_grain(4, 0.006, {0.005, 0.004, 0.006}, {0.0, 0.0005 + 0.02 * k}, weak());
      add_grain(world, g, static_cast<std::uint32_t>(world.body_count()));
    }
    for (int s = 0; s < 300; ++s) world.step();
    return world.state_hash();
  };
  EXPECT_EQ(hash(1), hash(2));
  FragmentWorldOptions bad;
  bad.force_threads = 0;
  EXPECT_THROW(FragmentWorld{bad}, std::invalid_argument);
}

TEST(FragmentWorld, FinalStateHashIsBitIdenticalRunAfterRun) {
  auto run = [] {
    FragmentWorldOptions o;
    FragmentWorld world(o);
    world.add_body(fixed_box(-0.01, -0.01, 0.04, 0.0));
    const GridGrain g = brick_grain(4, 0.006, {0.005, 0.004, 0.006}, {0.0, 0.0005}, weak());
    add_grain(world, g, 1);
    for (int s = 0; s < 300; ++s) world.step();
    return world.state_hash();
  };
  EXPECT_EQ(run(), run());
}

// Fixed final states of reference scenes. x86-64, IEEE double, no fast-math. Change a value only
// with a commit that says why the trajectory changed, with the old and the new value (the
// values' past changes: docs/notebook/solver.md, "The pinned hashes"). The hash covers
// positions, angles, velocities, the interfaces and the contact warm start. Of these scenes only
// resolve + joint moves a pair faster than the anticipation distance per step, so only it
// depends on WorldOptions::anticipate_motion.
// (1) Three brick grains dropped on a floor and stacked: contacts between fragments and walls.
std::uint64_t dropped_bricks_hash(ContactSolverKind solver = ContactSolverKind::nlgs) {
  FragmentWorldOptions o;
  o.world.contact_solver = solver;
  FragmentWorld world(o);
  world.add_body(fixed_box(-0.01, -0.01, 0.04, 0.0));
  for (int k = 0; k < 3; ++k) {
    const GridGrain g =
        brick_grain(4, 0.006, {0.005, 0.004, 0.006}, {0.0, 0.0005 + 0.02 * k}, weak());
    add_grain(world, g, static_cast<std::uint32_t>(world.body_count()));
  }
  std::size_t contacts = 0;
  for (int s = 0; s < 300; ++s) contacts = std::max(contacts, world.step().contact_points);
  EXPECT_GT(contacts, 8u);
  return world.state_hash();
}

// (2) The pulled wall under a ramped pull, with each fracture and hinge policy: cascades
// (resolve restarts), hinges between pieces (joint rows) or pinned pieces carried rigidly.
std::uint64_t pulled_wall_hash(FracturePolicy fracture, HingePolicy hinges,
                               ContactSolverKind solver = ContactSolverKind::nlgs,
                               CrackForces cracks = CrackForces::coulomb) {
  const PulledWall w = pulled_wall(4, 3, 1.0, weak(), 1.15);
  FragmentWorldOptions o;
  o.cracks = cracks;
  o.world.contact_solver = solver;
  o.fracture = fracture;
  o.hinges = hinges;
  FragmentWorld world(o);
  add_grain(world, w.grain, 0);
  std::size_t broken = 0, joints = 0;
  for (int s = 0; s < 700; ++s) {
    for (const auto& [b, f] : w.loads) world.set_applied_force(b, 4e5 * world.time() * f, 0.0);
    const FragmentStepReport r = world.step();
    broken += r.broken_this_step;
    joints = std::max(joints, r.interface_rows);
  }
  EXPECT_GE(broken, 4u);
  if (hinges == HingePolicy::joint) {
    EXPECT_GT(joints, 0u) << "no joint row was exercised";
  }
  return world.state_hash();
}

TEST(FragmentWorld, FinalStateHashesOfTheReferenceScenesAreFixed) {
  const std::uint64_t bricks = dropped_bricks_hash();
  const std::uint64_t defer_joint = pulled_wall_hash(FracturePolicy::defer, HingePolicy::joint);
  const std::uint64_t resolve_joint = pulled_wall_hash(FracturePolicy::resolve, HingePolicy::joint);
  const std::uint64_t defer_rigid = pulled_wall_hash(FracturePolicy::defer, HingePolicy::rigid);
  RecordProperty("dropped_bricks", std::to_string(bricks));
  EXPECT_EQ(bricks, 11612631890083523592u) << "reference hash: " << bricks;
  EXPECT_EQ(defer_joint, 13706683411650969866u) << "reference hash: " << defer_joint;
  EXPECT_EQ(resolve_joint, 5657501006400316478u) << "reference hash: " << resolve_joint;
  // defer + rigid: its pieces carry particles hanging by one interface (mechanisms), whose
  // forces come from the deflated solve (FragmentForceSolver::Path::deflated: exact, where
  // K + eps I with two refinement steps leaves ~1e-9 of the force,
  // tests/solver/test_fragment_forces.cpp), and it is the one wall with cracks inside its
  // fragments, whose forces are held in their Coulomb cones (CrackForces::coulomb); the opening
  // rule gives the value pinned next.
  EXPECT_EQ(defer_rigid, 2937147504869232353u) << "reference hash: " << defer_rigid;
  const std::uint64_t opening = pulled_wall_hash(FracturePolicy::defer, HingePolicy::rigid,
                                                 ContactSolverKind::nlgs, CrackForces::opening);
  EXPECT_EQ(opening, 13722490631330191686u) << "reference hash: " << opening;
}

// The same reference scenes with the newton contact solver (newton_contact.hpp, default
// NewtonContactOptions; its NLGS fallback is the scene's default NLGS). Obtained by running this
// test on x86-64 (g++ 12, Release, no fast-math) and pinning what it printed. They change with
// anything that changes the trajectory: the Newton solver's iterations, selection or stopping
// rule (solver/src/contact/newton_*.cpp), its default options (the backoff, whose counters the
// hash covers; the selection's slack, damping, threshold factor, carried multipliers and
// flat-dof escape: docs/newton.md, "The selection in the hold and on the ramp"), the row build
// order or warm start, the anticipation by the motion, the force solve's deflation and the
// cracks' Coulomb cones, and everything that changes the NLGS hashes above. Change a value only
// with a commit that says why, with the old and the new value (past changes:
// docs/notebook/solver.md, "The pinned hashes"). Measured when first pinned: the dropped bricks
// selected the least-energy impulses on 298 of 300 steps and fell back to NLGS on 1; the pulled
// wall has rows on ~165 of 700 steps and fell back on 15 (defer, joint), 23 (resolve, joint) and
// 0 (defer, rigid: rows on 6 steps only), so NLGS changes reach these hashes too.
TEST(FragmentWorld, FinalStateHashesOfTheReferenceScenesWithNewtonAreFixed) {
  const ContactSolverKind n = ContactSolverKind::newton;
  const std::uint64_t bricks = dropped_bricks_hash(n);
  const std::uint64_t defer_joint = pulled_wall_hash(FracturePolicy::defer, HingePolicy::joint, n);
  const std::uint64_t resolve_joint =
      pulled_wall_hash(FracturePolicy::resolve, HingePolicy::joint, n);
  const std::uint64_t defer_rigid = pulled_wall_hash(FracturePolicy::defer, HingePolicy::rigid, n);
  EXPECT_EQ(bricks, dropped_bricks_hash(n)) << "not deterministic";
  EXPECT_NE(bricks, dropped_bricks_hash()) << "the solver choice must show in the hash";
  RecordProperty("dropped_bricks_newton", std::to_string(bricks));
  EXPECT_EQ(bricks, 7886547760925291227u) << "reference hash: " << bricks;
  EXPECT_EQ(defer_joint, 9075821226664904987u) << "reference hash: " << defer_joint;
  EXPECT_EQ(resolve_joint, 8863374498304610331u) << "reference hash: " << resolve_joint;
  EXPECT_EQ(defer_rigid, 12712821459458377222u) << "reference hash: " << defer_rigid;
  const std::uint64_t opening =
      pulled_wall_hash(FracturePolicy::defer, HingePolicy::rigid, n, CrackForces::opening);
  EXPECT_EQ(opening, 17223007950645443810u) << "reference hash: " << opening;
}

// --- Event jump (event_jump.hpp) --------------------------------------------------------------

// The pulled wall without gravity and with a balanced pull held at `stress`: at rest, it creeps
// to delayed fracture through damage alone.
struct HeldPull {
  PulledWall wall = pulled_wall(4, 3, 1.0, weak(), 1.0);
  FragmentWorld world;
  explicit HeldPull(double stress, const FragmentWorldOptions& o) : world(o) {
    add_grain(world, wall.grain, 0);
    for (const auto& [b, f] : wall.loads) world.set_applied_force(b, stress * f, 0.0);
  }
  double max_speed() const {
    double v = 0.0;
    for (std::uint32_t b = 0; b < world.body_count(); ++b)
      v = std::max(v, length(world.velocity(b)));
    return v;
  }
  // The first fracture: its time and the interfaces that broke at it.
  std::pair<double, std::vector<std::uint32_t>> first_fracture() const {
    double t = 1e300;
    for (const GluedInterface& g : world.interfaces()) {
      if (!g.intact) t = std::min(t, g.broken_at_time);
    }
    std::vector<std::uint32_t> which;
    for (std::uint32_t k = 0; k < world.interfaces().size(); ++k) {
      const GluedInterface& g = world.interfaces()[k];
      if (!g.intact && g.broken_at_time == t) which.push_back(k);
    }
    return {t, which};
  }
};

FragmentWorldOptions held_pull_options() {
  FragmentWorldOptions o;
  o.world = no_gravity();
  return o;
}

// Stepped to its first fracture, and stepped only until quiet then jumped straight to it: the
// same interfaces break, at the same time to within a step (the stepped run resolves the
// fracture instant inside its step with the same closed form, so the two differ only by the
// damage accumulated before the sample came to rest).
TEST(FragmentWorld, JumpToTheFirstFractureOfAHeldPullAgreesWithStepping) {
  const double stress = 9.0e4; // Pa: above the damage surface, below the fracture surface
  HeldPull stepped(stress, held_pull_options());
  int plain_steps = 0;
  while (plain_steps < 8000 && stepped.world.step().broken_this_step == 0) ++plain_steps;
  const auto [t_step, which_step] = stepped.first_fracture();
  ASSERT_FALSE(which_step.empty()) << "the held pull must break within 8000 steps";

  HeldPull jumped(stress, held_pull_options());
  QuietDetector quiet(QuietOptions{});
  int steps = 0;
  for (; steps < 1000; ++steps) {
    jumped.world.step();
    if (quiet.observe(jumped.world.time(), jumped.max_speed(), jumped.world.interfaces(), true))
      break;
  }
  ASSERT_LT(steps, 1000) << "the balanced pull never came to rest";
  const double wait = jumped.world.next_fracture_in();
  ASSERT_TRUE(std::isfinite(wait));
  ASSERT_GT(wait, 0.0);
  EXPECT_GT(jumped.world.advance_at_rest(wait), 0u) << "the jump ends at the first fracture";
  const auto [t_jump, which_jump] = jumped.first_fracture();
  const double dt = jumped.world.options().dt;
  EXPECT_NEAR(t_jump, t_step, dt);
  EXPECT_EQ(which_jump, which_step);
  EXPECT_NEAR(jumped.world.time(), t_jump, 1e-12);
  EXPECT_LT(steps * 10, plain_steps) << "the jump must save most of the steps";
  RecordProperty("plain_steps", plain_steps);
  RecordProperty("steps_before_jump", steps);
  // The next step regroups the fragments and goes on from the jump.
  const FragmentStepReport after = jumped.world.step();
  EXPECT_GT(after.fragments, 1u);
}

TEST(FragmentWorld, NothingBreaksBelowTheDamageSurfaceHoweverLongTheJump) {
  HeldPull held(4.0e4, held_pull_options()); // never breaks (stepping above: 4000 steps)
  for (int s = 0; s < 40; ++s) held.world.step();
  EXPECT_TRUE(std::isinf(held.world.next_fracture_in()));
  EXPECT_EQ(held.world.advance_at_rest(1e6), 0u);
  EXPECT_NEAR(held.world.time(), 40 * held.world.options().dt + 1e6, 1e-6);
  for (const GluedInterface& g : held.world.interfaces()) EXPECT_EQ(g.damage, 0.0);
  EXPECT_THROW(held.world.advance_at_rest(0.0), std::invalid_argument);
  EXPECT_THROW(held.world.advance_at_rest(-1.0), std::invalid_argument);
}

// The detector refuses to call a moving sample quiet, needs the whole window, and restarts it
// when the load is not held or the forces change.
TEST(QuietDetector, NeedsTheWholeWindowOfRestAndSteadyForces) {
  QuietOptions o;
  o.speed = 1e-5;
  o.window = 0.01;
  o.force_tolerance = 1e-3;
  QuietDetector q(o);
  std::vector<GluedInterface> glue(2);
  glue[0].impulse_n = 1.0;
  glue[1].impulse_t = 0.5;
  const double h = 5e-4;
  int first_quiet = -1;
  for (int s = 1; s <= 40 && first_quiet < 0; ++s) {
    if (q.observe(s * h, 1e-7, glue, true)) first_quiet = s;
  }
  // steady forces are seen from the second observation on; then the window of 0.01 s = 20 steps
  EXPECT_EQ(first_quiet, 22);
  EXPECT_FALSE(q.observe(41 * h, 2e-5, glue, true)) << "a moving particle ends the rest";
  EXPECT_FALSE(q.observe(42 * h, 1e-7, glue, true));
  EXPECT_FALSE(q.observe(43 * h, 1e-7, glue, false)) << "a load that changes ends the rest";
  glue[0].impulse_n *= 1.01;
  EXPECT_FALSE(q.observe(44 * h, 1e-7, glue, true)) << "forces that change end the rest";
  EXPECT_NEAR(q.last_force_change(), 0.01 / 1.01, 1e-12); // relative to the largest force
  glue[1].intact = false;
  EXPECT_FALSE(q.observe(45 * h, 1e-7, glue, true)) << "a fracture ends the rest";
  QuietOptions bad = o;
  bad.window = 0.0;
  EXPECT_THROW(QuietDetector{bad}, std::invalid_argument);
}

// --- Restoring a saved state (state_archive.hpp) -----------------------------------------------

// The pulled wall, with the pull of pulled_wall_hash, built fresh: the world a checkpoint is
// restored into (the scene rebuilt from its definition).
template <class W> struct PulledWallRun {
  PulledWall wall = pulled_wall(4, 3, 1.0, weak(), 1.15);
  W world;
  template <class Options> explicit PulledWallRun(const Options& o) : world(o) {
    add_grain(world, wall.grain, 0);
  }
  std::size_t step() {
    for (const auto& [b, f] : wall.loads) world.set_applied_force(b, 4e5 * world.time() * f, 0.0);
    return world.step().broken_this_step;
  }
};

// Steps `total` steps in one run, and in a second run saves in the middle of the breakage (after
// half of the steps with fractures), restores into a new world and steps on: the state hash
// after every step must be the same bits in both. Returns the fractures before and after the
// save, so the caller can see that both parts broke interfaces.
template <class W, class Options>
std::pair<std::size_t, std::size_t> expect_restored_run_equals_uninterrupted(const Options& o,
                                                                             int total) {
  std::vector<std::uint64_t> reference;
  std::vector<int> breaking; // steps with fractures
  std::vector<std::size_t> broken_at;
  {
    PulledWallRun<W> run(o);
    for (int s = 0; s < total; ++s) {
      broken_at.push_back(run.step());
      if (broken_at.back() > 0) breaking.push_back(s);
      reference.push_back(run.world.state_hash());
    }
  }
  if (breaking.size() < 2) {
    ADD_FAILURE() << "the wall must break on at least two steps";
    return {0, 0};
  }
  const int at = breaking[breaking.size() / 2]; // saved after `at` steps
  std::size_t before = 0, after = 0;
  for (int s = 0; s < total; ++s) (s < at ? before : after) += broken_at[s];
  StateWriter out;
  double saved_time = 0.0;
  {
    PulledWallRun<W> first(o);
    for (int s = 0; s < at; ++s) first.step();
    first.world.save_state(out);
    saved_time = first.world.time();
    EXPECT_EQ(first.world.state_hash(), reference[at - 1]);
  }
  PulledWallRun<W> second(o);
  StateReader in(out.bytes());
  second.world.restore_state(in);
  EXPECT_TRUE(in.done()) << in.left() << " bytes left unread";
  EXPECT_EQ(second.world.state_hash(), reference[at - 1]) << "restored state differs";
  EXPECT_EQ(second.world.time(), saved_time);
  for (int s = at; s < total; ++s) {
    second.step();
    if (second.world.state_hash() != reference[s]) {
      ADD_FAILURE() << "the restored run parts from the uninterrupted one at step " << s
                    << " (restored after step " << at << ")";
      break;
    }
  }
  return {before, after};
}

TEST(StateRestore, FragmentWorldStepsOnBitForBitThroughFracturesEveryPolicyAndSolver) {
  struct Case {
    FracturePolicy fracture;
    HingePolicy hinges;
    ContactSolverKind solver;
    int backoff;
  };
  const Case cases[] = {
      {FracturePolicy::defer, HingePolicy::joint, ContactSolverKind::nlgs, 0},
      {FracturePolicy::resolve, HingePolicy::joint, ContactSolverKind::nlgs, 0},
      {FracturePolicy::defer, HingePolicy::rigid, ContactSolverKind::nlgs, 0},
      {FracturePolicy::defer, HingePolicy::joint, ContactSolverKind::newton, 4},
  };
  for (const Case& c : cases) {
    FragmentWorldOptions o;
    o.fracture = c.fracture;
    o.hinges = c.hinges;
    o.world.contact_solver = c.solver;
    o.world.newton_backoff_steps = c.backoff;
    SCOPED_TRACE(::testing::Message()
                 << "fracture " << static_cast<int>(c.fracture) << " hinges "
                 << static_cast<int>(c.hinges) << " solver " << static_cast<int>(c.solver));
    // Saved in the middle of the breakage: fractures before and after the save.
    const auto [before, after] = expect_restored_run_equals_uninterrupted<FragmentWorld>(o, 700);
    EXPECT_GT(before, 0u);
    EXPECT_GT(after, 0u);
  }
}

TEST(StateRestore, ParticleWorldStepsOnBitForBitThroughFractures) {
  WorldOptions o;
  const auto [before, after] = expect_restored_run_equals_uninterrupted<World>(o, 700);
  EXPECT_GT(before, 0u);
  EXPECT_GT(after, 0u);
}

TEST(StateRestore, DroppedBricksRestoredAmongContactsStepOnBitForBit) {
  // Contacts between fragments and the floor: the warm start carries the state here.
  auto build = [](FragmentWorld& world) {
    world.add_body(fixed_box(-0.01, -0.01, 0.04, 0.0));
    for (int k = 0; k < 3; ++k) {
      const GridGrain g =
          brick_grain(4, 0.006, {0.005, 0.004, 0.006}, {0.0, 0.0005 + 0.02 * k}, weak());
      add_grain(world, g, static_cast<std::uint32_t>(world.body_count()));
    }
  };
  FragmentWorldOptions o;
  FragmentWorld a(o), b(o);
  build(a);
  build(b);
  std::size_t contacts = 0;
  for (int s = 0; s < 200; ++s) a.step();
  StateWriter out;
  a.save_state(out);
  StateReader in(out.bytes());
  b.restore_state(in);
  for (int s = 0; s < 100; ++s) {
    contacts = std::max(contacts, a.step().contact_points);
    b.step();
    ASSERT_EQ(a.state_hash(), b.state_hash()) << "parted at step " << 200 + s;
  }
  EXPECT_GT(contacts, 8u);
}

TEST(StateRestore, BytesOfAnotherWorldOrTruncatedAreRefusedWithWhatDiffers) {
  FragmentWorldOptions o;
  PulledWallRun<FragmentWorld> run(o);
  for (int s = 0; s < 50; ++s) run.step();
  StateWriter out;
  run.world.save_state(out);
  const std::string& bytes = out.bytes();
  auto message = [](auto&& restore) {
    try {
      restore();
    } catch (const StateError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // Truncated anywhere: refused, never read past the end.
  for (std::size_t cut : {std::size_t{0}, std::size_t{7}, bytes.size() / 2, bytes.size() - 1}) {
    PulledWallRun<FragmentWorld> fresh(o);
    StateReader in(std::string_view(bytes).substr(0, cut));
    EXPECT_NE(message([&] { fresh.world.restore_state(in); }).find("truncated"), std::string::npos)
        << "cut at " << cut;
  }
  // Another world: one body more.
  {
    FragmentWorld other(o);
    add_grain(other, run.wall.grain, 0);
    other.add_body(fixed_box(1.0, 1.0, 1.1, 1.1));
    StateReader in(bytes);
    EXPECT_NE(message([&] { other.restore_state(in); }).find("body count"), std::string::npos);
  }
  // The particle world's bytes into a fragment world.
  {
    WorldOptions wo;
    PulledWallRun<World> particles(wo);
    StateWriter w;
    particles.world.save_state(w);
    PulledWallRun<FragmentWorld> fresh(o);
    StateReader in(w.bytes());
    EXPECT_NE(
        message([&] { fresh.world.restore_state(in); }).find("expected section 'fragment world 2'"),
        std::string::npos);
  }
}

} // namespace
} // namespace fracture::solver
