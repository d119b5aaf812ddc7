// The inside of FragmentForceSolver (fragment_forces.hpp), shared by its files:
//   fragment_force_assembly.cpp   B, K and the factor of each path (pinned, regularized), the
//                                 cracks' Woodbury columns and cones, the rigid modes
//   fragment_force_deflation.cpp  the deflated path: K's null space found exactly, and the
//                                 solves that split it by the closed cracks
//   fragment_forces.cpp           the solves: w's projection, lambda, the forces, the cracks'
//                                 active sets (their small dense QPs: bounded_qp.hpp)
// Internal to solver/src/worlds.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "bounded_qp.hpp"
#include "fracture/solver/worlds/fragment_forces.hpp"

namespace fracture::solver::detail {

// What a deflated solve with closed cracks S needs of N and V_S (= rows S of V = U^T N): the
// null space of the system in N's coordinates (`free` = null(V_S)), its complement (`fixed`),
// and two small factors. It depends on S only, so the all-closed one is built once.
struct NullSplit {
  Eigen::MatrixXd fixed, free;          ///< |J| x r and |J| x (|J| - r), orthonormal columns
  Eigen::LDLT<Eigen::MatrixXd> gram;    ///< of free^T N^T N free
  Eigen::MatrixXd v_fixed;              ///< V_S fixed, |S| x r
  Eigen::LDLT<Eigen::MatrixXd> reduced; ///< of (V_S fixed)^T (I + G_SS)^-1 (V_S fixed)
};

// null(V_S) from the eigenvectors of V_S^T V_S: eigenvalues below floor^2 count as zero (the
// floor is 1e-6 of max |U col| max |N col|, far above the 1e-16 of that scale that rounding
// leaves on the Gram matrix's eigenvalues). fragment_force_deflation.cpp.
NullSplit null_split(const Eigen::MatrixXd& v, const Eigen::MatrixXd& null_gram, double floor,
                     const std::vector<Eigen::Index>& on, const Eigen::LDLT<Eigen::MatrixXd>& cap);

// A split with no null space to share out (pinned and regularized paths): its factors are
// computed on empty matrices, so that copying or moving it reads no unset status.
NullSplit empty_split();

// K with the coordinates `pinned` replaced by `diagonal` x identity (their rows and columns
// dropped, the diagonal entry set): positive definite when they hold K's null space.
Eigen::SparseMatrix<double> pinned_copy(const Eigen::SparseMatrix<double>& k,
                                        const std::vector<Eigen::Index>& pinned, double diagonal);

// Pivots of an LDL^T factor below `floor` (or not finite).
std::size_t small_pivots(const Eigen::VectorXd& pivots, double floor);

// LDL^T of the capacitance matrix I + G_SS for the closed columns S = `on`.
Eigen::LDLT<Eigen::MatrixXd> capacitance_factor(const Eigen::MatrixXd& g,
                                                const std::vector<Eigen::Index>& on);

} // namespace fracture::solver::detail

