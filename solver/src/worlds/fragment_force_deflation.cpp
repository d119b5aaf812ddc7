// FragmentForceSolver's deflated path (fragment_forces.hpp): K's null space N of a fragment with
// mechanisms, found exactly, and the solves that split it by the closed cracks.
#include "fragment_forces_impl.hpp"

#include <algorithm>
#include <memory>
#include <optional>
#include <vector>

namespace fracture::solver {

void FragmentForceSolver::Build::try_deflated_path(Impl& s,
                                                   const Eigen::SparseMatrix<double>& stiffness,
                                                   double mean_diagonal) {
  const auto n_rows = static_cast<Eigen::Index>(3 * s.particles);
  // Deflated path. The pinned factor met a zero pivot: the elimination found a null direction
  // of K along that coordinate. Pin it too (replace its row and column by the mean diagonal)
  // and factor again, until no pivot is below 1e-10 of the mean diagonal (round-off ones are
  // ~1e-16, those of a near-mechanism 1e-7 and more: measured on the paper sample's
  // fragments); only the first small pivot of a factor is read, the later ones are polluted by
  // it. Then n_j = e_j - K_J^-1 K e_j (J rows zeroed) is the null vector with N_J = I. Taken
  // only if every |K n_j| is round-off (1e-9 of the mean diagonal times |n_j|) and at most 64
  // coordinates were pinned; otherwise the regularized factor above stays.
  std::vector<Eigen::Index> coords = {3 * s.pinned, 3 * s.pinned + 1, 3 * s.pinned + 2};
  const auto zero_j = [&](auto&& m) {
    for (Eigen::Index c : coords) m.row(c).setZero();
  };
  Eigen::SparseMatrix<double> reduced;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> deflated;
  bool ok = false;
  while (coords.size() <= 64) {
    reduced = pinned_copy(stiffness, coords, mean_diagonal);
    deflated.compute(reduced);
    const Eigen::VectorXd& pivots = deflated.vectorD();
    Eigen::Index first = 0;
    while (first < pivots.size() && pivots[first] >= 1e-10 * mean_diagonal) ++first;
    if (first == pivots.size() && deflated.info() == Eigen::Success) {
      ok = true;
      break;
    }
    if (first == pivots.size()) break; // failed without a small pivot: give up
    const Eigen::Index c = deflated.permutationPinv().indices()[first];
    if (std::find(coords.begin(), coords.end(), c) != coords.end()) break;
    coords.push_back(c);
  }
  std::sort(coords.begin(), coords.end());
  const auto nj = static_cast<Eigen::Index>(coords.size());
  Eigen::MatrixXd basis(n_rows, nj);
  if (ok) {
    Eigen::MatrixXd columns(n_rows, nj);
    for (Eigen::Index j = 0; j < nj; ++j) columns.col(j) = stiffness.col(coords[j]);
    zero_j(columns);
    basis = -deflated.solve(columns);
    zero_j(basis);
    for (Eigen::Index j = 0; j < nj; ++j) basis(coords[j], j) = 1.0;
    const Eigen::MatrixXd k_n = stiffness * basis;
    for (Eigen::Index j = 0; j < nj && ok; ++j) {
      ok = k_n.col(j).norm() <= 1e-9 * mean_diagonal * basis.col(j).norm();
    }
  }
  if (ok) {
    s.factor.compute(reduced);
    s.deflated_path = true;
    s.pinned_coords = coords;
    s.null_basis = basis;
    Eigen::MatrixXd rhs = basis;
    zero_j(rhs);
    s.null_solved = s.factor.solve(rhs);
    s.null_gram = basis.transpose() * basis;
    s.no_crack_split = null_split({}, s.null_gram, 0.0, {}, {});
    s.stiffness = Eigen::SparseMatrix<double>();
  }
}

// The factors of the closed columns `on` (neither none nor all): found in `kept` when it
// holds them, else computed, and kept there when a cache is given. The reference lives until
// the next call with the same cache.
FragmentForceSolver::CrackSets::Store* FragmentForceSolver::Solve::store_for(const Impl& s,
                                                                             CrackSets* kept) {
  if (!kept) return nullptr;
  if (!kept->store_) kept->store_ = std::make_unique<CrackSets::Store>();
  CrackSets::Store& store = *kept->store_;
  if (store.owner != s.serial) {
    store.entries.clear();
    store.cones.clear();
    store.owner = s.serial;
  }
  return &store;
}

const SetFactors& FragmentForceSolver::Solve::set_factors(const Impl& s,
                                                          const std::vector<Eigen::Index>& on,
                                                          CrackSets* kept,
                                                          std::optional<SetFactors>& scratch) {
  const auto compute = [&] {
    SetFactors f;
    f.on = on;
    f.capacitance = capacitance_factor(s.extra_g, on);
    f.split = s.deflated_path
                  ? null_split(s.extra_v, s.null_gram, s.extra_v_floor, on, f.capacitance)
                  : empty_split();
    return f;
  };
  if (!kept) return scratch.emplace(compute());
  CrackSets::Store& store = *store_for(s, kept);
  for (std::size_t i = 0; i < store.entries.size(); ++i) {
    if (store.entries[i].on != on) continue;
    ++store.hits;
    const auto at = store.entries.begin() + static_cast<std::ptrdiff_t>(i);
    std::rotate(store.entries.begin(), at, at + 1);
    return store.entries.front();
  }
  if (store.entries.size() == CrackSets::Store::capacity) store.entries.pop_back();
  store.entries.insert(store.entries.begin(), compute());
  return store.entries.front();
}

// The deflated path. With A = K + U_S U_S^T (S: the closed cracks) write lambda = l0 + N c,
// l0_J = 0 (N_J = I makes this unique). K N = 0 turns A lambda = w into
//   (1) K_FF l0_F + U_S,F y = w_F,   y = U_S^T lambda = U_S,F^T l0_F + V_S c,
//   (2) V_S^T y = N^T w            (N^T times A lambda = w; with (1), all 3P equations),
// for w in the range of A. The null space of A is N C, C = null(V_S): w is first projected
// orthogonally off it (the load no interface can carry, reported as residual). Then
// l0_F = x - Z_S y with x = K_J^-1 w, and (I + G_SS) y = U_S^T x + V_S c; (2) gives
// (V_S^T (I + G_SS)^-1 V_S) c = N^T w - V_S^T (I + G_SS)^-1 U_S^T x, solved on the complement
// of C (its null space). One sparse solve per call (x, in prepare); the rest is small and
// dense. Without cracks, c = 0 and lambda = x.
Eigen::VectorXd FragmentForceSolver::Solve::deflated_lambda(const Impl& s, const Prepared& p,
                                                            const std::vector<Eigen::Index>& on,
                                                            CrackSets* kept) {
  const auto m = static_cast<Eigen::Index>(on.size());
  const bool all_closed = m == static_cast<Eigen::Index>(2 * s.extras) && m > 0;
  std::optional<SetFactors> scratch;
  const SetFactors* set = m > 0 && !all_closed ? &set_factors(s, on, kept, scratch) : nullptr;
  const Eigen::LDLT<Eigen::MatrixXd>& cap = set ? set->capacitance : s.all_closed;
  const NullSplit& split = m == 0 ? s.no_crack_split : set ? set->split : s.all_closed_split;
  // w's part on the null space N free, in N's coordinates; then x and N^T w without it.
  Eigen::VectorXd g = Eigen::VectorXd::Zero(s.null_basis.cols());
  if (split.free.cols() > 0) g = split.free * split.gram.solve(split.free.transpose() * p.n_w);
  Eigen::VectorXd lambda = p.x - s.null_solved * g;
  if (m == 0) return lambda;
  const Eigen::VectorXd n_w = p.n_w - s.null_gram * g;
  Eigen::VectorXd a(m);
  for (Eigen::Index i = 0; i < m; ++i)
    a[i] = s.extra_u.col(on[static_cast<std::size_t>(i)]).dot(lambda);
  Eigen::VectorXd y = cap.solve(a);
  Eigen::VectorXd c;
  if (split.fixed.cols() > 0) {
    c = split.fixed *
        split.reduced.solve(split.fixed.transpose() * n_w - split.v_fixed.transpose() * y);
    y += cap.solve(split.v_fixed * (split.fixed.transpose() * c));
  }
  for (Eigen::Index i = 0; i < m; ++i)
    lambda -= y[i] * s.extra_z.col(on[static_cast<std::size_t>(i)]);
  if (split.fixed.cols() > 0) lambda += s.null_basis * c;
  return lambda;
}

namespace detail {

NullSplit null_split(const Eigen::MatrixXd& v, const Eigen::MatrixXd& null_gram, double floor,
                     const std::vector<Eigen::Index>& on, const Eigen::LDLT<Eigen::MatrixXd>& cap) {
  const Eigen::Index nj = null_gram.rows();
  const auto m = static_cast<Eigen::Index>(on.size());
  NullSplit split;
  Eigen::Index zero = nj;
  Eigen::MatrixXd basis = Eigen::MatrixXd::Identity(nj, nj);
  Eigen::MatrixXd vs(m, nj);
  for (Eigen::Index i = 0; i < m; ++i) vs.row(i) = v.row(on[static_cast<std::size_t>(i)]);
  if (m > 0) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(vs.transpose() * vs);
    zero = 0;
    while (zero < nj && eig.eigenvalues()[zero] < floor * floor) ++zero;
    basis = eig.eigenvectors();
  }
  split.free = basis.leftCols(zero);
  split.fixed = basis.rightCols(nj - zero);
  split.gram.compute(split.free.transpose() * null_gram * split.free);
  // Both factors are always computed (0 x 0 where there is nothing): a default-constructed
  // Eigen::LDLT leaves its status unset, and copying or moving it reads that (UBSan).
  split.v_fixed = vs * split.fixed;
  if (split.fixed.cols() > 0) {
    split.reduced.compute(split.v_fixed.transpose() * cap.solve(split.v_fixed));
  } else {
    split.reduced.compute(Eigen::MatrixXd(0, 0));
  }
  return split;
}

Eigen::SparseMatrix<double> pinned_copy(const Eigen::SparseMatrix<double>& k,
                                        const std::vector<Eigen::Index>& pinned, double diagonal) {
  std::vector<char> is_pinned(static_cast<std::size_t>(k.rows()), 0);
  for (Eigen::Index c : pinned) is_pinned[static_cast<std::size_t>(c)] = 1;
  std::vector<Eigen::Triplet<double>> kept;
  kept.reserve(static_cast<std::size_t>(k.nonZeros()));
  for (Eigen::Index c = 0; c < k.outerSize(); ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(k, c); it; ++it) {
      if (is_pinned[static_cast<std::size_t>(it.row())] == 0 &&
          is_pinned[static_cast<std::size_t>(it.col())] == 0)
        kept.emplace_back(it.row(), it.col(), it.value());
    }
  }
  for (Eigen::Index c : pinned) kept.emplace_back(c, c, diagonal);
  Eigen::SparseMatrix<double> out(k.rows(), k.cols());
  out.setFromTriplets(kept.begin(), kept.end());
  return out;
}

} // namespace detail

} // namespace fracture::solver
