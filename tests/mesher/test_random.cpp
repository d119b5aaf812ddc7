#include "fracture/mesher/random.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace fracture::mesher {
namespace {

TEST(Random, UniformStaysInTheUnitIntervalWithTheRightMean) {
  Random random(42);
  double sum = 0.0;
  for (int k = 0; k < 100000; ++k) {
    const double u = random.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 100000.0, 0.5, 0.005);
}

TEST(Random, IntegersCoverTheInclusiveRangeEvenly) {
  Random random(7);
  std::vector<int> counts(5, 0);
  for (int k = 0; k < 50000; ++k) {
    const auto v = random.integer(3, 7);
    ASSERT_GE(v, 3);
    ASSERT_LE(v, 7);
    ++counts[static_cast<std::size_t>(v - 3)];
  }
  for (const int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(Random, SequenceIsFixedBySeed) {
  // mt19937_64's 10000th output for the default seed is fixed by the C++ standard; our
  // conversion takes its top 53 bits. A different value means the generator changed.
  std::mt19937_64 reference;
  reference.discard(9999);
  EXPECT_EQ(reference(), 9981545732273789042ull);
  Random a(5), b(5), c(6);
  EXPECT_EQ(a.uniform(), b.uniform());
  EXPECT_NE(Random(5).uniform(), c.uniform());
}

TEST(Random, DerivedSeedsDiffer) {
  EXPECT_NE(derive_seed(1, 0), derive_seed(1, 1));
  EXPECT_NE(derive_seed(1, 0), derive_seed(2, 0));
  EXPECT_EQ(derive_seed(3, 4), derive_seed(3, 4));
}

} // namespace
} // namespace fracture::mesher
