// Shapes and scenes shared by the solver tests (plain data, no test logic).
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "fracture/solver/worlds/particle_world.hpp"

namespace fracture::solver::testing {

/// Regular n-gon of circumradius R centred at c, first vertex at angle phase.
/// The step options the particle-world tests are written against: dt 5e-4 s, NLGS to 1e-8 in at
/// most 200 sweeps, the rest WorldOptions' defaults.
inline WorldOptions test_world_options() {
  WorldOptions o;
  o.dt = 5e-4;
  o.nlgs.tolerance = 1e-8;
  o.nlgs.max_iterations = 200;
  return o;
}

inline std::vector<Vec2> regular_polygon(int n, double radius, Vec2 c, double phase = 0.0) {
  std::vector<Vec2> v;
  for (int i = 0; i < n; ++i) {
    const double a = phase + 2.0 * std::numbers::pi * i / n;
    v.push_back({c.x + radius * std::cos(a), c.y + radius * std::sin(a)});
  }
  return v;
}

/// Axis-aligned rectangle [x0, x1] x [y0, y1], counter-clockwise.
inline std::vector<Vec2> rectangle(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

inline BodyDef fixed_box(double x0, double y0, double x1, double y1) {
  BodyDef d;
  d.vertices = rectangle(x0, y0, x1, y1);
  d.kind = BodyKind::fixed;
  return d;
}

inline BodyDef dynamic_polygon(std::vector<Vec2> v, double density = 2600.0) {
  BodyDef d;
  d.vertices = std::move(v);
  d.density = density;
  return d;
}

/// A small frictional pile: `count` random 6–8-gons (~5 mm) dropped from a jittered grid into
/// a box of width `width`; returns the index of the floor body.
inline std::uint32_t add_small_pile(World& world, int count, int columns, double width,
                                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double wall = 0.01;
  const std::uint32_t floor = world.add_body(fixed_box(-wall, -wall, width + wall, 0.0));
  world.add_body(fixed_box(-wall, 0.0, 0.0, 0.5));
  world.add_body(fixed_box(width, 0.0, width + wall, 0.5));
  const double pitch = width / columns;
  for (int k = 0; k < count; ++k) {
    const int sides = 6 + static_cast<int>(unit(rng) * 3.0) % 3;
    const double d = 0.005 + 0.001 * unit(rng);
    // circumradius from the area-equivalent diameter: area n/2 R^2 sin(2 pi/n) = pi d^2/4
    const double radius = std::sqrt(std::numbers::pi * d * d / 4.0 /
                                    (0.5 * sides * std::sin(2.0 * std::numbers::pi / sides)));
    const Vec2 c{pitch * (0.5 + k % columns) + 0.0002 * (2.0 * unit(rng) - 1.0),
                 0.004 + pitch * (k / columns) + 0.0002 * (2.0 * unit(rng) - 1.0)};
    world.add_body(dynamic_polygon(regular_polygon(sides, radius, c, unit(rng) * 6.283)));
  }
  return floor;
}

} // namespace fracture::solver::testing
