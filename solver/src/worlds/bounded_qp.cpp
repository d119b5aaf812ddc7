#include "bounded_qp.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace fracture::solver::detail {

namespace {

template <class T> std::size_t held_by(const std::vector<ReducedFactors::Entry<T>>& list) {
  std::size_t n = 0;
  for (const auto& e : list) n += e.doubles;
  return n;
}

std::size_t matrix_doubles(const Eigen::MatrixXd& m) {
  return static_cast<std::size_t>(m.size());
}

} // namespace

void ReducedFactors::clear() {
  steps.clear();
  releases.clear();
  passives.clear();
  held_ = 0;
  hits_ = 0;
  misses_ = 0;
}

// Drops the least recently used entries of the list that holds the most, while over the
// budget; each list keeps its front (the entry just found or made, whose reference the caller
// holds).
void ReducedFactors::shrink() {
  while (held_ > budget_) {
    const std::size_t by_step = steps.size() > 1 ? held_by(steps) : 0;
    const std::size_t by_release = releases.size() > 1 ? held_by(releases) : 0;
    const std::size_t by_passive = passives.size() > 1 ? held_by(passives) : 0;
    const std::size_t most = std::max({by_step, by_release, by_passive});
    if (most == 0) return; // one entry a list: kept, whatever its size
    if (most == by_step) {
      held_ -= steps.back().doubles;
      steps.pop_back();
    } else if (most == by_release) {
      held_ -= releases.back().doubles;
      releases.pop_back();
    } else {
      held_ -= passives.back().doubles;
      passives.pop_back();
    }
  }
}

bool nonnegative_least_squares(const Eigen::MatrixXd& m, const Eigen::VectorXd& b,
                               Eigen::VectorXd& z, std::size_t& rounds, ReducedFactors* factors) {
  const Eigen::Index n = m.cols();
  z.setZero(n);
  std::vector<char> passive(static_cast<std::size_t>(n), 0);
  const double tol = 1e-12 * m.norm() * b.norm();
  const auto cap = static_cast<std::size_t>(3 * n + 10);
  for (;;) {
    const Eigen::VectorXd gradient = m.transpose() * (b - m * z);
    Eigen::Index best = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (passive[static_cast<std::size_t>(i)] == 0 && gradient[i] > tol &&
          (best < 0 || gradient[i] > gradient[best]))
        best = i;
    }
    if (best < 0) return true;
    passive[static_cast<std::size_t>(best)] = 1;
    for (;;) {
      if (++rounds > cap) return false;
      std::vector<Eigen::Index> on;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (passive[static_cast<std::size_t>(i)] != 0) on.push_back(i);
      }
      const auto decompose = [&] {
        Eigen::MatrixXd m_on(m.rows(), static_cast<Eigen::Index>(on.size()));
        for (std::size_t k = 0; k < on.size(); ++k) {
          m_on.col(static_cast<Eigen::Index>(k)) = m.col(on[k]);
        }
        return m_on.completeOrthogonalDecomposition();
      };
      Eigen::VectorXd sol;
      if (factors) {
        sol = factors
                  ->find(factors->passives, on,
                         [&] {
                           ReducedFactors::Passive cod = decompose();
                           const std::size_t doubles = 2 * matrix_doubles(cod.matrixQTZ());
                           return std::pair{std::move(cod), doubles};
                         })
                  .solve(b);
      } else {
        sol = decompose().solve(b);
      }
      double step = 1.0;
      std::size_t first = on.size();
      for (std::size_t k = 0; k < on.size(); ++k) {
        const double si = sol[static_cast<Eigen::Index>(k)], zi = z[on[k]];
        if (si <= 0.0 && zi / (zi - si) < step) {
          step = zi / (zi - si);
          first = k;
        }
      }
      for (std::size_t k = 0; k < on.size(); ++k) {
        z[on[k]] += step * (sol[static_cast<Eigen::Index>(k)] - z[on[k]]);
      }
      if (first == on.size()) break; // the least-squares solution is inside: next column
      for (std::size_t k = 0; k < on.size(); ++k) {
        if (k == first || z[on[k]] <= 0.0) {
          z[on[k]] = 0.0;
          passive[static_cast<std::size_t>(on[k])] = 0;
        }
      }
      if (passive[static_cast<std::size_t>(best)] == 0 && step == 0.0) return true; // no move
    }
  }
}

