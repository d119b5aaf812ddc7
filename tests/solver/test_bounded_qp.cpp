// The closed cracks' two small active-set methods (solver/src/worlds/bounded_qp.hpp) with and
// without their kept decompositions (ReducedFactors): the same bits on random problems, found
// again on the second solve of a problem, and bounded by the budget.
#include "bounded_qp.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

namespace fracture::solver::detail {
namespace {

bool same_bits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// A problem of the kind solve_coulomb_cracks makes: h = M^T M + 0.1 I (n x n), eq (n x 2) with
// every third row zero (rays that do not touch the mechanism) and a nonnegative start with a
// third of its entries zero; c is drawn per solve.
struct Problem {
  Eigen::MatrixXd h, eq;
  Eigen::VectorXd start;
};

Problem problem(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Problem p;
  Eigen::MatrixXd m(n, n);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  p.h = m.transpose() * m + 0.1 * Eigen::MatrixXd::Identity(n, n);
  p.eq.resize(n, 2);
  p.start.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < 2; ++j) p.eq(i, j) = i % 3 == 2 ? 0.0 : normal(rng);
    p.start[i] = i % 3 == 1 ? 0.0 : std::abs(normal(rng));
  }
  return p;
}

Eigen::VectorXd draw(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd c(n);
  for (int i = 0; i < n; ++i) c[i] = normal(rng);
  return c;
}

// 20 problems of 6 to 14 variables, each solved for 6 right-hand sides, every one twice: with
// one ReducedFactors a problem (kept across its solves) the answers, rounds and stalls are the
// bits of the solve without; the second solve of a right-hand side finds every decomposition
// it needs (no miss), and the kept ones are found on other right-hand sides too. With and
// without the equality constraints.
TEST(BoundedQp, KeptDecompositionsGiveTheSameBits) {
  std::mt19937_64 rng(7);
  std::size_t hits = 0, misses = 0, rounds = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 6 + trial % 9;
    const Problem p = problem(n, rng);
    const bool with_eq = trial % 2 == 0;
    const Eigen::MatrixXd eq = with_eq ? p.eq : Eigen::MatrixXd(n, 0);
    const Eigen::VectorXd start = with_eq ? p.start : Eigen::VectorXd();
    ReducedFactors factors;
    for (int solve = 0; solve < 6; ++solve) {
      const Eigen::VectorXd c = draw(n, rng);
      const BoundedQp plain = bounded_qp(p.h, c, eq, 1e-12, start);
      for (int again = 0; again < 2; ++again) {
        const std::size_t missed = factors.misses();
        const BoundedQp kept = bounded_qp(p.h, c, eq, 1e-12, start, &factors);
        EXPECT_TRUE(same_bits(kept.z, plain.z)) << trial << " " << solve;
        EXPECT_EQ(kept.rounds, plain.rounds) << trial << " " << solve;
        EXPECT_EQ(kept.stalled, plain.stalled) << trial << " " << solve;
        if (again == 1) {
          EXPECT_EQ(factors.misses(), missed) << trial << " " << solve;
        }
      }
      rounds += plain.rounds;
    }
    hits += factors.hits();
    misses += factors.misses();
  }
  EXPECT_GT(rounds, 240u) << "the problems should take several rounds each";
  EXPECT_GT(hits, misses) << "the second solves alone find as many as the first made";
}

// Lawson-Hanson on random 8 x n matrices (n = 5..12, rank-deficient for n > 8): the same bits
// with the passive sets' decompositions kept, none computed again on a second solve.
TEST(BoundedQp, NonnegativeLeastSquaresKeptDecompositionsGiveTheSameBits) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 16; ++trial) {
    const int n = 5 + trial % 8;
    Eigen::MatrixXd m(8, n);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
    ReducedFactors factors;
    for (int solve = 0; solve < 4; ++solve) {
      const Eigen::VectorXd b = draw(8, rng);
      Eigen::VectorXd plain;
      std::size_t plain_rounds = 0;
      const bool plain_done = nonnegative_least_squares(m, b, plain, plain_rounds);
      for (int again = 0; again < 2; ++again) {
        Eigen::VectorXd kept;
        std::size_t kept_rounds = 0;
        const std::size_t missed = factors.misses();
        EXPECT_EQ(nonnegative_least_squares(m, b, kept, kept_rounds, &factors), plain_done);
        EXPECT_TRUE(same_bits(kept, plain)) << trial << " " << solve;
        EXPECT_EQ(kept_rounds, plain_rounds) << trial << " " << solve;
        if (again == 1) {
          EXPECT_EQ(factors.misses(), missed) << trial << " " << solve;
        }
      }
    }
    EXPECT_GT(factors.hits(), 0u) << trial;
  }
}

// The budget bounds what is kept: after every solve the lists hold at most the budget, or one
// entry each (the entry in use stays, whatever its size: a list never drops the one whose
// reference the caller holds). With no budget at all the answers keep their bits and what was
// dropped is computed again (more misses than with the default budget).
TEST(BoundedQp, TheBudgetBoundsWhatIsKept) {
  std::mt19937_64 rng(3);
  const int n = 12;
  const Problem p = problem(n, rng);
  for (std::size_t budget : {std::size_t{0}, std::size_t{600}}) {
    ReducedFactors factors(budget);
    ReducedFactors roomy;
    for (int solve = 0; solve < 8; ++solve) {
      const Eigen::VectorXd c = draw(n, rng);
      const BoundedQp plain = bounded_qp(p.h, c, p.eq, 1e-12, p.start);
      const BoundedQp small = bounded_qp(p.h, c, p.eq, 1e-12, p.start, &factors);
      EXPECT_TRUE(same_bits(small.z, plain.z)) << budget << " " << solve;
      EXPECT_TRUE(factors.held() <= budget ||
                  (factors.steps.size() <= 1 && factors.releases.size() <= 1))
          << budget << " " << solve << ": " << factors.held();
      bounded_qp(p.h, c, p.eq, 1e-12, p.start, &roomy);
      bounded_qp(p.h, c, p.eq, 1e-12, p.start, &factors);
    }
    EXPECT_GT(roomy.held(), budget) << "the default budget should keep more";
    EXPECT_GT(factors.misses(), roomy.misses()) << budget;
  }
  ReducedFactors factors;
  bounded_qp(p.h, draw(n, rng), p.eq, 1e-12, p.start, &factors);
  EXPECT_GT(factors.held(), 0u);
  factors.clear();
  EXPECT_EQ(factors.held(), 0u);
  EXPECT_TRUE(factors.steps.empty() && factors.releases.empty() && factors.passives.empty());
}

} // namespace
} // namespace fracture::solver::detail
