// Two small dense problems over nonnegative variables, for the forces of closed cracks
// (FragmentForceSolver::solve_coulomb_cracks, fragment_forces.cpp): a nonnegative least-squares
// problem and a strictly convex quadratic over z >= 0 with linear equalities. Both are exact
// active-set methods. Internal to solver/src/worlds.
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace fracture::solver::detail {

// The factorisations the two methods below make of their reduced problems. Each depends only on
// the problem's fixed matrix (m; h, eq and eq_floor) and on a set of variables, not on the
// right-hand side, so a caller that solves one problem for many right-hand sides (a fragment's
// cracks, step after step) keeps them here: a quiet fragment's active set walks the same sets
// step after step. The answers are the same bits with or without it (the same operations on
// the same matrices). The caller keeps one per problem (a nonnegative least-squares problem's m
// and a bounded_qp's (h, eq, eq_floor) may share one: their lists are apart), empties it
// (clear()) when a matrix changes, and uses it from one thread at a time. The most recently used
// sets are kept, up to `budget` doubles in all.
class ReducedFactors {
public:
  struct Step {                            // bounded_qp's reduced step on the free set F
    Eigen::LDLT<Eigen::MatrixXd> h_factor; // of h_FF
    Eigen::Index rank = 0;                 // independent columns of eq_F
    Eigen::MatrixXd a_r, h_a;              // those columns, and h_FF^-1 of them
    // of a_r^T h_a; factored empty until then, so that a Step without one (rank 0) is a
    // complete object to move (a default-constructed LDLT leaves its status unset)
    Eigen::LDLT<Eigen::MatrixXd> schur{Eigen::MatrixXd(0, 0)};
  };
  using Release = Eigen::JacobiSVD<Eigen::MatrixXd>;                       // of eq_F, thin U and V
  using Passive = Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>; // of m_P

  static constexpr std::size_t default_budget = std::size_t{1} << 19; // doubles: 4 MiB

  explicit ReducedFactors(std::size_t budget = default_budget) : budget_(budget) {}
  void clear();
  std::size_t hits() const { return hits_; }     ///< lookups that found their set, since clear()
  std::size_t misses() const { return misses_; } ///< lookups that computed it, since clear()
  std::size_t held() const { return held_; }     ///< doubles held (an entry's matrices and set)

  template <class T> struct Entry {
    std::vector<Eigen::Index> set;
    T value;
    std::size_t doubles = 0;
  };
  // The entry for `set` of the kind T, found (and moved to the front) or made by make(), which
  // returns the value and its size in doubles.
  template <class T, class Make>
  const T& find(std::vector<Entry<T>>& list, const std::vector<Eigen::Index>& set, Make make);

  std::vector<Entry<Step>> steps;
  std::vector<Entry<Release>> releases;
  std::vector<Entry<Passive>> passives;

private:
  void shrink();
  std::size_t budget_;
  std::size_t held_ = 0; // doubles held in all lists
  std::size_t hits_ = 0, misses_ = 0;
};

// min |m z - b| over z >= 0, Lawson and Hanson's active set: the passive set P grows by the
// column of largest gradient; each round solves the least-squares problem on P (complete
// orthogonal decomposition, so a rank-deficient P is allowed) and, where that solution leaves
// z >= 0, steps back to the first bound met and drops it. m z is unique even where z is not.
// `rounds` counts the least-squares solves; false when its cap (3 n + 10) stopped it.
// `factors` (may be null) keeps the decompositions of m's column sets.
bool nonnegative_least_squares(const Eigen::MatrixXd& m, const Eigen::VectorXd& b,
                               Eigen::VectorXd& z, std::size_t& rounds,
                               ReducedFactors* factors = nullptr);

struct BoundedQp {
  Eigen::VectorXd z;
  std::size_t rounds = 0;
  bool stalled = false;
};

// min 1/2 z^T h z - c^T z over z >= 0 with h positive definite and, when `eq` has columns,
// eq^T z held at its value at the start `z` (which must satisfy z >= 0). A primal active set:
// the free variables F (z > 0) move to the minimiser of the reduced problem on F (with eq^T p = 0
// by its multipliers, a Schur complement), stopping at the first bound met, which is then fixed; at
// a reduced minimiser the fixed variable of most negative multiplier (h z - c + eq nu, nu the
// least-norm one) is freed. Every move lowers the energy, so no set returns and the method ends
// (exactly, in exact arithmetic) at the unique minimiser. Degenerate points, where freeing a
// variable does not move it (a constraint of eq holds it at 0), set it aside until the next
// move (a freed variable that the step would not move up is fixed again before the step is
// taken); if only such variables are left with negative multipliers, they are freed together,
// and if that does not move them either the point is the minimum (nu is not unique there:
// another nu makes their multipliers >= 0). After a move that lowers the energy by no more than
// round-off the releases follow Bland's rule (lowest index), which cannot cycle. After 4 n + 20
// rounds `stalled` says the minimum was not proven. An empty `z` starts from the unconstrained
// minimiser clipped to z >= 0 (eq must then be empty). `factors` (may be null) keeps the
// reduced steps' and the multipliers' decompositions of (h, eq, eq_floor) by free set.
BoundedQp bounded_qp(const Eigen::MatrixXd& h, const Eigen::VectorXd& c, const Eigen::MatrixXd& eq,
                     double eq_floor, Eigen::VectorXd z, ReducedFactors* factors = nullptr);

template <class T, class Make>
const T& ReducedFactors::find(std::vector<Entry<T>>& list, const std::vector<Eigen::Index>& set,
                              Make make) {
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (list[i].set != set) continue;
    ++hits_;
    const auto at = list.begin() + static_cast<std::ptrdiff_t>(i);
    std::rotate(list.begin(), at, at + 1);
    return list.front().value;
  }
  ++misses_;
  std::pair<T, std::size_t> made = make();
  list.insert(list.begin(), Entry<T>{set, std::move(made.first), made.second + set.size()});
  held_ += list.front().doubles;
  shrink();
  return list.front().value;
}

} // namespace fracture::solver::detail
