// Plain 2D vector and rigid transform used by every solver file. Kept tiny and header-only so
// the inner loops inline; no expression templates, no Eigen in the hot path.
#pragma once

#include <cmath>

namespace fracture::solver {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
constexpr Vec2 operator-(Vec2 a) { return {-a.x, -a.y}; }
constexpr Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
constexpr Vec2 operator*(Vec2 a, double s) { return {s * a.x, s * a.y}; }
constexpr double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
/// z-component of the 3D cross product (a, 0) x (b, 0).
constexpr double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
/// Left normal: a rotated by +90 degrees.
constexpr Vec2 perp(Vec2 a) { return {-a.y, a.x}; }
inline double length(Vec2 a) { return std::sqrt(dot(a, a)); }
inline Vec2 normalized(Vec2 a) {
  const double l = length(a);
  return {a.x / l, a.y / l};
}

/// Rotation by an angle, stored as (cos, sin).
struct Rotation {
  double c = 1.0;
  double s = 0.0;
  static Rotation from_angle(double angle) { return {std::cos(angle), std::sin(angle)}; }
};
constexpr Vec2 rotate(Rotation q, Vec2 v) { return {q.c * v.x - q.s * v.y, q.s * v.x + q.c * v.y}; }
constexpr Vec2 inverse_rotate(Rotation q, Vec2 v) {
  return {q.c * v.x + q.s * v.y, -q.s * v.x + q.c * v.y};
}

/// Rigid placement: world = R local + p.
struct Transform {
  Vec2 p;
  Rotation q;
};
constexpr Vec2 apply(const Transform& t, Vec2 local) { return rotate(t.q, local) + t.p; }
constexpr Vec2 apply_inverse(const Transform& t, Vec2 world) {
  return inverse_rotate(t.q, world - t.p);
}

} // namespace fracture::solver
