// Frictional contact problems in FCLib's HDF5 format (the community format that Siconos and
// LMGC90 read and write), so that a step's contact problem can be solved again by other codes
// and other solvers without the scene.
//
// A file holds the local problem of one step, in 2D (spacedim = 2): find r, U with
//   U = W r + q,   per contact (normal first):  0 <= r_n _|_ U_n + mu |U_t| >= 0 ... (the
//   Coulomb cone |r_t| <= mu r_n with De Saxcé's modified velocity),
// as `/fclib_local` {W (sparse, compressed columns), vectors q, mu, spacedim, info}, the warm
// start as `/guesses/1` (r) and the solver's answer as `/solution` (r, u). Plain types only: no
// solver header is included (pipeline/ converts). Files are written to a temporary name in the
// same folder and renamed, so a reader never sees a half-written problem.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace fracture::output {

struct FclibLocal {
  int contacts = 0;                          ///< n_c; W is 2 n_c x 2 n_c
  std::vector<int> column_start;             ///< CSC pointers, size 2 n_c + 1
  std::vector<int> row_index;                ///< size nnz
  std::vector<double> value;                 ///< W entries, 1/kg
  std::vector<double> q;                     ///< m/s, size 2 n_c
  std::vector<double> mu;                    ///< size n_c
  std::vector<double> guess_r;               ///< warm start, N s (empty: none written)
  std::vector<double> solution_r;            ///< solver's impulses, N s (empty: none written)
  std::vector<double> solution_u;            ///< formal local velocities, m/s
  std::string title, description, math_info; ///< the file's info strings
};

/// Writes `problem` to `path` (created or replaced). Throws std::runtime_error naming the path
/// and what failed; on failure `path` is left as it was.
void write_fclib_local(const std::filesystem::path& path, const FclibLocal& problem);

/// Reads a file written by write_fclib_local (or any FCLib 2D local problem in compressed
/// columns). Throws std::runtime_error naming the path when it is not one.
FclibLocal read_fclib_local(const std::filesystem::path& path);

} // namespace fracture::output
