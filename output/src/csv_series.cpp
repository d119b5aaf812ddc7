#include "fracture/output/csv_series.hpp"

#include "fracture/output/atomic_file.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fracture::output {

CsvSeries::CsvSeries(std::vector<Column> columns) : columns_(std::move(columns)) {
  if (columns_.empty()) throw std::invalid_argument("CsvSeries needs at least one column");
}

void CsvSeries::add_row(const std::vector<double>& values) {
  if (values.size() != columns_.size()) {
    throw std::invalid_argument("CsvSeries row has " + std::to_string(values.size()) +
                                " values, header has " + std::to_string(columns_.size()));
  }
  // A NaN or infinity stops the run here, at the step that produced it, rather than reaching
  // series.csv as "nan" that every reader would take for data.
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (std::isfinite(values[c])) continue;
    std::string row = "row " + std::to_string(rows() + 1);
    if (c != 0 && std::isfinite(values[0])) {
      char first[32];
      const auto end = std::to_chars(first, first + sizeof first, values[0]).ptr;
      row +=
          " (" + columns_[0].name + " = " + std::string(first, end) + " " + columns_[0].unit + ")";
    }
    throw std::runtime_error("series: column '" + columns_[c].name + " [" + columns_[c].unit +
                             "]' is " + (std::isnan(values[c]) ? "nan" : "infinite") + " at " +
                             row +
                             ": expected a finite number (the run diverged or the "
                             "quantity is undefined)");
  }
  values_.insert(values_.end(), values.begin(), values.end());
}

double CsvSeries::at(std::size_t row, std::size_t column) const {
  return values_.at(row * columns_.size() + column);
}

std::string CsvSeries::to_string() const {
  std::string text;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c) text += ',';
    text += columns_[c].name + " [" + columns_[c].unit + "]";
  }
  text += '\n';
  char buffer[32];
  for (std::size_t i = 0; i < values_.size(); ++i) {
    // Shortest representation that reads back to the same double.
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, values_[i]);
    text.append(buffer, result.ptr);
    text += ((i + 1) % columns_.size() == 0) ? '\n' : ',';
  }
  return text;
}

void CsvSeries::write(const std::filesystem::path& path) const {
  write_file_atomically(path, to_string());
}

} // namespace fracture::output
