// Export of one step's contact problem in FCLib's HDF5 format (the community format of
// frictional contact problems, read by Siconos and LMGC90), so a hard step can be solved by
// other codes and replayed by bench/bench_contact.cpp-style tools.
//
// What is written. The local problem of contact_solver.hpp with n_c contact rows and n_i
// interface rows, in FCLib's mixed local form (spacedim 2, r per contact as (r_n, r_t)):
//   u = W r + V lambda + q,   V^T r + R lambda + s = 0,   r, u: Signorini–Coulomb (De Saxcé)
// where r are the contact impulses, lambda the interface impulses (bilateral rows), and, from
// the Delassus blocks W_kl = sum over bodies shared by rows k and l of s_k s_l G_kb M_b^-1
// G_lb^T (G_kb the 2x3 map from body b's velocity to row k's local velocity; s = -1 on body a,
// +1 on body b):
//   W = W_cc,  V = W_ci,  R = W_ii + C (C: each interface's compliance),
//   q = U_c - W_cc r - W_ci lambda,   s = U_i - W_ic r - W_ii lambda
// with U = H^T v + b the local velocities including the bias, read at the velocities v that
// the caller passes (which must contain the rows' impulses, as after a solve): q and s are the
// free local velocities H^T v_free + b. Without interface rows V, R and s are omitted (the
// pure local problem /fclib_local/{W, vectors/{q, mu}, spacedim}). W is stored as compressed
// columns (nz = -1), in 1/kg; q, s in m/s; impulses in N s.
// /solution holds the rows' impulses (r, and lambda as l) with u = W r + V lambda + q; the
// optional warm start goes to /guesses/1 (r, l, and its u).
// FCLib's writer aborts the process on malformed input (its ASSERT calls exit): everything is
// checked here first and reported by exception instead.
#pragma once

#include <span>
#include <string>

#include "fracture/solver/contact_solver.hpp"

namespace fracture::output {

struct FclibProblemInfo {
  std::string title;       ///< e.g. "oedometer step 1234"
  std::string description; ///< free text (scene, time, units)
  std::string math_info;   ///< known properties (e.g. "hyperstatic, mu = 1")
};

/// Writes the local problem, the solution (the rows' impulses) and, if `warm_start` is not
/// empty (one (r_n, r_t) per row, N s), the warm start as guess 1, to a new file at `path`
/// (an existing file is replaced). Throws std::invalid_argument for inconsistent sizes, body
/// indices out of range, non-finite values or no rows, std::runtime_error if FCLib fails.
void write_fclib_local(const std::string& path, std::span<const solver::ConstraintRow> rows,
                       std::span<const solver::BodyVelocity> v,
                       std::span<const solver::InverseMass> inv,
                       std::span<const solver::Vec2> warm_start, const FclibProblemInfo& info);

} // namespace fracture::output
