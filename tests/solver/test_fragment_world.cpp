// Fragment-level NSCD (solver/src/fragment_world.cpp): fragments, interface forces from the
// particle balances, splitting, and the particle-level World as the brute-force twin.
#include "fracture/solver/fragment_world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <vector>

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
template <class W> Vec2 interface_force_on(const W& world, const GluedInterface& g, std::uint32_t b) {
  const double h = world.options().world.dt;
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
}

TEST(FragmentWorld, GluedParticlesFormOneFragmentWithTheirMassCentroidAndInertia) {
  FragmentWorld world(FragmentWorldOptions{});
  const GridGrain g = grid_grain({0.004, 0.006, 0.005}, {0.005, 0.003}, {0.0, 0.0}, strong());
  add_grain(world, g, 0);
  const std::uint32_t loose = world.add_body(testing::dynamic_polygon(rectangle(0.1, 0, 0.11, 0.01)));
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
  EXPECT_NEAR(world.fragment_inertia(f), m * (0.015 * 0.015 + 0.008 * 0.008) / 12.0, 1e-12 * m * 1e-4);
  EXPECT_EQ(world.factorizations(), 1u);
  // Free fall is the rigid motion of the whole: every particle has the same velocity.
  for (std::uint32_t b = 0; b < 6; ++b) {
    EXPECT_NEAR(world.velocity(b).y, -9.81 * world.options().world.dt, 1e-15);
  }
}

// Bricks in running bond: row j has `per_row` bricks of width w (odd rows shifted by w/2, one
// brick fewer), heights per row. Each brick is glued to its side neighbours and to the two
// bricks it overlaps above and below (interfaces at the centre of each overlap), so the grain is
// rigid with pins alone (a plain grid of rectangles pinned at edge midpoints is a mechanism).
GridGrain brick_grain(int per_row, double w, const std::vector<double>& heights, Vec2 origin,
                      law::Material material, double density = 2600.0) {
  GridGrain g;
  struct Brick { double x0, x1, y0, y1; int row; };
  std::vector<Brick> bricks;
  double y = origin.y;
  for (int j = 0; j < static_cast<int>(heights.size()); ++j) {
    const double shift = (j % 2) * 0.5 * w;
    const int count = per_row - (j % 2);
    for (int i = 0; i < count; ++i) {
      bricks.push_back({origin.x + shift + i * w, origin.x + shift + (i + 1) * w, y, y + heights[j], j});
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
  EXPECT_LT(report.force_residual, 1e-9);          // no mechanism in the brick grain
  EXPECT_LT(report.force_imbalance, 1e-9);         // the wrenches are self-balanced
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

// A plain grid of rectangles pinned at edge midpoints is a mechanism: the force solver says so
// through force_residual (the part of the particles' wrenches no pin forces can balance).
TEST(FragmentWorld, PinnedRectangleGridIsAMechanismAndReportsItsResidual) {
  FragmentWorld world(FragmentWorldOptions{});
  const GridGrain g = grid_grain({0.004, 0.006, 0.005, 0.0055}, {0.005, 0.004, 0.006}, {0, 0}, strong());
  world.add_body(fixed_box(-0.01, -0.01, 0.03, 0.0));
  add_grain(world, g, 1);
  double residual = 0.0;
  for (int s = 0; s < 50; ++s) residual = std::max(residual, world.step().force_residual);
  EXPECT_GT(residual, 1e-3);
}

} // namespace
} // namespace fracture::solver
