// FragmentForceSolver's solves (fragment_forces.hpp): w's self-balanced part, lambda on the
// pinned and regularized paths (the deflated one: fragment_force_deflation.cpp), the forces, and
// the closed cracks' active sets.
#include "fragment_forces_impl.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bounded_qp.hpp"

namespace fracture::solver {

using detail::bounded_qp;
using detail::BoundedQp;
using detail::nonnegative_least_squares;

FragmentForceSolver::CrackSets::CrackSets() : store_(std::make_unique<Store>()) {}
FragmentForceSolver::CrackSets::~CrackSets() = default;
FragmentForceSolver::CrackSets::CrackSets(const CrackSets&) : CrackSets() {}
FragmentForceSolver::CrackSets& FragmentForceSolver::CrackSets::operator=(const CrackSets& other) {
  if (this != &other) store_ = std::make_unique<Store>();
  return *this;
}
FragmentForceSolver::CrackSets::CrackSets(CrackSets&& other) noexcept
    : store_(std::move(other.store_)) {
  other.store_ = nullptr;
}
FragmentForceSolver::CrackSets&
FragmentForceSolver::CrackSets::operator=(CrackSets&& other) noexcept {
  store_ = std::move(other.store_);
  return *this;
}
std::size_t FragmentForceSolver::CrackSets::kept() const {
  return store_ ? store_->entries.size() : 0;
}
std::size_t FragmentForceSolver::CrackSets::hits() const {
  return store_ ? store_->hits : 0;
}
std::size_t FragmentForceSolver::CrackSets::cone_hits() const {
  return store_ ? store_->cones.hits() : 0;
}
std::size_t FragmentForceSolver::CrackSets::cone_misses() const {
  return store_ ? store_->cones.misses() : 0;
}

Prepared FragmentForceSolver::Solve::prepare(const Impl& s, std::span<const Wrench> required) {
  if (required.size() != s.particles) {
    throw std::invalid_argument("fragment force solve: " + std::to_string(required.size()) +
                                " wrenches for " + std::to_string(s.particles) + " particles");
  }
  Prepared p;
  Eigen::VectorXd w(static_cast<Eigen::Index>(3 * s.particles));
  for (std::size_t i = 0; i < s.particles; ++i) {
    const auto r = static_cast<Eigen::Index>(3 * i);
    w[r] = required[i].force.x;
    w[r + 1] = required[i].force.y;
    w[r + 2] = required[i].moment / s.length_scale;
  }
  p.w_norm = w.norm();
  if (p.w_norm == 0.0) return p;
  // 1. Self-balanced part of w.
  const Eigen::Vector3d net = s.rigid_modes.transpose() * w;
  p.balanced = w - s.rigid_modes * net;
  p.imbalance = net.norm() / p.w_norm;
  Eigen::VectorXd rhs = p.balanced;
  for (Eigen::Index c : s.pinned_coords) rhs[c] = 0.0;
  p.x = s.factor.solve(rhs);
  if (s.deflated_path) p.n_w = s.null_basis.transpose() * p.balanced;
  return p;
}

// Columns of the closed extras, in order.
std::vector<Eigen::Index>
FragmentForceSolver::Solve::closed_columns(const Impl& s, std::span<const std::uint8_t> closed) {
  std::vector<Eigen::Index> on;
  if (closed.empty()) return on;
  if (closed.size() != s.extras) {
    throw std::invalid_argument("fragment force solve: " + std::to_string(closed.size()) +
                                " crack flags for " + std::to_string(s.extras) + " cracks");
  }
  for (std::size_t j = 0; j < s.extras; ++j) {
    if (closed[j] == 0) continue;
    on.push_back(static_cast<Eigen::Index>(2 * j));
    on.push_back(static_cast<Eigen::Index>(2 * j + 1));
  }
  return on;
}

// lambda for the closed columns `on`; empty when there is nothing to solve (no load, or
// nothing to carry it).
Eigen::VectorXd FragmentForceSolver::Solve::lambda_for(const Impl& s, const Prepared& p,
                                                       const std::vector<Eigen::Index>& on,
                                                       CrackSets* kept) {
  if (p.w_norm == 0.0 || s.interfaces + on.size() == 0) return {};
  if (s.deflated_path) return deflated_lambda(s, p, on, kept);

  // 2. K lambda = w: pinned exact solve, or the regularized factor with iterative refinement;
  // closed cracks enter both by Woodbury, through the small capacitance matrix I + G_SS (with
  // every crack closed, the one factored when the solver was built).
  const auto m = static_cast<Eigen::Index>(on.size());
  const bool all_closed = m == static_cast<Eigen::Index>(2 * s.extras) && m > 0;
  std::optional<SetFactors> scratch;
  const SetFactors* set = m > 0 && !all_closed ? &set_factors(s, on, kept, scratch) : nullptr;
  const Eigen::LDLT<Eigen::MatrixXd>& cap = set ? set->capacitance : s.all_closed;
  const auto woodbury = [&](Eigen::VectorXd x) {
    if (m > 0) {
      Eigen::VectorXd y(m);
      for (Eigen::Index i = 0; i < m; ++i)
        y[i] = s.extra_u.col(on[static_cast<std::size_t>(i)]).dot(x);
      const Eigen::VectorXd z = cap.solve(y);
      for (Eigen::Index i = 0; i < m; ++i)
        x -= z[i] * s.extra_z.col(on[static_cast<std::size_t>(i)]);
    }
    return x;
  };
  const auto inverse = [&](const Eigen::VectorXd& rhs) { return woodbury(s.factor.solve(rhs)); };
  Eigen::VectorXd lambda = woodbury(p.x);
  if (!s.pinned_path) {
    for (int pass = 0; pass < 2; ++pass) {
      Eigen::VectorXd k_lambda = s.stiffness * lambda;
      for (Eigen::Index c : on) k_lambda += s.extra_u.col(c) * s.extra_u.col(c).dot(lambda);
      lambda += inverse(p.balanced - k_lambda);
    }
  }
  return lambda;
}

FragmentForceSolver::Result
FragmentForceSolver::Solve::result_from(const Impl& s, const Prepared& p,
                                        const std::vector<Eigen::Index>& on,
                                        const Eigen::VectorXd& lambda) {
  if (on.empty() || lambda.size() == 0) return result_with(s, p, lambda, {});
  Eigen::VectorXd crack = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(2 * s.extras));
  for (Eigen::Index c : on) crack[c] = crack_force(s, c, lambda);
  return result_with(s, p, lambda, crack);
}

