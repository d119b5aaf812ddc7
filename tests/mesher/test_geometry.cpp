#include "fracture/mesher/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace fracture::mesher {
namespace {

TEST(Geometry, RectangleAreaCentroidAndPolarInertia) {
  // A 3 x 2 rectangle away from the origin: J_c / A = (a^2 + b^2) / 12.
  const std::vector<Point> rect{{10, 5}, {13, 5}, {13, 7}, {10, 7}};
  EXPECT_DOUBLE_EQ(signed_area(rect), 6.0);
  EXPECT_DOUBLE_EQ(centroid(rect).x, 11.5);
  EXPECT_DOUBLE_EQ(centroid(rect).y, 6.0);
  EXPECT_NEAR(polar_inertia_per_mass(rect), (9.0 + 4.0) / 12.0, 1e-12);
}

TEST(Geometry, ClockwiseAreaIsNegative) {
  EXPECT_DOUBLE_EQ(signed_area({{0, 0}, {0, 1}, {1, 0}}), -0.5);
}

TEST(Geometry, RightTriangleInertiaMatchesTheClosedForm) {
  // Right triangle with legs a, b: J_c = A (a^2 + b^2) / 18.
  const double a = 0.03, b = 0.02;
  EXPECT_NEAR(polar_inertia_per_mass({{0, 0}, {a, 0}, {0, b}}), (a * a + b * b) / 18.0, 1e-15);
}

TEST(Geometry, RegularPolygonTendsToTheDisk) {
  std::vector<Point> disk;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    const double t = 2.0 * std::numbers::pi * k / n;
    disk.push_back({1.0 + std::cos(t), -2.0 + std::sin(t)});
  }
  EXPECT_NEAR(signed_area(disk), std::numbers::pi, 1e-5);
  EXPECT_NEAR(polar_inertia_per_mass(disk), 0.5, 1e-5); // R^2 / 2
  EXPECT_NEAR(equivalent_diameter(signed_area(disk)), 2.0, 1e-5);
}

TEST(Geometry, ContainsInsideAndOutside) {
  const std::vector<Point> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_TRUE(contains(square, {0.5, 0.5}));
  EXPECT_FALSE(contains(square, {1.5, 0.5}));
  EXPECT_FALSE(contains(square, {0.5, -0.1}));
}

} // namespace
} // namespace fracture::mesher
