// Eigen's dense kernels inside the supernodal LU may split work by thread count, which would
// change the rounding with OMP_NUM_THREADS: keep them serial so the result is bit-reproducible.
#define EIGEN_DONT_PARALLELIZE
#include "fracture/solver/newton_contact.hpp"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fracture/solver/contact_residual.hpp"

namespace fracture::solver {

void validate(const NewtonContactOptions& o) {
  auto fail = [](const std::string& field, double value, const char* rule) {
    throw std::invalid_argument("Newton contact: " + field + " must be " + rule + ", got " +
                                std::to_string(value));
  };
  if (!(o.tolerance > 0.0)) fail("tolerance", o.tolerance, "> 0");
  if (o.max_iterations < 1) fail("max_iterations", o.max_iterations, ">= 1");
  if (!(o.compliance > 0.0 && o.compliance < 1.0)) fail("compliance", o.compliance, "in (0, 1)");
  if (o.stall_iterations < 1) fail("stall_iterations", o.stall_iterations, ">= 1");
  if (o.refinement_steps < 0 || o.refinement_steps > 10) {
    fail("refinement_steps", o.refinement_steps, "in [0, 10]");
  }
  for (std::size_t k = 0; k < o.row_weights.size(); ++k) {
    const double w = o.row_weights[k];
    if (!(w > 0.0) || !std::isfinite(w)) {
      fail("row_weights[" + std::to_string(k) + "]", w, "finite and > 0");
    }
  }
  validate(o.fallback);
}

namespace {

enum class State : std::uint8_t { open, stick, slide_pos, slide_neg, bilateral };

// A row's Jacobian on its two bodies: u = sum_j coef[c][j] v[dof[j]] (c = normal, tangent);
// dof = -1 for an immobile degree of freedom (its velocity goes to the right-hand side).
struct RowJacobian {
  std::array<int, 6> dof{};
  std::array<std::array<double, 6>, 2> coef{};
  std::array<std::uint32_t, 6> body_dof{}; // 3 * body + component, for the immobile values
};

struct Problem {
  std::size_t rows = 0;
  int mobile = 0;               // mobile degrees of freedom
  std::vector<int> dof_of;      // per body component (3 per body), -1 if immobile
  std::vector<double> mass;     // per mobile dof: m or I
  std::vector<double> inv_mass; // per mobile dof
  std::vector<double> v_free;   // per body component (3 per body), the start minus H r0
  std::vector<RowJacobian> jac;
  std::vector<double> eps_d; // per row, 1/kg
  std::vector<double> rho;   // per row, kg
};

double component(const BodyVelocity& b, int c) {
  return c == 0 ? b.vx : c == 1 ? b.vy : b.w;
}

Problem build(std::span<const ConstraintRow> rows, std::span<const BodyVelocity> v,
              std::span<const InverseMass> inv, const NewtonContactOptions& o) {
  Problem p;
  p.rows = rows.size();
  const std::size_t bodies = v.size();
  p.dof_of.assign(3 * bodies, -1);
  for (std::size_t b = 0; b < bodies; ++b) {
    const double im[3] = {inv[b].mass, inv[b].mass, inv[b].inertia};
    for (int c = 0; c < 3; ++c) {
      if (im[c] == 0.0) continue;
      p.dof_of[3 * b + static_cast<std::size_t>(c)] = p.mobile++;
      p.inv_mass.push_back(im[c]);
      p.mass.push_back(1.0 / im[c]);
    }
  }
  // v_free = v - M^-1 H r0 (the start already contains the warm-start impulses).
  p.v_free.resize(3 * bodies);
  for (std::size_t b = 0; b < bodies; ++b) {
    for (int c = 0; c < 3; ++c) p.v_free[3 * b + static_cast<std::size_t>(c)] = component(v[b], c);
  }
  p.jac.resize(rows.size());
  double diag_sum = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ConstraintRow& r = rows[k];
    const Vec2 n = r.normal;
    const Vec2 t = perp(n);
    RowJacobian& j = p.jac[k];
    const std::uint32_t bodies_of[2] = {r.body_a, r.body_b};
    const double sign[2] = {-1.0, 1.0};
    const double arm_n[2] = {r.ra_n, r.rb_n};
    const double arm_t[2] = {r.ra_t, r.rb_t};
    for (int s = 0; s < 2; ++s) {
      const double nc[3] = {n.x, n.y, arm_n[s]};
      const double tc[3] = {t.x, t.y, arm_t[s]};
      for (int c = 0; c < 3; ++c) {
        const int col = 3 * s + c;
        const std::uint32_t bd = 3 * bodies_of[s] + static_cast<std::uint32_t>(c);
        j.body_dof[static_cast<std::size_t>(col)] = bd;
        j.dof[static_cast<std::size_t>(col)] = p.dof_of[bd];
        j.coef[0][static_cast<std::size_t>(col)] = sign[s] * nc[c];
        j.coef[1][static_cast<std::size_t>(col)] = sign[s] * tc[c];
      }
      // Subtract this row's start impulse from v_free: dv = +-M^-1 H r0.
      const double im[3] = {inv[bodies_of[s]].mass, inv[bodies_of[s]].mass,
                            inv[bodies_of[s]].inertia};
      for (int c = 0; c < 3; ++c) {
        const double hr = sign[s] * (nc[c] * r.impulse_n + tc[c] * r.impulse_t);
        p.v_free[3 * bodies_of[s] + static_cast<std::size_t>(c)] -= im[c] * hr;
      }
    }
    diag_sum += 0.5 * (r.w_nn + r.w_tt);
  }
  const double d0 = rows.empty() ? 0.0 : diag_sum / static_cast<double>(rows.size());
  p.eps_d.resize(rows.size());
  p.rho.resize(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double w = o.row_weights.empty() ? 1.0 : o.row_weights[k];
    p.eps_d[k] = o.compliance * d0 * w;
    const double c = rows[k].kind == RowKind::interface ? rows[k].compliance : 0.0;
    p.rho[k] = 1.0 / (0.5 * (rows[k].w_nn + rows[k].w_tt) + p.eps_d[k] + c);
  }
  return p;
}

// Local velocity H_k^T v of row k from the body-component velocity array.
Vec2 local_u(const RowJacobian& j, const std::vector<double>& vb) {
  double un = 0.0, ut = 0.0;
  for (std::size_t c = 0; c < 6; ++c) {
    const double x = vb[j.body_dof[c]];
    un += j.coef[0][c] * x;
    ut += j.coef[1][c] * x;
  }
  return {un, ut};
}

// The law of row k in its state as r = K (g - H^T v); K is 2x2, row-major.
std::array<double, 4> law_matrix(const ConstraintRow& row, State s, double eps_d) {
  switch (s) {
  case State::open:
    return {0.0, 0.0, 0.0, 0.0};
  case State::stick:
    return {1.0 / eps_d, 0.0, 0.0, 1.0 / eps_d};
  case State::slide_pos:
    return {1.0 / eps_d, 0.0, -row.friction / eps_d, 0.0};
  case State::slide_neg:
    return {1.0 / eps_d, 0.0, row.friction / eps_d, 0.0};
  case State::bilateral: {
    const double k = 1.0 / (row.compliance + eps_d);
    return {k, 0.0, 0.0, k};
  }
  }
  return {};
}

State classify(const ConstraintRow& row, Vec2 U, double rho) {
  if (row.kind == RowKind::interface) return State::bilateral;
  const double tau_n = row.impulse_n - rho * U.x;
  if (tau_n <= 0.0) return State::open;
  const double tau_t = row.impulse_t - rho * U.y;
  if (std::abs(tau_t) <= row.friction * tau_n) return State::stick;
  return tau_t > 0.0 ? State::slide_neg : State::slide_pos; // s = -sign(tau_t)
}

class NewtonSolver {
public:
  NewtonSolver(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
               std::span<const InverseMass> inv, const NewtonContactOptions& o)
      : rows_(rows), v_(v), o_(o), p_(build(rows, v, inv, o)) {
    vb_.resize(3 * v.size());
    sync_body_components();
    prox_.assign(2 * rows.size(), 0.0);
    state_.assign(rows.size(), State::open);
    factored_.assign(rows.size(), State::open);
  }