namespace {

// bounded_qp's active set (bounded_qp.hpp): the iterate z, which variables are free, set aside or
// just freed, and the rule of the releases.
class BoundedActiveSet {
public:
  BoundedActiveSet(const Eigen::MatrixXd& h, const Eigen::VectorXd& c, const Eigen::MatrixXd& eq,
                   double eq_floor, Eigen::VectorXd z, ReducedFactors* factors)
      : h_(h), c_(c), eq_(eq), eq_floor_(eq_floor), n_(h.rows()), z_(std::move(z)),
        factors_(factors) {
    if (z_.size() == 0) z_ = h.ldlt().solve(c).cwiseMax(0.0);
    free_.assign(static_cast<std::size_t>(n_), 0);
    aside_.assign(static_cast<std::size_t>(n_), 0);
    for (Eigen::Index i = 0; i < n_; ++i) free_[static_cast<std::size_t>(i)] = z_[i] > 0.0 ? 1 : 0;
    has_eq_ = eq.cols() > 0;
    tol_ = 1e-12 * std::max(c.cwiseAbs().maxCoeff(), (h * z_).cwiseAbs().maxCoeff());
  }

  BoundedQp run() {
    BoundedQp out;
    const auto cap = static_cast<std::size_t>(4 * n_ + 20);
    while (out.rounds < cap) {
      on_.clear();
      for (Eigen::Index i = 0; i < n_; ++i) {
        if (free_[static_cast<std::size_t>(i)] != 0) on_.push_back(i);
      }
      const Eigen::VectorXd gradient = h_ * z_ - c_;
      if (!at_minimum_ && !on_.empty()) {
        ++out.rounds;
        const Eigen::VectorXd p_f = reduced_step(gradient);
        const Freed freed = check_freed(p_f);
        if (freed == Freed::minimum) break;
        if (freed == Freed::solve_again) continue;
        move(p_f);
        continue;
      }
      if (release(gradient)) break;
    }
    out.stalled = !done_; // the round cap stopped it
    out.z = std::move(z_);
    return out;
  }

private:
  enum class Freed { move, solve_again, minimum };

  // The minimiser's step p_F of the reduced problem on the free variables F from z.
  Eigen::VectorXd reduced_step(const Eigen::VectorXd& gradient) const {
    const std::vector<Eigen::Index>& on = on_;
    const auto nf = static_cast<Eigen::Index>(on.size());
    Eigen::VectorXd g_f(nf);
    for (Eigen::Index k = 0; k < nf; ++k) g_f[k] = gradient[on[static_cast<std::size_t>(k)]];
    const auto step_of = [&](const ReducedFactors::Step& f) {
      Eigen::VectorXd p_f = -f.h_factor.solve(g_f);
      if (f.rank > 0) p_f -= f.h_a * f.schur.solve(f.a_r.transpose() * p_f);
      return p_f;
    };
    if (!factors_) return step_of(step_factors());
    return step_of(factors_->find(factors_->steps, on, [&] {
      ReducedFactors::Step f = step_factors();
      const std::size_t doubles = 2 * static_cast<std::size_t>(f.h_factor.matrixLDLT().size()) +
                                  static_cast<std::size_t>(f.a_r.size() + f.h_a.size()) +
                                  static_cast<std::size_t>(f.schur.matrixLDLT().size());
      return std::pair{std::move(f), doubles};
    }));
  }

  // What the reduced step on F needs that depends on F alone. With eq the step keeps eq^T z:
  // min over p of 1/2 p^T H p + g^T p with A^T p = 0, A = eq's rows F restricted to independent
  // columns (a column-pivoted QR; |R_ii| at or below eq_floor counts as zero: a crack that does
  // not touch the mechanism has a row of round-off). With the multipliers nu of A^T p = 0:
  // p = -H^-1 (g + A nu), (A^T H^-1 A) nu = -A^T H^-1 g.
  ReducedFactors::Step step_factors() const {
    const Eigen::MatrixXd& h = h_;
    const Eigen::MatrixXd& eq = eq_;
    const std::vector<Eigen::Index>& on = on_;
    const auto nf = static_cast<Eigen::Index>(on.size());
    Eigen::MatrixXd h_ff(nf, nf);
    for (Eigen::Index k = 0; k < nf; ++k) {
      for (Eigen::Index l = 0; l < nf; ++l) {
        h_ff(k, l) = h(on[static_cast<std::size_t>(k)], on[static_cast<std::size_t>(l)]);
      }
    }
    ReducedFactors::Step f;
    f.h_factor.compute(h_ff);
    if (!has_eq_) return f;
    Eigen::MatrixXd a(nf, eq.cols());
    for (Eigen::Index k = 0; k < nf; ++k) a.row(k) = eq.row(on[static_cast<std::size_t>(k)]);
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
    const Eigen::Index diagonal = std::min(nf, a.cols());
    while (f.rank < diagonal && std::abs(qr.matrixQR()(f.rank, f.rank)) > eq_floor_) ++f.rank;
    if (f.rank == 0) return f;
    f.a_r.resize(nf, f.rank);
    for (Eigen::Index k = 0; k < f.rank; ++k) {
      f.a_r.col(k) = a.col(qr.colsPermutation().indices()[k]);
    }
    f.h_a = f.h_factor.solve(f.a_r);
    f.schur.compute(f.a_r.transpose() * f.h_a);
    return f;
  }

