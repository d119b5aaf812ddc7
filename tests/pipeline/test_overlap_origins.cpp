// Where overlaps come from (pipeline/src/overlap_origins.hpp, output.overlap_events): the
// classification on hand-made contact lists with a known answer, its state round trip, and on a
// run: read-only (the same bits with and without it), its summary the sum of its file, every row
// what its origin says, and a resumed run's file the uninterrupted run's.
#include "overlap_origins.hpp"

#include "fracture/output/csv_series.hpp"
#include "oedometer_run.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace fracture::pipeline {
namespace {

using detail::OverlapOrigin;
using detail::OverlapOrigins;

constexpr double kDepth = 5e-5; // m

solver::ContactPoint point(std::uint32_t a, std::uint32_t b, double gap) {
  solver::ContactPoint c;
  c.body_a = a;
  c.body_b = b;
  c.gap = gap;
  return c;
}

// An interface, broken at `broken_at` (s) or intact (< 0).
solver::GluedInterface interface(std::uint32_t a, std::uint32_t b, double broken_at) {
  solver::GluedInterface g;
  g.body_a = a;
  g.body_b = b;
  g.intact = broken_at < 0.0;
  g.broken_at_time = broken_at;
  return g;
}

double spin_of(std::uint32_t b) {
  return 0.5 * b;
}

TEST(OverlapOrigins, EachOriginIsWhatThePairWasAtTheStepBefore) {
  EXPECT_EQ(detail::classify_overlap(nullptr, kDepth, false), OverlapOrigin::appeared);
  EXPECT_EQ(detail::classify_overlap(nullptr, kDepth, true), OverlapOrigin::broken_interface);
  const double open = 2e-4, shallow = -4e-5, deep = -2e-4;
  EXPECT_EQ(detail::classify_overlap(&open, kDepth, false), OverlapOrigin::landing);
  EXPECT_EQ(detail::classify_overlap(&shallow, kDepth, false), OverlapOrigin::landing);
  EXPECT_EQ(detail::classify_overlap(&deep, kDepth, true), OverlapOrigin::deepening);
  EXPECT_STREQ(detail::origin_name(OverlapOrigin::broken_interface), "broken_interface");
}

// Step 1 has no step before: nothing is counted. Step 2: pair (1,2) lands (+0.2 mm -> -0.2 mm,
// its deepest point counted), (3,4) deepens by 0.2 mm, (5,6) appears at -0.3 mm (its interface
// broke long before), (8,7) appears at -0.3 mm where its interface broke in step 1 (steps of 1
// ms), a wall's pair
// (0,13) lands: five events. (9,10) deepens and (11,12) lands by less than d: no events.
TEST(OverlapOrigins, AStepsEventsAndTheirSummaryOnAHandMadeContactList) {
  const std::vector<solver::GluedInterface> glue = {interface(7, 8, 0.0095), interface(1, 2, 0.001),
                                                    interface(5, 6, 0.001)};
  OverlapOrigins o(kDepth, glue);
  const std::vector<solver::ContactPoint> first = {point(1, 2, 2e-4),  point(2, 1, 3e-4),
                                                   point(3, 4, -1e-4), point(9, 10, -1e-4),
                                                   point(11, 12, 0.0), point(0, 13, 1e-4)};
  o.observe(first, glue, 0.010, 1, false, spin_of);
  EXPECT_EQ(o.events().rows(), 0u) << "the first step has no step before";
  const std::vector<solver::ContactPoint> second = {
      point(1, 2, -1e-4), point(2, 1, -2e-4),    point(3, 4, -3e-4),   point(5, 6, -3e-4),
      point(8, 7, -3e-4), point(9, 10, -1.3e-4), point(11, 12, -4e-5), point(13, 0, -2e-4)};
  o.observe(second, glue, 0.011, 2, true, spin_of);
  const output::CsvSeries& e = o.events();
  ASSERT_EQ(e.rows(), 5u);
  // Rows in pair order: (0,13), (1,2), (3,4), (5,6), (7,8).
  const std::vector<std::pair<int, int>> pairs = {{0, 13}, {1, 2}, {3, 4}, {5, 6}, {7, 8}};
  const std::vector<OverlapOrigin> origins = {OverlapOrigin::landing, OverlapOrigin::landing,
                                              OverlapOrigin::deepening, OverlapOrigin::appeared,
                                              OverlapOrigin::broken_interface};
  const std::vector<double> gaps = {-2e-4, -2e-4, -3e-4, -3e-4, -3e-4};
  for (std::size_t r = 0; r < 5; ++r) {
    EXPECT_EQ(e.at(r, 0), 0.011);
    EXPECT_EQ(e.at(r, 1), 2.0);
    EXPECT_EQ(e.at(r, 2), pairs[r].first);
    EXPECT_EQ(e.at(r, 3), pairs[r].second);
    EXPECT_EQ(e.at(r, 4), static_cast<int>(origins[r])) << "row " << r;
    EXPECT_EQ(e.at(r, 7), gaps[r]);
    EXPECT_EQ(e.at(r, 8), 1.0) << "the step before capped";
    EXPECT_EQ(e.at(r, 9), spin_of(pairs[r].first));
  }
  EXPECT_EQ(e.at(1, 5), 1.0);
  EXPECT_EQ(e.at(1, 6), 2e-4) << "the pair's deepest point at the step before";
  EXPECT_EQ(e.at(3, 5), 0.0) << "not in the problem before";
  const nlohmann::json s = o.summary()["origins"];
  EXPECT_EQ(s["landing"]["events"], 2);
  EXPECT_DOUBLE_EQ(s["landing"]["grown_m"].get<double>(), 4e-4) << "from 0 where it was open";
  EXPECT_DOUBLE_EQ(s["deepening"]["grown_m"].get<double>(), 2e-4);
  EXPECT_DOUBLE_EQ(s["appeared"]["deepest_m"].get<double>(), 3e-4);
  EXPECT_EQ(s["broken_interface"]["events"], 1);
  // The deepest overlap, 0.3 mm, is three pairs'; the lowest, (3,4), gained 0.2 mm deepening and
  // had 0.1 mm before.
  nlohmann::json deepest = o.summary()["deepest"];
  EXPECT_EQ(deepest["particle_a"], 3);
  EXPECT_DOUBLE_EQ(deepest["split_m"]["deepening"].get<double>(), 2e-4);
  EXPECT_NEAR(deepest["split_m"]["outside_events"].get<double>(), 1e-4, 1e-18);
  // Step 3: (3,4) has separated, (5,6) is 0.02 mm deeper (no event): the deepest now, its 0.3 mm
  // appeared in one event and 0.02 mm outside events.
  const std::vector<solver::ContactPoint> third = {point(5, 6, -3.2e-4)};
  o.observe(third, glue, 0.012, 3, false, spin_of);
  EXPECT_EQ(o.events().rows(), 5u);
  deepest = o.summary()["deepest"];
  EXPECT_EQ(deepest["particle_a"], 5);
  EXPECT_DOUBLE_EQ(deepest["overlap_m"].get<double>(), 3.2e-4);
  EXPECT_DOUBLE_EQ(deepest["time_s"].get<double>(), 0.012);
  EXPECT_DOUBLE_EQ(deepest["split_m"]["appeared"].get<double>(), 3e-4);
  EXPECT_NEAR(deepest["split_m"]["outside_events"].get<double>(), 2e-5, 1e-18);
}

// Saved after step 1 and restored into another instance, step 2 gives the same rows as the
// instance that went on: what a resumed run relies on.
TEST(OverlapOrigins, ARestoredStateClassifiesTheNextStepAsTheOriginalDoes) {
  const std::vector<solver::GluedInterface> glue = {interface(7, 8, 0.015)};
  const std::vector<solver::ContactPoint> first = {point(1, 2, 2e-4), point(3, 4, -1e-4)};
  const std::vector<solver::ContactPoint> second = {point(1, 2, -2e-4), point(3, 4, -3e-4),
                                                    point(7, 8, -3e-4)};
  OverlapOrigins a(kDepth, glue);
  a.observe(first, glue, 0.01, 1, false, spin_of);
  a.observe(second, glue, 0.02, 2, false, spin_of);
  solver::StateWriter out;
  OverlapOrigins b(kDepth, glue);
  b.observe(first, glue, 0.01, 1, false, spin_of);
  b.save_state(out);
  OverlapOrigins c(kDepth, glue);
  solver::StateReader in(out.bytes());
  c.restore_state(in);
  EXPECT_TRUE(in.done());
  c.observe(second, glue, 0.02, 2, false, spin_of);
  EXPECT_EQ(c.events().to_string(), a.events().to_string());
  EXPECT_EQ(a.events().rows(), 3u);
  solver::StateReader wrong(std::string_view("\x03\0\0\0\0\0\0\0abc", 11));
  EXPECT_THROW(c.restore_state(wrong), solver::StateError);
  EXPECT_THROW(OverlapOrigins(0.0, glue), std::invalid_argument);
}

const std::filesystem::path kScene =
    std::filesystem::path(FRACTURE_SOURCE_DIR) / "pipeline/scenes/oedometer_small.toml";

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The events file as rows of numbers (header dropped).
std::vector<std::vector<double>> rows_of(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) r.push_back(std::stod(cell));
    rows.push_back(r);
  }
  return rows;
}