  // Returns an empty string on success, else the reason.
  std::string run(NewtonContactReport& report) {
    bool proximal = false;
    bool have_factorisation = false;
    double best = HUGE_VAL;
    int best_at = 0;
    for (int it = 1; it <= o_.max_iterations; ++it) {
      report.iterations = it;
      // 1. Classify every row at the current iterate for the current subproblem.
      bool changed = !have_factorisation;
      for (std::size_t k = 0; k < p_.rows; ++k) {
        const State s = classify(rows_[k], regularised_velocity(k), p_.rho[k]);
        if (s != state_[k]) changed = true;
        state_[k] = s;
      }
      if (changed && it > 1) ++report.active_set_changes;
      // 2. Factorise when the matrix changed (it depends on the states only).
      if (!have_factorisation || state_ != factored_) {
        assemble();
        if (!analysed_) {
          lu_.analyzePattern(a_);
          analysed_ = true;
        }
        lu_.factorize(a_);
        ++report.factorizations;
        if (lu_.info() != Eigen::Success)
          return "sparse LU factorisation failed: " + lu_.lastErrorMessage();
        factored_ = state_;
        have_factorisation = true;
      }
      // 3. Solve for the mobile velocities, recover the impulses from the laws, and rebuild v
      // from the impulses so that v = v_free + M^-1 H r holds to rounding.
      if (!solve_step()) return "non-finite iterate at Newton iteration " + std::to_string(it);
      // 4. The elastic stage ends at its exact solution: the classification reproduces itself.
      bool fixed_point = true;
      for (std::size_t k = 0; k < p_.rows && fixed_point; ++k) {
        fixed_point = classify(rows_[k], regularised_velocity(k), p_.rho[k]) == state_[k];
      }
      if (fixed_point) proximal = true;
      if (proximal) {
        for (std::size_t k = 0; k < p_.rows; ++k) {
          prox_[2 * k] = rows_[k].impulse_n;
          prox_[2 * k + 1] = rows_[k].impulse_t;
        }
      }
      // 5. Judge by the rigid problem's natural-map residual only.
      const double res = rigid_residual();
      if (o_.record_history) report.residual_history.push_back(res);
      if (proximal && res <= o_.tolerance) return {};
      if (res < 0.5 * best) {
        best = res;
        best_at = it;
      } else if (it - best_at >= o_.stall_iterations) {
        return "residual stalled at " + std::to_string(res) + " (best " + std::to_string(best) +
               ") after " + std::to_string(it) + " iterations";
      }
    }
    return "iteration cap " + std::to_string(o_.max_iterations) + " reached above tolerance";
  }

private:
  void sync_body_components() {
    for (std::size_t b = 0; b < v_.size(); ++b) {
      vb_[3 * b] = v_[b].vx;
      vb_[3 * b + 1] = v_[b].vy;
      vb_[3 * b + 2] = v_[b].w;
    }
  }