  // Whether every variable just freed moves up along p_F (Freed::move). A freed variable that
  // this step would not move up (a constraint of eq holds it at 0: a degenerate point) is fixed
  // again and set aside, and the step is solved again without it (Freed::solve_again); when
  // none is left of a joint release, no descent is left: the minimum (Freed::minimum).
  Freed check_freed(const Eigen::VectorXd& p_f) {
    if (freed_.empty()) return Freed::move;
    std::vector<Eigen::Index>& freed = freed_;
    std::vector<char>& free = free_;
    std::vector<char>& aside = aside_;
    const std::vector<Eigen::Index>& on = on_;
    const Eigen::VectorXd& z = z_;
    const double moves = 1e-12 * std::max(z.cwiseAbs().maxCoeff(), p_f.cwiseAbs().maxCoeff());
    std::vector<Eigen::Index> stuck;
    for (Eigen::Index v : freed) {
      const auto k = static_cast<Eigen::Index>(std::find(on.begin(), on.end(), v) - on.begin());
      if (!(p_f[k] > moves)) stuck.push_back(v);
    }
    if (!stuck.empty()) {
      for (Eigen::Index v : stuck) {
        free[static_cast<std::size_t>(v)] = 0;
        aside[static_cast<std::size_t>(v)] = 1;
        freed.erase(std::find(freed.begin(), freed.end(), v));
      }
      if (freed.empty()) {
        if (joint_) { // not even together: no descent from here, the minimum
          done_ = true;
          return Freed::minimum;
        }
        at_minimum_ = true;
      }
      return Freed::solve_again;
    }
    joint_ = false;
    return Freed::move;
  }

  // Along p_F to the first bound met (which is fixed), or to the reduced minimiser.
  void move(const Eigen::VectorXd& p_f) {
    const Eigen::MatrixXd& h = h_;
    const Eigen::VectorXd& c = c_;
    const std::vector<Eigen::Index>& on = on_;
    Eigen::VectorXd& z = z_;
    const auto nf = static_cast<Eigen::Index>(on.size());
    double step = 1.0;
    Eigen::Index blocking = -1;
    for (Eigen::Index k = 0; k < nf; ++k) {
      const double zk = z[on[static_cast<std::size_t>(k)]];
      if (p_f[k] < 0.0 && -zk / p_f[k] < step) {
        step = -zk / p_f[k];
        blocking = on[static_cast<std::size_t>(k)];
      }
    }
    const double before = 0.5 * z.dot(h * z) - c.dot(z);
    for (Eigen::Index k = 0; k < nf; ++k) {
      const Eigen::Index i = on[static_cast<std::size_t>(k)];
      z[i] = std::max(z[i] + step * p_f[k], 0.0);
    }
    if (blocking >= 0) z[blocking] = 0.0;
    const double after = 0.5 * z.dot(h * z) - c.dot(z);
    // A move that lowers the energy by no more than round-off is degenerate: from there the
    // releases follow Bland's rule (the lowest index with a negative multiplier), which cannot
    // cycle, until a move makes progress again.
    const bool progress = before - after > 1e-13 * (std::abs(before) + std::abs(after)) + 1e-300;
    bland_ = !progress;
    freed_.clear();
    if (progress) std::fill(aside_.begin(), aside_.end(), 0);
    if (blocking >= 0) {
      z[blocking] = 0.0;
      free_[static_cast<std::size_t>(blocking)] = 0;
      return;
    }
    at_minimum_ = true;
  }

