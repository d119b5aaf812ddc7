// Interface forces inside a rigid fragment (docs/model.md §5).
//
// A fragment is a set of particles joined by intact interfaces. The interfaces are rigid, so the
// fragment moves as one rigid body and kinematics says nothing about the forces inside it. Each
// particle p needs from its interfaces the wrench w_p = (f_p, m_p) that closes its balance of
// momentum over the step:
//   w_p = (m_p dv_p / h, I_p dw / h) - (gravity, applied and contact forces on p, their moment)
// An interface k joins particles a and b at x_k with unit normal n_k (from a to b) and
// t_k = perp(n_k); its force F_k = (N_k, T_k), tension positive, acts as N n + T t on a at x_k and
// as the opposite on b, with no moment (the paper's homogeneous stress on S). Then B F = w, B the
// 3P x 2K equilibrium matrix. Among all F that balance, take the least complementary energy
//   min  sum_k |F_k|^2 / S_k      subject to  B F = w
//   =>   F = W B^T lambda,   K lambda = w,   K = B W B^T,   W = diag(S_k, S_k)
// — the stiff limit of elastic interfaces whose stiffness grows with their area; unique and
// independent of any ordering.
//
// K is 3P x 3P, sparse (a particle couples only to its neighbours), symmetric positive
// semi-definite. Its null space holds the fragment's 3 rigid motions (internal forces do no work
// on them) and, for a particle hinged by a single interface, mechanism modes. So:
//  1. w is projected onto the self-balanced subspace (net force and net moment removed; the
//     fragment's own balance makes them zero up to round-off, and `imbalance` reports them);
//  2. lambda is fixed up to a rigid motion (B^T kills those), so the three unknowns of one
//     particle (the one with most interfaces) are pinned to zero: the rest of K is positive
//     definite when the fragment has no mechanism, and is factored once (Eigen SimplicialLDLT)
//     and solved exactly, one solve per call. If a pivot of that factor falls below 1e-5 of K's
//     mean diagonal (a mechanism or near-mechanism), K + eps I (eps = 1e-8 of the mean diagonal)
//     is factored and its pivots at eps locate the null space: the coordinates J where they sit
//     are pinned too and the null vectors N of K (N_J = I) computed once; a solve then projects
//     w orthogonally off the null space of the system (the load that no interface can carry,
//     as the least-squares solution would), solves once, and adds the null-space part that closed
//     cracks fix (the `deflated` path: fragment_force_deflation.cpp has the algebra). Where that
//     factorisation fails its checks (a near-mechanism), K + eps I itself is kept and two steps
//     of iterative refinement remove the regularization's bias on the consistent part (three
//     solves per call, per round of solve_opening_cracks). docs/fragment-solver.md has the timings;
//  3. F = W B^T lambda is blind to null-space components of lambda (B^T kills them).
// A load along a mechanism mode cannot be balanced by pin forces: `residual` reports how much of
// w is left unbalanced (zero for fragments in which every particle is held by two interfaces
// or more, as in a Delaunay-connected grain).
//
// Moment rows are scaled by 1/L (L = mean distance from particle centroids to their interfaces)
// so that forces and moments weigh alike in the projection and in K's conditioning.
//
// Everything is in the fragment's own frame: B depends only on the geometry relative to the
// fragment, which a rigid motion does not change, so one factorization serves until the fragment
// splits. Rotate w into that frame before solve(); N and T need no rotating back.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "fracture/solver/law/interface_law.hpp"
#include "fracture/solver/vec2.hpp"

namespace fracture::solver {

/// A force and a moment (about the particle's centroid): newtons, newton metres.
struct Wrench {
  Vec2 force;
  double moment = 0.0;
};

/// One intact interface of a fragment, in the fragment's frame. Indices are local to the fragment.
struct FragmentInterface {
  std::uint32_t a = 0, b = 0; ///< particles (local indices), a != b
  Vec2 point;                 ///< centre of the shared edge, metres
  Vec2 normal;                ///< unit normal from a to b
  double area = 0.0;          ///< S = length x thickness, m^2, > 0
  /// Extras (cracks) only, read by solve_coulomb_cracks: the Coulomb coefficient of the crack's
  /// faces, >= 0 (its force stays in the cone |T| <= friction (-N)). Ignored for interfaces.
  double friction = 0.0;
};

class FragmentForceSolver {
  struct Build; // the steps of the construction (fragment_force_assembly.cpp)
  struct Solve; // the steps of a solve (fragment_forces.cpp)

public:
  /// Builds and factors K for particles with the given centroids (metres, fragment frame).
  /// Throws std::invalid_argument for an index out of range, a != b violated, area <= 0, or a
  /// normal that is not unit length.
  /// `extra`: interfaces that a solve may switch on (closed cracks inside the fragment). Any
  /// subset of them is solved without refactoring, by the Woodbury identity on K + U_S U_S^T
  /// (U: their W^1/2-scaled columns; K pinned or regularized as above), at the cost of 2 E
  /// solves once here and a dense 2|S| x 2|S| system per solve.
  /// `deflate`: a fragment with mechanisms takes the deflated path (true, the default) or
  /// K + eps I with two refinement steps (false, kept for comparisons of error and cost:
  /// bench/bench_fragment_forces.cpp, studies/fragment_force_paths.py).
  FragmentForceSolver(std::span<const Vec2> centroids,
                      std::span<const FragmentInterface> interfaces,
                      std::span<const FragmentInterface> extra = {}, bool deflate = true);
  ~FragmentForceSolver();
  FragmentForceSolver(FragmentForceSolver&&) noexcept;
  FragmentForceSolver& operator=(FragmentForceSolver&&) noexcept;

