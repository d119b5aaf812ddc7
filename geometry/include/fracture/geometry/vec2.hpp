// The one 2D point and vector type of the project: the mesher's points, the solver's vectors
// and the output's coordinates are all fracture::Vec2, so no module copies points between
// types. Kept tiny and header-only so the solver's inner loops inline; no expression templates,
// no Eigen. Lengths are metres wherever it holds a position.
#pragma once

#include <cmath>

namespace fracture {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

constexpr Vec2 operator+(Vec2 a, Vec2 b) {
  return {a.x + b.x, a.y + b.y};
}
constexpr Vec2 operator-(Vec2 a, Vec2 b) {
  return {a.x - b.x, a.y - b.y};
}
constexpr Vec2 operator-(Vec2 a) {
  return {-a.x, -a.y};
}
constexpr Vec2 operator*(double s, Vec2 a) {
  return {s * a.x, s * a.y};
}
constexpr Vec2 operator*(Vec2 a, double s) {
  return {s * a.x, s * a.y};
}
constexpr double dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}
/// z-component of the 3D cross product (a, 0) x (b, 0).
constexpr double cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}
/// Left normal: a rotated by +90 degrees.
constexpr Vec2 perp(Vec2 a) {
  return {-a.y, a.x};
}
inline double length(Vec2 a) {
  return std::sqrt(dot(a, a));
}
inline Vec2 normalized(Vec2 a) {
  const double l = length(a);
  return {a.x / l, a.y / l};
}

} // namespace fracture
