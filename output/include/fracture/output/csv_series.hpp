// A time series written as CSV: a header of "name [unit]" columns, one row per output time.
// Rows accumulate in memory; write() replaces the file atomically, so a reader (or an
// interrupted run) always sees a complete file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace fracture::output {

struct Column {
  std::string name; ///< e.g. "time"
  std::string unit; ///< e.g. "s"; "1" for dimensionless
};

class CsvSeries {
public:
  explicit CsvSeries(std::vector<Column> columns);

  /// Appends one row; throws std::invalid_argument if its size differs from the header's, and
  /// std::runtime_error naming the column and the row (with the first column's value, the time)
  /// if a value is NaN or infinite.
  void add_row(const std::vector<double>& values);

  std::size_t rows() const { return values_.size() / columns_.size(); }
  const std::vector<Column>& columns() const { return columns_; }
  double at(std::size_t row, std::size_t column) const;

  /// Header "time [s],stress [Pa],..." then rows, each value in the shortest form that reads back
  /// exactly.
  std::string to_string() const;
  void write(const std::filesystem::path& path) const;

private:
  std::vector<Column> columns_;
  std::vector<double> values_;
};

} // namespace fracture::output