// The tiny sample at its loose NLGS collapses at the end of its ramp: overlaps of every kind to
// classify. The events are read-only, add up to their summary, each row is what its origin says,
// and a run stopped and resumed writes the uninterrupted run's file.
TEST(OverlapOrigins, ARunsEventsAreReadOnlyConsistentAndResumeToTheSameFile) {
  const auto base = with(testing::kTinyOedometer, {"output.frame_interval=0"});
  const auto on = with(base, {"output.overlap_events=true"});
  const auto off_dir = test_support::fresh_dir("origins_off");
  const auto on_dir = test_support::fresh_dir("origins_on");
  const auto split_dir = test_support::fresh_dir("origins_split");
  const nlohmann::json off = testing::run_oedometer(kScene, base, off_dir);
  const nlohmann::json whole = testing::run_oedometer(kScene, on, on_dir);
  EXPECT_EQ(whole["final"]["state_hash"], off["final"]["state_hash"]) << "read-only";
  EXPECT_FALSE(off.contains("overlap_origins"));
  EXPECT_FALSE(std::filesystem::exists(off_dir / "overlap_events.csv"));

  const double d = whole["overlap_origins"]["depth_m"].get<double>();
  EXPECT_DOUBLE_EQ(d, 0.01 * whole["mean_particle_diameter_m"].get<double>());
  const auto rows = rows_of(on_dir / "overlap_events.csv");
  ASSERT_GT(rows.size(), 5u) << "the collapse must make overlaps for the test to mean anything";
  std::map<int, std::int64_t> count;
  double deepest = 0.0;
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 11u);
    const int origin = static_cast<int>(r[4]);
    const bool before = r[5] != 0.0;
    const double gap_before = r[6], gap = r[7];
    ++count[origin];
    deepest = std::max(deepest, -gap);
    EXPECT_GT(-gap - (before ? std::max(-gap_before, 0.0) : 0.0), d) << "grew by more than d";
    switch (static_cast<OverlapOrigin>(origin)) {
    case OverlapOrigin::landing:
      EXPECT_TRUE(before && gap_before > -d);
      break;
    case OverlapOrigin::deepening:
      EXPECT_TRUE(before && gap_before <= -d);
      break;
    case OverlapOrigin::appeared:
    case OverlapOrigin::broken_interface:
      EXPECT_FALSE(before);
      break;
    default:
      ADD_FAILURE() << "origin code " << origin;
    }
  }
  const nlohmann::json& by = whole["overlap_origins"]["origins"];
  std::int64_t total = 0;
  for (const char* name : {"landing", "deepening", "appeared", "broken_interface"}) {
    total += by[name]["events"].get<std::int64_t>();
  }
  EXPECT_EQ(total, static_cast<std::int64_t>(rows.size()));
  EXPECT_EQ(by["landing"]["events"].get<std::int64_t>(), count[1]);
  EXPECT_EQ(by["deepening"]["events"].get<std::int64_t>(), count[2]);
  EXPECT_LE(deepest, whole["max_overlap_m"].get<double>()) << "events are overlaps the run had";
  // Each origin's growth is its rows' growth summed; the deepest overlap seen is the run's, its
  // split adding up to it.
  std::map<int, double> grown;
  for (const auto& r : rows) {
    grown[static_cast<int>(r[4])] += -r[7] - (r[5] != 0.0 ? std::max(-r[6], 0.0) : 0.0);
  }
  EXPECT_NEAR(by["landing"]["grown_m"].get<double>(), grown[1], 1e-12);
  EXPECT_NEAR(by["deepening"]["grown_m"].get<double>(), grown[2], 1e-12);
  const nlohmann::json& seen = whole["overlap_origins"]["deepest"];
  EXPECT_LE(seen["overlap_m"].get<double>(), whole["max_overlap_m"].get<double>());
  EXPECT_GE(seen["overlap_m"].get<double>(), deepest) << "no event deeper than the deepest seen";
  double parts = 0.0;
  for (const auto& [name, part] : seen["split_m"].items()) parts += part.get<double>();
  EXPECT_NEAR(parts, seen["overlap_m"].get<double>(), 1e-12);

  testing::run_oedometer(kScene, with(on, {"output.stop_at_step=437"}), split_dir);
  const nlohmann::json resumed = testing::run_oedometer(kScene, on, split_dir, /*resume=*/true);
  EXPECT_EQ(resumed["final"]["state_hash"], whole["final"]["state_hash"]);
  EXPECT_EQ(read_file(split_dir / "overlap_events.csv"), read_file(on_dir / "overlap_events.csv"));
  EXPECT_EQ(resumed["overlap_origins"], whole["overlap_origins"]);
  for (const auto& dir : {off_dir, on_dir, split_dir}) std::filesystem::remove_all(dir);
}

} // namespace
} // namespace fracture::pipeline
