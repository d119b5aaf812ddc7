// A CSV series in a saved state (state.bin): its column count, row count and values, and back
// into a series of the same columns (appended to its rows). Internal to pipeline/src.
#pragma once

#include <vector>

#include "fracture/output/csv_series.hpp"
#include "fracture/solver/state_archive.hpp"

namespace fracture::pipeline::detail {

inline void save_series(solver::StateWriter& out, const output::CsvSeries& series) {
  out.size(series.columns().size());
  out.size(series.rows());
  for (std::size_t r = 0; r < series.rows(); ++r) {
    for (std::size_t c = 0; c < series.columns().size(); ++c) out.f64(series.at(r, c));
  }
}

inline void restore_series(solver::StateReader& in, output::CsvSeries& series) {
  const std::size_t columns = series.columns().size();
  in.expect_size(columns, "series column");
  const std::size_t rows = in.size(in.left() / (8 * columns), "series row");
  std::vector<double> row(columns);
  for (std::size_t r = 0; r < rows; ++r) {
    for (double& x : row) x = in.f64();
    series.add_row(row);
  }
}

} // namespace fracture::pipeline::detail