// The result for lambda and the cracks' forces `crack` (N, T per crack, newtons; empty: none
// carry any).
FragmentForceSolver::Result FragmentForceSolver::Solve::result_with(const Impl& s,
                                                                    const Prepared& p,
                                                                    const Eigen::VectorXd& lambda,
                                                                    const Eigen::VectorXd& crack) {
  Result result;
  result.forces.assign(s.interfaces + s.extras, law::Force{});
  if (lambda.size() == 0) return result;
  result.imbalance = p.imbalance;
  // 3. F = W B^T lambda (closed cracks: W_e B_e^T lambda; open ones carry nothing).
  const Eigen::VectorXd forces = s.weights.asDiagonal() * (s.equilibrium.transpose() * lambda);
  for (std::size_t k = 0; k < s.interfaces; ++k) {
    result.forces[k] = law::Force{forces[static_cast<Eigen::Index>(2 * k)],
                                  forces[static_cast<Eigen::Index>(2 * k + 1)]};
  }
  Eigen::VectorXd carried = s.equilibrium * forces;
  if (crack.size() > 0) {
    for (std::size_t j = 0; j < s.extras; ++j) {
      result.forces[s.interfaces + j] = law::Force{crack[static_cast<Eigen::Index>(2 * j)],
                                                   crack[static_cast<Eigen::Index>(2 * j + 1)]};
    }
    carried += s.extra_equilibrium * crack;
  }
  result.residual = (carried - p.balanced).norm() / p.w_norm;
  return result;
}

FragmentForceSolver::Result FragmentForceSolver::solve(std::span<const Wrench> required) const {
  return solve(required, {});
}

FragmentForceSolver::Result FragmentForceSolver::solve(std::span<const Wrench> required,
                                                       std::span<const std::uint8_t> closed) const {
  const Impl& s = *impl_;
  const Prepared p = Solve::prepare(s, required);
  const std::vector<Eigen::Index> on = Solve::closed_columns(s, closed);
  return Solve::result_from(s, p, on, Solve::lambda_for(s, p, on, nullptr));
}

FragmentForceSolver::Result FragmentForceSolver::solve_opening_cracks(
    std::span<const Wrench> required, std::vector<std::uint8_t>& closed, CrackSets* kept) const {
  const Impl& s = *impl_;
  const Prepared p = Solve::prepare(s, required);
  closed.assign(s.extras, 1);
  for (;;) {
    const std::vector<Eigen::Index> on = Solve::closed_columns(s, closed);
    const Eigen::VectorXd lambda = Solve::lambda_for(s, p, on, kept);
    bool opened = false;
    for (std::size_t j = 0; j < s.extras && lambda.size() > 0; ++j) {
      // The normal force of closed crack j, as result_from computes it.
      if (closed[j] != 0 && Solve::crack_force(s, static_cast<Eigen::Index>(2 * j), lambda) > 0.0) {
        closed[j] = 0;
        opened = true;
      }
    }
    // Only the last round's interface forces and residual are needed.
    if (!opened) return Solve::result_from(s, p, on, lambda);
  }
}