namespace fracture::solver {

using detail::capacitance_factor;
using detail::empty_split;
using detail::null_split;
using detail::NullSplit;
using detail::pinned_copy;
using detail::small_pivots;

struct FragmentForceSolver::Impl {
  std::uint64_t serial = 0; ///< unique per solver built: what a CrackSets is tied to
  std::size_t particles = 0;
  std::size_t interfaces = 0;
  double length_scale = 1.0;               ///< L, metres: moment rows are divided by it
  Eigen::SparseMatrix<double> equilibrium; ///< B, 3P x 2K (scaled moment rows)
  Eigen::VectorXd weights;                 ///< W diagonal, S_k / mean S (per N and T column)
  Eigen::Matrix<double, Eigen::Dynamic, 3> rigid_modes; ///< orthonormal, 3P x 3
  std::size_t mechanisms = 0; ///< near-zero pivots of the factor beyond the 3 rigid modes
  /// Pinned path (no mechanism): K with particle `pinned`'s rows and columns replaced by
  /// mean_diagonal x identity, positive definite, factored exactly.
  bool pinned_path = false;
  Eigen::Index pinned = 0;
  /// Deflated path (a mechanism whose null space is found exactly): K with the coordinates J
  /// of its null space (3 rigid modes and the mechanisms) replaced by mean_diagonal x identity,
  /// positive definite; N (3P x |J|) the null vectors of K with N_J = I. A solve projects w on
  /// the range of the system, solves once with that factor and adds the part of N that the
  /// closed cracks fix (Solve::deflated_lambda below).
  bool deflated_path = false;
  /// Coordinates zeroed in every right-hand side and in U: the pinned particle's three (pinned
  /// path), J ascending (deflated path), none (regularized path).
  std::vector<Eigen::Index> pinned_coords;
  Eigen::MatrixXd null_basis;                 ///< N, 3P x |J|
  Eigen::MatrixXd null_solved;                ///< Y = K_J^-1 N with N's J rows zeroed
  Eigen::MatrixXd null_gram;                  ///< N^T N
  Eigen::MatrixXd extra_v;                    ///< V = U^T N (U before its J rows are zeroed)
  double extra_v_floor = 0.0;                 ///< singular values of V_S below it count as zero
  NullSplit no_crack_split, all_closed_split; ///< S empty; S every crack (built once)
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor; ///< K' (pinned), K_J, or K + eps I
  Eigen::SparseMatrix<double> stiffness; ///< K = B W B^T, kept for the regularized path only
  // Switchable extra interfaces (closed cracks). U = B_e W_e^1/2 with the pinned rows zeroed;
  // Z = K'^-1 U (K_J^-1 U, (K + eps I)^-1 U) and G = U^T Z, so that closing a subset S of them
  // solves (K' + U_S U_S^T) lambda = b by Woodbury: lambda = x - Z_S (I + G_SS)^-1 U_S^T x, x =
  // K'^-1 b.
  std::size_t extras = 0;
  Eigen::SparseMatrix<double> extra_equilibrium; ///< B_e, 3P x 2E
  Eigen::VectorXd extra_weights;                 ///< W_e diagonal
  Eigen::SparseMatrix<double> extra_u;           ///< U (3P x 2E): at most 6 entries per column
  Eigen::MatrixXd extra_z, extra_g;              ///< Z (3P x 2E, dense), G (2E x 2E)
  Eigen::LDLT<Eigen::MatrixXd> all_closed;       ///< of I + G: every crack closed
  // The cracks' Coulomb cones (solve_coulomb_cracks). A crack force in the scaled space
  // g_j = W_e^-1/2 (N, T) lies in its cone when g_j = sum of z_r d_r over its rays r, z_r >= 0:
  // d = (-1, +-mu)/sqrt(1 + mu^2) (one ray, (-1, 0), when mu = 0). D (2E x R) holds the d_r.
  std::vector<std::uint32_t> ray_crack;         ///< crack of each ray
  Eigen::MatrixXd rays;                         ///< D
  Eigen::MatrixXd ray_h;                        ///< D^T (I + G) D: the energy's Hessian in z
  Eigen::MatrixXd ray_v;                        ///< D^T V (deflated path): the rays' work on N
  Eigen::LLT<Eigen::MatrixXd> null_gram_factor; ///< of N^T N (deflated path)
};

// The factors of one set of closed extra columns (on: ascending, never empty, never all).
struct SetFactors {
  std::vector<Eigen::Index> on;
  Eigen::LDLT<Eigen::MatrixXd> capacitance;
  NullSplit split; ///< deflated path only; empty otherwise
};

struct FragmentForceSolver::CrackSets::Store {
  static constexpr std::size_t capacity = 8;
  std::uint64_t owner = 0;         ///< Impl::serial of the solver the entries belong to
  std::vector<SetFactors> entries; ///< most recently used first
  std::size_t hits = 0;
  /// solve_coulomb_cracks: its two active sets' decompositions (the mechanism's nonnegative
  /// least squares on the deflated path; the cones' bounded QP), by set.
  detail::ReducedFactors cones;
};

// The part of a solve that does not depend on which cracks are closed: w (moment rows scaled),
// its self-balanced part and, on the pinned path, x = K'^-1 w_balanced.
struct Prepared {
  double w_norm = 0.0;
  Eigen::VectorXd balanced;
  double imbalance = 0.0;
  Eigen::VectorXd x;   ///< K'^-1 (or K_J^-1) balanced, pinned (J) rows zeroed first
  Eigen::VectorXd n_w; ///< N^T balanced (deflated path)
};

// The steps of a solve (fragment_forces.cpp; the deflated ones in fragment_force_deflation.cpp).
struct FragmentForceSolver::Solve {
  static Prepared prepare(const Impl& s, std::span<const Wrench> required);
  // The factors of the closed columns `on` (neither none nor all): found in `kept` when it
  // holds them, else computed, and kept there when a cache is given. The reference lives until
  // the next call with the same cache.
  // `kept`'s store, emptied first when it belongs to another solver; null without `kept`.
  static CrackSets::Store* store_for(const Impl& s, CrackSets* kept);
  // `kept`'s decompositions for solve_coulomb_cracks (null without `kept`).
  static detail::ReducedFactors* cone_factors(const Impl& s, CrackSets* kept) {
    CrackSets::Store* store = store_for(s, kept);
    return store ? &store->cones : nullptr;
  }
  static const SetFactors& set_factors(const Impl& s, const std::vector<Eigen::Index>& on,
                                       CrackSets* kept, std::optional<SetFactors>& scratch);
  // Columns of the closed extras, in order.
  static std::vector<Eigen::Index> closed_columns(const Impl& s,
                                                  std::span<const std::uint8_t> closed);
  // lambda on the deflated path (fragment_force_deflation.cpp has the algebra).
  static Eigen::VectorXd deflated_lambda(const Impl& s, const Prepared& p,
                                         const std::vector<Eigen::Index>& on, CrackSets* kept);
  // lambda for the closed columns `on`; empty when there is nothing to solve (no load, or
  // nothing to carry it).
  static Eigen::VectorXd lambda_for(const Impl& s, const Prepared& p,
                                    const std::vector<Eigen::Index>& on, CrackSets* kept);
  // Force carried by closed crack column c.
  static double crack_force(const Impl& s, Eigen::Index c, const Eigen::VectorXd& lambda) {
    return s.extra_weights[c] * s.extra_equilibrium.col(c).dot(lambda);
  }
  static Result result_from(const Impl& s, const Prepared& p, const std::vector<Eigen::Index>& on,
                            const Eigen::VectorXd& lambda);
  // The result for lambda and the cracks' forces `crack` (N, T per crack, newtons; empty: none
  // carry any).
  static Result result_with(const Impl& s, const Prepared& p, const Eigen::VectorXd& lambda,
                            const Eigen::VectorXd& crack);
};

// The steps of the construction (fragment_force_assembly.cpp; the deflated path in
// fragment_force_deflation.cpp), in their order.
struct FragmentForceSolver::Build {
  // The interfaces' and cracks' checks (std::invalid_argument); sets L (s.length_scale) and
  // returns the interfaces' mean area, m^2 (0 without interfaces).
  static double check_and_scale(Impl& s, std::span<const Vec2> centroids,
                                std::span<const FragmentInterface> interfaces,
                                std::span<const FragmentInterface> extra);
  // B of `list` (3P x 2K): column 2k is the unit N of interface k, column 2k+1 the unit T, the
  // moment rows divided by L; `weights` receives W's diagonal, S_k / mean S.
  static Eigen::SparseMatrix<double> equilibrium(const Impl& s, std::span<const Vec2> centroids,
                                                 std::span<const FragmentInterface> list,
                                                 double mean_area, Eigen::VectorXd& weights);
  // The pinned path: K with one particle's unknowns pinned, taken when its factor is positive
  // definite.
  static void try_pinned_path(Impl& s, std::span<const FragmentInterface> interfaces,
                              const Eigen::SparseMatrix<double>& stiffness, double mean_diagonal,
                              double pivot_floor);
  // The regularized factor K + eps I (a mechanism, or no interfaces) and the mechanism count.
  static void regularize(Impl& s, const Eigen::SparseMatrix<double>& stiffness,
                         double mean_diagonal, double pivot_floor);
  // The deflated path: K's null space N found exactly by pinning the coordinates of its zero
  // pivots; taken (s.deflated_path, s.factor K_J) when its checks pass.
  static void try_deflated_path(Impl& s, const Eigen::SparseMatrix<double>& stiffness,
                                double mean_diagonal);
  // The cracks that a solve may close: U, Z = K'^-1 U, G, the all-closed capacitance factor,
  // and the cones' rays.
  static void add_extras(Impl& s, std::span<const Vec2> centroids,
                         std::span<const FragmentInterface> extra, double mean_area);
  // The fragment's rigid virtual velocities, orthonormal, in the scaled space.
  static void set_rigid_modes(Impl& s, std::span<const Vec2> centroids);
};

} // namespace fracture::solver