  struct Result {
    std::vector<law::Force> forces; ///< per interface: N (tension positive), T, newtons
    double imbalance = 0.0;         ///< |net wrench of w| / |w| (should be round-off)
    double residual = 0.0;          ///< |B F - w_balanced| / |w| (0 unless a mechanism is loaded)
    /// solve_coulomb_cracks only: rounds of its active set (solves of a reduced problem), and
    /// whether it stopped at its cap or at a degenerate point without proving the optimum (the
    /// forces are then admissible, in equilibrium as far as they can be, but not shown least).
    std::size_t crack_rounds = 0;
    bool crack_stalled = false;
  };
  /// `required[p]`: the wrench particle p must receive from its interfaces, fragment frame.
  /// The extras are all open (carry nothing).
  Result solve(std::span<const Wrench> required) const;
  /// The same with the extras flagged in `closed` (one flag per extra) carrying force too;
  /// `forces` then holds the interfaces, then the extras (zero for open ones). An empty
  /// `closed` means all open. Throws std::invalid_argument for a flag count other than E.
  Result solve(std::span<const Wrench> required, std::span<const std::uint8_t> closed) const;
  /// The active set on the extras (closed cracks that carry no tension): starts with every
  /// extra closed, opens those whose normal force comes out tensile, and solves again until none
  /// does; `closed` receives the final flags. The same result, bit for bit, as calling
  /// solve(required, closed) round by round, but w's projection and the sparse solve are done
  /// once, and the all-closed round reuses a factor kept from construction.
  /// What a round of the active set needs that depends only on which extras are closed: the
  /// LDL^T of the capacitance matrix I + G_SS and, on the deflated path, the split of the null
  /// space by V_S (an eigen-decomposition). A quiet fragment meets the same sets step after step;
  /// kept here, the last few are not computed again. The caller owns one per solver and uses it
  /// from one thread at a time (the oedometer's fragments: one each). Results are the same bits
  /// with or without it; it empties itself when used with another solver, and a copy starts
  /// empty (it is a cache, not state).
  class CrackSets {
  public:
    CrackSets();
    ~CrackSets();
    CrackSets(const CrackSets&);
    CrackSets& operator=(const CrackSets&);
    CrackSets(CrackSets&&) noexcept;
    CrackSets& operator=(CrackSets&&) noexcept;
    std::size_t kept() const; ///< sets held now (at most 8)
    std::size_t hits() const; ///< rounds that found their set here, since construction
    /// solve_coulomb_cracks: reduced problems whose decomposition was found here, and those
    /// computed (since construction, or since it last emptied itself).
    std::size_t cone_hits() const;
    std::size_t cone_misses() const;

  private:
    friend struct FragmentForceSolver::Solve;
    struct Store;
    std::unique_ptr<Store> store_;
  };
  Result solve_opening_cracks(std::span<const Wrench> required, std::vector<std::uint8_t>& closed,
                              CrackSets* kept = nullptr) const;
  /// The least-energy forces with every crack's force admissible for a crack that does not
  /// slide: in its Coulomb cone, |T| <= friction (-N), zero when it opens (docs/model.md §5;
  /// docs/fragment-solver.md, "Closed cracks"). The energy is strictly convex and the cones
  /// convex, so the answer is unique. In each cone's edge rays (N, T) ~ (-1, +-friction), the
  /// cone is the nonnegative combinations z >= 0, and the crack forces minimise a small dense
  /// strictly convex quadratic over z >= 0: a primal active set solves it exactly (each round one
  /// reduced solve; the energy never rises). With a mechanism (deflated path) the cracks first
  /// carry as much of the mechanism's load as their cones allow (a nonnegative least-squares
  /// problem; the rest is `residual`), then the least energy among the forces that do. `closed`
  /// receives 1 for each crack that carries force. Unlike solve_opening_cracks this re-tests
  /// open cracks: one opened early closes again when its would-be force points into its cone.
  /// `kept` (as for solve_opening_cracks) keeps the active sets' decompositions of the sets
  /// they met (the reduced problems' factors, by set): the same bits with or without it.
  Result solve_coulomb_cracks(std::span<const Wrench> required, std::vector<std::uint8_t>& closed,
                              CrackSets* kept = nullptr) const;
  std::size_t extra_count() const;

  std::size_t particle_count() const;
  std::size_t interface_count() const;
  /// Independent motions of the particles, beyond the fragment's 3 rigid ones, that the
  /// interfaces do not resist (pin mechanisms). 0 when the pinned factor is positive definite
  /// (every pivot at least 1e-5 of K's mean diagonal); otherwise the number of pivots of the
  /// factor of K + eps I below 1e3 eps, minus 3. Near-mechanisms count too.
  std::size_t mechanism_modes() const;

  /// How solves are done: `pinned` (no mechanism: one exact solve), `deflated` (mechanisms whose
  /// null vectors were found exactly: one exact solve on the range of the system, the null part
  /// by small dense algebra), `regularized` (K + eps I with two refinement steps: where the
  /// deflation's checks fail, e.g. a near-mechanism whose pivot sits between round-off and 1e-7 of
  /// the mean diagonal).
  enum class Path { pinned, deflated, regularized };
  Path path() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace fracture::solver