  // U + C r + eps d (r - p) at the current iterate (the subproblem's velocity), m/s.
  Vec2 regularised_velocity(std::size_t k) const {
    const ConstraintRow& row = rows_[k];
    const Vec2 u = local_u(p_.jac[k], vb_);
    const double c = row.kind == RowKind::interface ? row.compliance : 0.0;
    const double e = p_.eps_d[k];
    return {u.x + row.bias_n + c * row.impulse_n + e * (row.impulse_n - prox_[2 * k]),
            u.y + row.bias_t + c * row.impulse_t + e * (row.impulse_t - prox_[2 * k + 1])};
  }

  void assemble() {
    const int n = p_.mobile;
    triplets_.clear();
    triplets_.reserve(static_cast<std::size_t>(n) + 36 * p_.rows);
    for (int i = 0; i < n; ++i) triplets_.emplace_back(i, i, p_.mass[static_cast<std::size_t>(i)]);
    for (std::size_t k = 0; k < p_.rows; ++k) {
      const RowJacobian& j = p_.jac[k];
      const std::array<double, 4> K = law_matrix(rows_[k], state_[k], p_.eps_d[k]);
      // Block H K H^T over the row's mobile dofs; open rows add explicit zeros so that the
      // pattern never changes within a solve (one symbolic analysis).
      for (std::size_t a = 0; a < 6; ++a) {
        if (j.dof[a] < 0) continue;
        // (H K)_a = sum_c J[c][a] K[c][.]
        const double hk0 = j.coef[0][a] * K[0] + j.coef[1][a] * K[2];
        const double hk1 = j.coef[0][a] * K[1] + j.coef[1][a] * K[3];
        for (std::size_t b = 0; b < 6; ++b) {
          if (j.dof[b] < 0) continue;
          triplets_.emplace_back(j.dof[a], j.dof[b], hk0 * j.coef[0][b] + hk1 * j.coef[1][b]);
        }
      }
    }
    a_.resize(n, n);
    a_.setFromTriplets(triplets_.begin(), triplets_.end());
  }

