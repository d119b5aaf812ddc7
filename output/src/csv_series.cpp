#include "fracture/output/csv_series.hpp"

#include "fracture/output/atomic_file.hpp"

#include <charconv>
#include <stdexcept>

namespace fracture::output {

CsvSeries::CsvSeries(std::vector<Column> columns) : columns_(std::move(columns)) {
  if (columns_.empty()) throw std::invalid_argument("CsvSeries needs at least one column");
}

void CsvSeries::add_row(const std::vector<double>& values) {
  if (values.size() != columns_.size()) {
    throw std::invalid_argument("CsvSeries row has " + std::to_string(values.size()) +
                                " values, header has " + std::to_string(columns_.size()));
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
