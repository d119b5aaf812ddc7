// CSV series and atomic files (output/src/csv_series.cpp, output/src/atomic_file.cpp).
#include "fracture/output/atomic_file.hpp"
#include "fracture/output/csv_series.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

namespace fracture::output {
namespace {

using test_support::fresh_dir;

using test_support::slurp;

TEST(CsvSeries, HeaderNamesUnitsAndValuesReadBackExactly) {
  CsvSeries series({{"time", "s"}, {"stress", "Pa"}});
  series.add_row({0.1, 1.0 / 3.0});
  series.add_row({0.2, -2.5e-300});
  const std::string text = series.to_string();
  std::istringstream in(text);
  std::string header, row1, row2;
  std::getline(in, header);
  std::getline(in, row1);
  std::getline(in, row2);
  EXPECT_EQ(header, "time [s],stress [Pa]");
  EXPECT_EQ(std::strtod(row1.substr(row1.find(',') + 1).c_str(), nullptr), 1.0 / 3.0);
  EXPECT_EQ(std::strtod(row2.substr(row2.find(',') + 1).c_str(), nullptr), -2.5e-300);
  EXPECT_EQ(series.rows(), 2u);
  EXPECT_THROW(series.add_row({1.0}), std::invalid_argument);
}

TEST(AtomicFile, FailedWriteLeavesThePreviousFileIntact) {
  const auto dir = fresh_dir("atomic");
  const auto path = dir / "summary.json";
  write_file_atomically(path, "old");
  EXPECT_THROW(write_stream_atomically(path,
                                       [](std::ostream& out) {
                                         out << "half written";
                                         throw std::runtime_error("interrupted");
                                       }),
               std::runtime_error);
  EXPECT_EQ(slurp(path), "old");
  // No temporary left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  write_file_atomically(path, "new");
  EXPECT_EQ(slurp(path), "new");
  EXPECT_THROW(write_file_atomically(dir / "missing_dir" / "x", "y"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(CsvSeries, NonFiniteValueIsRefusedNamingTheColumnAndTheRow) {
  CsvSeries series({{"time", "s"}, {"stress", "Pa"}});
  series.add_row({0.1, 1.0});
  try {
    series.add_row({0.25, std::nan("")});
    FAIL() << "a NaN was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("column 'stress [Pa]' is nan at row 2 (time = 0.25 s)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(series.add_row({HUGE_VAL, 1.0}), std::runtime_error);
  EXPECT_EQ(series.rows(), 1u); // the refused rows were not kept
}

} // namespace
} // namespace fracture::output
