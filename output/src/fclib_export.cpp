#include "fracture/output/fclib_export.hpp"

#include <Eigen/SparseCore>
// fclib.h declares C functions without an extern "C" guard of its own.
extern "C" {
#include <fclib.h>
}

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <vector>

namespace fracture::output {
namespace {

using solver::ConstraintRow;
using solver::RowKind;
using solver::Vec2;

// Row k's 2x3 map from body b's velocity (vx, vy, w) to its local velocity, with the sign of
// the side (a: -1, b: +1).
std::array<double, 6> side_map(const ConstraintRow& r, bool side_b) {
  const Vec2 n = r.normal;
  const Vec2 t = solver::perp(n);
  const double s = side_b ? 1.0 : -1.0;
  const double an = side_b ? r.rb_n : r.ra_n;
  const double at = side_b ? r.rb_t : r.ra_t;
  return {s * n.x, s * n.y, s * an, s * t.x, s * t.y, s * at};
}

struct Matrix {
  Eigen::SparseMatrix<double> a; // column-major, compressed
  fclib_matrix view{};
  void bind() {
    a.makeCompressed();
    view.nzmax = static_cast<int>(a.nonZeros());
    view.m = static_cast<int>(a.rows());
    view.n = static_cast<int>(a.cols());
    view.p = a.outerIndexPtr();
    view.i = a.innerIndexPtr();
    view.x = a.valuePtr();
    view.nz = -1; // compressed columns
    view.info = nullptr;
  }
};

char* mutable_c_str(std::string& s) {
  return s.data();
}

} // namespace

void write_fclib_local(const std::string& path, std::span<const ConstraintRow> rows,
                       std::span<const solver::BodyVelocity> v,
                       std::span<const solver::InverseMass> inv, std::span<const Vec2> warm_start,
                       const FclibProblemInfo& info) {
  // 1. Check everything FCLib would otherwise abort on.
  if (rows.empty()) throw std::invalid_argument("FCLib export: no rows");
  if (v.size() != inv.size()) {
    throw std::invalid_argument("FCLib export: " + std::to_string(v.size()) + " velocities for " +
                                std::to_string(inv.size()) + " inverse masses");
  }
  if (!warm_start.empty() && warm_start.size() != rows.size()) {
    throw std::invalid_argument("FCLib export: warm start has " +
                                std::to_string(warm_start.size()) + " entries for " +
                                std::to_string(rows.size()) + " rows");
  }
  std::vector<int> slot(rows.size()); // index among contacts or among interfaces
  int contacts = 0, interfaces = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ConstraintRow& r = rows[k];
    if (r.body_a >= v.size() || r.body_b >= v.size()) {
      throw std::invalid_argument("FCLib export: row " + std::to_string(k) +
                                  " refers to a body out of range");
    }
    if (!std::isfinite(r.impulse_n) || !std::isfinite(r.impulse_t) || !std::isfinite(r.friction)) {
      throw std::invalid_argument("FCLib export: row " + std::to_string(k) + " is not finite");
    }
    slot[k] = r.kind == RowKind::contact ? contacts++ : interfaces++;
  }
  if (contacts == 0) throw std::invalid_argument("FCLib export: no contact rows");
  // 2. Delassus blocks, by body: every pair of row sides on a mobile body.
  std::vector<std::vector<std::pair<std::uint32_t, bool>>> sides(v.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    sides[rows[k].body_a].push_back({static_cast<std::uint32_t>(k), false});
    sides[rows[k].body_b].push_back({static_cast<std::uint32_t>(k), true});
  }
  std::vector<Eigen::Triplet<double>> tw, tv, tr; // W_cc, W_ci, W_ii
  for (std::size_t b = 0; b < v.size(); ++b) {
    const double im[3] = {inv[b].mass, inv[b].mass, inv[b].inertia};
    if (im[0] == 0.0 && im[2] == 0.0) continue;
    for (const auto& [k, kb] : sides[b]) {
      const std::array<double, 6> gk = side_map(rows[k], kb);
      for (const auto& [l, lb] : sides[b]) {
        const std::array<double, 6> gl = side_map(rows[l], lb);
        const bool kc = rows[k].kind == RowKind::contact, lc = rows[l].kind == RowKind::contact;
        if (!kc && lc) continue; // W_ic: the transpose of V, not stored
        for (int i = 0; i < 2; ++i) {
          for (int j = 0; j < 2; ++j) {
            double w = 0.0;
            for (int c = 0; c < 3; ++c) w += gk[3 * i + c] * im[c] * gl[3 * j + c];
            const int row = 2 * slot[k] + i, col = 2 * slot[l] + j;
            (kc && lc ? tw : kc ? tv : tr).emplace_back(row, col, w);
          }
        }
      }
    }
  }
  Matrix w, vm, rm;
  w.a.resize(2 * contacts, 2 * contacts);
  w.a.setFromTriplets(tw.begin(), tw.end());
  vm.a.resize(2 * contacts, 2 * interfaces);
  vm.a.setFromTriplets(tv.begin(), tv.end());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].kind != RowKind::interface) continue;
    for (int i = 0; i < 2; ++i)
      tr.emplace_back(2 * slot[k] + i, 2 * slot[k] + i, rows[k].compliance);
  }
  rm.a.resize(2 * interfaces, 2 * interfaces);
  rm.a.setFromTriplets(tr.begin(), tr.end());
  // 3. Local velocities U, impulses, and q, s = U - (W r + V lambda), U_i - (V^T r + W_ii lambda).
  Eigen::VectorXd r(2 * contacts), lambda(2 * interfaces), uc(2 * contacts), ui(2 * interfaces);
  Eigen::VectorXd r0 = Eigen::VectorXd::Zero(2 * contacts),
                  l0 = Eigen::VectorXd::Zero(2 * interfaces);
  std::vector<double> mu(static_cast<std::size_t>(contacts));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ConstraintRow& row = rows[k];
    const Vec2 u = solver::local_velocity(row, v);
    const int i = 2 * slot[k];
    if (!std::isfinite(u.x) || !std::isfinite(u.y)) {
      throw std::invalid_argument("FCLib export: non-finite velocity at row " + std::to_string(k));
    }
    if (row.kind == RowKind::contact) {
      r[i] = row.impulse_n;
      r[i + 1] = row.impulse_t;
      uc[i] = u.x + row.bias_n;
      uc[i + 1] = u.y + row.bias_t;
      mu[static_cast<std::size_t>(slot[k])] = row.friction;
      if (!warm_start.empty()) r0.segment(i, 2) << warm_start[k].x, warm_start[k].y;
    } else {
      lambda[i] = row.impulse_n;
      lambda[i + 1] = row.impulse_t;
      ui[i] = u.x + row.bias_n;
      ui[i + 1] = u.y + row.bias_t;
      if (!warm_start.empty()) l0.segment(i, 2) << warm_start[k].x, warm_start[k].y;
    }
  }
  Eigen::VectorXd q = uc - w.a * r - vm.a * lambda;
  // R holds W_ii + C; the plain W_ii lambda is R lambda - C lambda.
  Eigen::VectorXd s = ui - vm.a.transpose() * r - rm.a * lambda;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].kind != RowKind::interface) continue;
    const int i = 2 * slot[k];
    s.segment(i, 2) += rows[k].compliance * lambda.segment(i, 2); // U_i excludes C lambda
  }
  // 4. Write: problem, solution, guess. FCLib refuses to overwrite: start from a new file.
  std::error_code ec;
  std::filesystem::remove(path, ec);
  w.bind();
  vm.bind();
  rm.bind();
  FclibProblemInfo text = info;
  fclib_info finfo{mutable_c_str(text.title), mutable_c_str(text.description),
                   mutable_c_str(text.math_info)};
  fclib_local problem{};
  problem.W = &w.view;
  problem.V = interfaces > 0 ? &vm.view : nullptr;
  problem.R = interfaces > 0 ? &rm.view : nullptr;
  problem.mu = mu.data();
  problem.q = q.data();
  problem.s = interfaces > 0 ? s.data() : nullptr;
  problem.spacedim = 2;
  problem.info = &finfo;
  if (fclib_write_local(&problem, path.c_str()) != 1) {
    throw std::runtime_error("FCLib export: writing the problem to " + path + " failed");
  }
  Eigen::VectorXd u = w.a * r + vm.a * lambda + q;
  fclib_solution solution{nullptr, u.data(), r.data(), interfaces > 0 ? lambda.data() : nullptr};
  if (fclib_write_solution(&solution, path.c_str()) != 1) {
    throw std::runtime_error("FCLib export: writing the solution to " + path + " failed");
  }
  if (!warm_start.empty()) {
    Eigen::VectorXd u0 = w.a * r0 + vm.a * l0 + q;
    fclib_solution guess{nullptr, u0.data(), r0.data(), interfaces > 0 ? l0.data() : nullptr};
    if (fclib_write_guesses(1, &guess, path.c_str()) != 1) {
      throw std::runtime_error("FCLib export: writing the guess to " + path + " failed");
    }
  }
}

} // namespace fracture::output
