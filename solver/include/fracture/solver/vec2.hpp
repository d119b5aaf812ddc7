// The 2D vector (fracture::Vec2, from geometry/) and the rigid transform used by every solver
// file. Kept tiny and header-only so the inner loops inline; no Eigen in the hot path.
#pragma once

#include <cmath>

#include "fracture/geometry/vec2.hpp"

namespace fracture::solver {

// The shared point type (geometry/); its operators live in namespace fracture and are found by
// argument-dependent lookup. The using-declarations keep qualified calls (solver::dot) working.
using Vec2 = fracture::Vec2;
using fracture::cross;
using fracture::dot;
using fracture::length;
using fracture::normalized;
using fracture::perp;

/// Rotation by an angle, stored as (cos, sin).
struct Rotation {
  double c = 1.0;
  double s = 0.0;
  static Rotation from_angle(double angle) { return {std::cos(angle), std::sin(angle)}; }
};
constexpr Vec2 rotate(Rotation q, Vec2 v) {
  return {q.c * v.x - q.s * v.y, q.s * v.x + q.c * v.y};
}
constexpr Vec2 inverse_rotate(Rotation q, Vec2 v) {
  return {q.c * v.x + q.s * v.y, -q.s * v.x + q.c * v.y};
}

/// Rigid placement: world = R local + p.
struct Transform {
  Vec2 p;
  Rotation q;
};
constexpr Vec2 apply(const Transform& t, Vec2 local) {
  return rotate(t.q, local) + t.p;
}
constexpr Vec2 apply_inverse(const Transform& t, Vec2 world) {
  return inverse_rotate(t.q, world - t.p);
}

} // namespace fracture::solver