  // At the minimiser on F: frees the fixed variable of most negative multiplier (or the
  // set-aside ones together); true when every multiplier is >= 0, the minimum.
  bool release(const Eigen::VectorXd& gradient) {
    const Eigen::MatrixXd& eq = eq_;
    const double eq_floor = eq_floor_;
    const std::vector<Eigen::Index>& on = on_;
    const std::vector<char>& free = free_;
    const std::vector<char>& aside = aside_;
    const Eigen::Index n = n_;
    const double tol = tol_;
    const bool bland = bland_;
    const bool has_eq = has_eq_;
    const auto nf = static_cast<Eigen::Index>(on.size());
    // At the minimiser on F: the multipliers of the fixed variables, h z - c + eq nu, with the
    // least-norm nu solving eq_F nu = -(h z - c)_F (a thin SVD; singular values at or below
    // eq_floor count as zero). Where eq_F has dependent columns nu is not unique; the least-norm
    // one is the choice that measured no stall on the tests' degenerate points.
    Eigen::VectorXd work = Eigen::VectorXd::Zero(n);
    if (has_eq && nf > 0) {
      Eigen::VectorXd g_f(nf);
      for (Eigen::Index k = 0; k < nf; ++k) g_f[k] = gradient[on[static_cast<std::size_t>(k)]];
      const auto decompose = [&] {
        Eigen::MatrixXd a(nf, eq.cols());
        for (Eigen::Index k = 0; k < nf; ++k) a.row(k) = eq.row(on[static_cast<std::size_t>(k)]);
        return ReducedFactors::Release(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
      };
      const auto least_norm = [&](const ReducedFactors::Release& svd) {
        Eigen::Index rank = 0;
        while (rank < svd.singularValues().size() && svd.singularValues()[rank] > eq_floor) ++rank;
        const Eigen::VectorXd coeff = svd.matrixU().leftCols(rank).transpose() * -g_f;
        return Eigen::VectorXd(eq * (svd.matrixV().leftCols(rank) *
                                     coeff.cwiseQuotient(svd.singularValues().head(rank))));
      };
      if (!factors_) {
        work = least_norm(decompose());
      } else {
        work = least_norm(factors_->find(factors_->releases, on, [&] {
          ReducedFactors::Release svd = decompose();
          const std::size_t doubles =
              static_cast<std::size_t>(svd.matrixU().size() + svd.matrixV().size());
          return std::pair{std::move(svd), doubles};
        }));
      }
    }
    Eigen::Index release = -1;
    double most = -tol;
    std::vector<Eigen::Index> negative_aside;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (free[static_cast<std::size_t>(i)] != 0) continue;
      const double multiplier = gradient[i] + work[i];
      if (aside[static_cast<std::size_t>(i)] != 0) {
        if (multiplier < -tol) negative_aside.push_back(i);
        continue;
      }
      if (multiplier < most && !(bland && release >= 0)) {
        most = multiplier;
        release = i;
      }
    }
    if (release < 0 && negative_aside.empty()) { // every multiplier >= 0: the minimum
      done_ = true;
      return true;
    }
    if (release >= 0) {
      freed_ = {release};
    } else { // only set-aside ones are negative: free them all at once
      freed_ = negative_aside;
      joint_ = true;
    }
    for (Eigen::Index v : freed_) free_[static_cast<std::size_t>(v)] = 1;
    at_minimum_ = false;
    return false;
  }

  const Eigen::MatrixXd& h_;
  const Eigen::VectorXd& c_;
  const Eigen::MatrixXd& eq_;
  const double eq_floor_;
  const Eigen::Index n_;
  Eigen::VectorXd z_;
  ReducedFactors* factors_; // may be null
  std::vector<char> free_, aside_;
  bool has_eq_ = false;
  double tol_ = 0.0;
  bool at_minimum_ = false;
  // Variables just freed: one at a reduced minimiser, or (`joint_`) every set-aside one with a
  // negative multiplier at once, the last test before the minimum is taken as proven.
  std::vector<Eigen::Index> freed_;
  bool joint_ = false;
  bool bland_ = false;           // the last move made no progress: release by Bland's rule
  bool done_ = false;            // the minimum was reached (not the round cap)
  std::vector<Eigen::Index> on_; // the free variables, ascending
};

} // namespace

BoundedQp bounded_qp(const Eigen::MatrixXd& h, const Eigen::VectorXd& c, const Eigen::MatrixXd& eq,
                     double eq_floor, Eigen::VectorXd z, ReducedFactors* factors) {
  return BoundedActiveSet(h, c, eq, eq_floor, std::move(z), factors).run();
}

} // namespace fracture::solver::detail
