#include "fracture/mesher/poisson_disk.hpp"

#include <gtest/gtest.h>

#include <string>

#include <algorithm>

#include "mesher/mesher_fixtures.hpp"

namespace fracture::mesher {
namespace {

using testing::distance;

TEST(PoissonDisk, SamplesAreInsideApartAndAwayFromTheBoundary) {
  const Outline outline = testing::example_grain();
  const double spacing = 0.002, margin = 0.0005;
  const auto samples = poisson_disk_samples(outline.vertices, spacing, 3, margin);
  ASSERT_GT(samples.size(), 200u);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (std::size_t k = 0; k < outline.vertices.size(); ++k) {
      const Point a = outline.vertices[k], b = outline.vertices[(k + 1) % outline.vertices.size()];
      ASSERT_GE(testing::left_distance(a, b, samples[i]), margin * (1 - 1e-12));
    }
    for (std::size_t j = 0; j < i; ++j) ASSERT_GE(distance(samples[i], samples[j]), spacing);
  }
}

TEST(PoissonDisk, NearlyMaximalNoLargeHoleLeft) {
  // Brute force: on a fine grid of the outline shrunk by the margin, every point is within
  // 2 spacing of a sample (Bridson only stops when no candidate fits in the annuli).
  const Outline outline = testing::example_grain();
  const double spacing = 0.003, margin = 0.25 * spacing;
  const auto samples = poisson_disk_samples(outline.vertices, spacing, 11, margin);
  for (double x = -0.03; x <= 0.03; x += 0.0005) {
    for (double y = -0.03; y <= 0.03; y += 0.0005) {
      const Point p{x, y};
      bool deep_inside = true;
      for (std::size_t k = 0; k < outline.vertices.size(); ++k) {
        const Point a = outline.vertices[k],
                    b = outline.vertices[(k + 1) % outline.vertices.size()];
        deep_inside = deep_inside && testing::left_distance(a, b, p) >= margin;
      }
      if (!deep_inside) continue;
      double nearest = 1e9;
      for (const Point& s : samples) nearest = std::min(nearest, distance(p, s));
      ASSERT_LT(nearest, 2.0 * spacing) << "hole at " << x << ", " << y;
    }
  }
}

TEST(PoissonDisk, SameSeedSameSamplesOtherSeedOthers) {
  const Outline outline = testing::example_grain();
  const auto a = poisson_disk_samples(outline.vertices, 0.004, 9, 0.001);
  const auto b = poisson_disk_samples(outline.vertices, 0.004, 9, 0.001);
  const auto c = poisson_disk_samples(outline.vertices, 0.004, 10, 0.001);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].x, b[k].x);
    EXPECT_EQ(a[k].y, b[k].y);
  }
  EXPECT_TRUE(a.size() != c.size() || a[0].x != c[0].x);
}

TEST(PoissonDisk, PolygonThinnerThanTheMarginGetsItsCentroid) {
  const std::vector<Point> sliver{{0, 0}, {1, 0}, {1, 0.01}, {0, 0.01}};
  const auto samples = poisson_disk_samples(sliver, 0.5, 1, 0.1);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_NEAR(samples[0].x, 0.5, 1e-12);
  EXPECT_NEAR(samples[0].y, 0.005, 1e-12);
}

TEST(PoissonDisk, RefusesNonPositiveSpacing) {
  EXPECT_THROW(poisson_disk_samples({{0, 0}, {1, 0}, {0, 1}}, 0.0, 1), std::invalid_argument);
}

// spacing 1e300: spacing^2 overflowed, every annulus draw was rejected and the loop never ended.
TEST(PoissonDisk, SpacingWhoseSquareOverflowsIsRefusedNotAHang) {
  const std::vector<Point> triangle{{0, 0}, {1, 0}, {0, 1}};
  try {
    poisson_disk_samples(triangle, 1e300, 1);
    FAIL() << "spacing 1e300 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("spacing 1e+300 m is out of range: its square overflows"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(poisson_disk_samples(triangle, 1e-300, 1), std::invalid_argument);
}

TEST(PoissonDisk, GridTooLargeForMemoryIsRefused) {
  const std::vector<Point> big{{0, 0}, {1e6, 0}, {0, 1e6}};
  try {
    poisson_disk_samples(big, 1e-3, 1);
    FAIL() << "a 1e18-cell grid was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("grid cells (limit 1e+09)"), std::string::npos)
        << e.what();
  }
}

} // namespace
} // namespace fracture::mesher