  // g_k - H_k^T v_immobile: the part of the row's right-hand side that is known, m/s.
  Vec2 known_part(std::size_t k) const {
    const ConstraintRow& row = rows_[k];
    const RowJacobian& j = p_.jac[k];
    const double e = p_.eps_d[k];
    double gn = e * prox_[2 * k] - row.bias_n;
    double gt = e * prox_[2 * k + 1] - row.bias_t;
    for (std::size_t c = 0; c < 6; ++c) {
      if (j.dof[c] >= 0) continue;
      const double x = p_.v_free[j.body_dof[c]]; // immobile: its velocity never changes
      gn -= j.coef[0][c] * x;
      gt -= j.coef[1][c] * x;
    }
    return {gn, gt};
  }

  bool solve_step() {
    const int n = p_.mobile;
    rhs_.setZero(n);
    for (std::size_t b = 0; b < p_.v_free.size(); ++b) {
      const int d = p_.dof_of[b];
      if (d >= 0) rhs_[d] = p_.mass[static_cast<std::size_t>(d)] * p_.v_free[b];
    }
    known_.resize(p_.rows);
    for (std::size_t k = 0; k < p_.rows; ++k) {
      known_[k] = known_part(k);
      const std::array<double, 4> K = law_matrix(rows_[k], state_[k], p_.eps_d[k]);
      const double fn = K[0] * known_[k].x + K[1] * known_[k].y;
      const double ft = K[2] * known_[k].x + K[3] * known_[k].y;
      const RowJacobian& j = p_.jac[k];
      for (std::size_t c = 0; c < 6; ++c) {
        if (j.dof[c] >= 0) rhs_[j.dof[c]] += j.coef[0][c] * fn + j.coef[1][c] * ft;
      }
    }
    x_ = lu_.solve(rhs_);
    for (int s = 0; s < o_.refinement_steps; ++s) x_ += lu_.solve(rhs_ - a_ * x_);
    if (!x_.allFinite()) return false;
    // Impulses from the laws at the solved velocities.
    for (std::size_t k = 0; k < p_.rows; ++k) {
      const RowJacobian& j = p_.jac[k];
      double un = 0.0, ut = 0.0;
      for (std::size_t c = 0; c < 6; ++c) {
        if (j.dof[c] < 0) continue;
        un += j.coef[0][c] * x_[j.dof[c]];
        ut += j.coef[1][c] * x_[j.dof[c]];
      }
      const double wn = known_[k].x - un, wt = known_[k].y - ut;
      const std::array<double, 4> K = law_matrix(rows_[k], state_[k], p_.eps_d[k]);
      rows_[k].impulse_n = K[0] * wn + K[1] * wt;
      rows_[k].impulse_t = K[2] * wn + K[3] * wt;
      if (state_[k] == State::open) rows_[k].impulse_n = rows_[k].impulse_t = 0.0;
    }
    // v = v_free + M^-1 H r, in row order (deterministic).
    vb_ = p_.v_free;
    for (std::size_t k = 0; k < p_.rows; ++k) {
      const RowJacobian& j = p_.jac[k];
      for (std::size_t c = 0; c < 6; ++c) {
        const int d = j.dof[c];
        if (d < 0) continue;
        vb_[j.body_dof[c]] +=
            p_.inv_mass[static_cast<std::size_t>(d)] *
            (j.coef[0][c] * rows_[k].impulse_n + j.coef[1][c] * rows_[k].impulse_t);
      }
    }
    for (std::size_t b = 0; b < v_.size(); ++b) {
      v_[b] = {vb_[3 * b], vb_[3 * b + 1], vb_[3 * b + 2]};
    }
    for (const double x : vb_) {
      if (!std::isfinite(x)) return false;
    }
    return true;
  }