FragmentForceSolver::Result FragmentForceSolver::solve_coulomb_cracks(
    std::span<const Wrench> required, std::vector<std::uint8_t>& closed, CrackSets* kept) const {
  const Impl& s = *impl_;
  detail::ReducedFactors* factors = Solve::cone_factors(s, kept);
  const Prepared p = Solve::prepare(s, required);
  closed.assign(s.extras, 0);
  if (s.extras == 0) return Solve::result_from(s, p, {}, Solve::lambda_for(s, p, {}, nullptr));
  if (p.w_norm == 0.0) return Solve::result_with(s, p, {}, {}); // no load: no force
  const auto columns = static_cast<Eigen::Index>(2 * s.extras);
  // The energy as a function of the scaled crack forces g (open cracks: 0; lambda the intact
  // interfaces' multipliers for the load w - U g): 1/2 g^T (I + G) g - g^T U^T x + constant,
  // x = K^-1 w. With a mechanism (deflated path) only the load's part off the null space N is
  // carried: N^T (w - U g) = n - V^T g must be as small as the cones let it be, and what is left,
  // N e with e = (N^T N)^-1 (n - V^T g), is taken off x (x - Y e, Y = K_J^-1 N).
  Eigen::VectorXd z_start;
  Eigen::MatrixXd eq;
  std::size_t rounds = 0;
  bool stalled = false;
  Eigen::VectorXd x = p.x;
  if (s.deflated_path) {
    // 1. What the cones can carry of the mechanism's load: min |L^-1 (n - V_r^T z)| over
    // z >= 0, with N^T N = L L^T (the orthogonal projection's metric).
    const Eigen::MatrixXd m = s.null_gram_factor.matrixL().solve(s.ray_v.transpose());
    const Eigen::VectorXd b = s.null_gram_factor.matrixL().solve(p.n_w);
    stalled = !nonnegative_least_squares(m, b, z_start, rounds, factors);
    const Eigen::VectorXd e_left = s.null_gram_factor.solve(p.n_w - s.ray_v.transpose() * z_start);
    x -= s.null_solved * e_left;
    eq = s.ray_v; // 2. then the least energy with V_r^T z held there
  }
  Eigen::VectorXd ux(columns);
  for (Eigen::Index c = 0; c < columns; ++c) ux[c] = s.extra_u.col(c).dot(x);
  const BoundedQp qp =
      bounded_qp(s.ray_h, s.rays.transpose() * ux, eq, s.extra_v_floor, z_start, factors);
  rounds += qp.rounds;
  stalled = stalled || qp.stalled;
  // Round-off left on a ray (1e-15 of the forces, from a least-squares solve) is no force: a
  // crack carries force only above 1e-12 of the largest ray coefficient.
  Eigen::VectorXd z = qp.z;
  const double z_floor = 1e-12 * (z.size() > 0 ? z.maxCoeff() : 0.0);
  for (Eigen::Index r = 0; r < z.size(); ++r) {
    if (z[r] <= z_floor) z[r] = 0.0;
  }
  const Eigen::VectorXd g = s.rays * z;
  Eigen::VectorXd lambda = x - s.extra_z * g;
  if (!s.pinned_path && !s.deflated_path) {
    // K + eps I: refine the intact interfaces' part for these crack forces, as lambda_for does.
    const Eigen::VectorXd load = p.balanced - s.extra_u * g;
    for (int pass = 0; pass < 2; ++pass) lambda += s.factor.solve(load - s.stiffness * lambda);
  }
  Eigen::VectorXd crack(columns);
  for (Eigen::Index c = 0; c < columns; ++c) crack[c] = std::sqrt(s.extra_weights[c]) * g[c];
  for (std::size_t r = 0; r < s.ray_crack.size(); ++r) {
    if (z[static_cast<Eigen::Index>(r)] > 0.0) closed[s.ray_crack[r]] = 1;
  }
  Result result = Solve::result_with(s, p, lambda, crack);
  result.crack_rounds = rounds;
  result.crack_stalled = stalled;
  return result;
}

} // namespace fracture::solver