  double rigid_residual() const { return contact_residual(rows_, v_).relative; }

  std::span<ConstraintRow> rows_;
  std::span<BodyVelocity> v_;
  const NewtonContactOptions& o_;
  Problem p_;
  std::vector<double> vb_;   // body-component velocities (3 per body), m/s or rad/s
  std::vector<double> prox_; // proximal centre p, N s (2 per row)
  std::vector<State> state_, factored_;
  std::vector<Vec2> known_;
  std::vector<Eigen::Triplet<double>> triplets_;
  Eigen::SparseMatrix<double> a_;
  Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> lu_;
  bool analysed_ = false;
  Eigen::VectorXd rhs_, x_;
};

} // namespace

NewtonContactReport solve_newton_contact(std::span<ConstraintRow> rows, std::span<BodyVelocity> v,
                                         std::span<const InverseMass> inv,
                                         const NewtonContactOptions& options) {
  validate(options);
  if (!options.row_weights.empty() && options.row_weights.size() != rows.size()) {
    throw std::invalid_argument("Newton contact: row_weights has " +
                                std::to_string(options.row_weights.size()) + " entries for " +
                                std::to_string(rows.size()) + " rows");
  }
  NewtonContactReport report;
  if (rows.empty()) {
    report.converged = true;
    return report;
  }
  // The start, kept for the fallback.
  std::vector<Vec2> start_r(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) start_r[k] = {rows[k].impulse_n, rows[k].impulse_t};
  const std::vector<BodyVelocity> start_v(v.begin(), v.end());

  std::string failure;
  {
    NewtonSolver solver(rows, v, inv, options);
    failure = solver.run(report);
  }
  if (failure.empty()) {
    const ContactResidual res = contact_residual(rows, v);
    report.converged = true;
    report.residual = res.relative;
    report.max_residual = res.max_relative;
    return report;
  }
  report.failure = failure;
  report.fell_back = true;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    rows[k].impulse_n = start_r[k].x;
    rows[k].impulse_t = start_r[k].y;
  }
  std::copy(start_v.begin(), start_v.end(), v.begin());
  if (options.fall_back_to_nlgs) {
    report.nlgs = solve_nlgs(rows, v, inv, options.fallback);
    report.quad = report.nlgs.quad;
    report.maxm = report.nlgs.maxm;
    report.converged = report.nlgs.converged;
  }
  const ContactResidual res = contact_residual(rows, v);
  report.residual = res.relative;
  report.max_residual = res.max_relative;
  return report;
}

} // namespace fracture::solver
