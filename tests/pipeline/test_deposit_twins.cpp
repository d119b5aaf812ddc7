// The oedometer deposit's paths (pipeline/src/oedometer_deposit.cpp): the speed path against the
// deposit without it, the same sample bits (the solver's twins:
// tests/solver/test_fragment_world_twins.cpp); the layered deposit of samples taller than the
// paper's; the rest rule that lets a fraction of the grains move.
#include "oedometer_run.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

namespace fracture::pipeline {
namespace {

const std::filesystem::path kSmall =
    std::filesystem::path(FRACTURE_SOURCE_DIR) / "pipeline/scenes/oedometer_small.toml";

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Deposit {
  std::string sample;     ///< sample.json's text
  std::string state_hash; ///< summary.json final.state_hash after 2 loading steps
  nlohmann::json summary;
};

Deposit deposit(const std::vector<std::string>& overrides, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("fracture_deposit_twins_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<std::string> all = {"loading.duration=0.001", "output.pictures=false",
                                  "output.frame_interval=0"};
  all.insert(all.end(), overrides.begin(), overrides.end());
  const nlohmann::json summary = testing::run_oedometer(kSmall, all, dir);
  Deposit d{read_text(dir / "sample.json"), summary.at("final").at("state_hash").get<std::string>(),
            summary};
  std::filesystem::remove_all(dir);
  return d;
}

// An unbreakable deposit skips the glue forces (they cannot move the damage): the sample it
// settles, and the loading from it, are those of the deposit that computes them
// (experimental.deposit_glue_forces = true), with the scene's rigid hinges and with joints.
TEST(DepositTwins, SkippingTheUnbreakableGluesForcesSettlesTheSameSample) {
  for (const char* hinges : {"solver.hinges=\"rigid\"", "solver.hinges=\"joint\""}) {
    const std::vector<std::string> base = {"grains.count=4", hinges};
    std::vector<std::string> computed = base;
    computed.push_back("experimental.deposit_glue_forces=true");
    const Deposit skipped = deposit(base, "skipped"), with_forces = deposit(computed, "computed");
    EXPECT_GT(skipped.sample.size(), 1000u);
    EXPECT_EQ(skipped.sample, with_forces.sample) << hinges;
    EXPECT_EQ(skipped.state_hash, with_forces.state_hash) << hinges;
  }
}

// deposit.layer_height: the 12 grains' placement grid (2 columns, 6 rows of 0.074 m) in layers
// of 2 rows, each dropped once the one below is at rest: the deposit ends at rest with every
// particle, the loading's invariants hold on it (no deep overlap, nothing outside the box), and
// it settles lower than the grid's top. A layer at least as tall as the grid is the deposit of
// one layer, bit for bit. Measured with the deposit and NLGS rules of oedometer_run.hpp's
// kSmallSceneMeasuredWith (12 grains: one sample's height moves by a third with the deposit's
// rules, 0.14-0.20 m, so the packing bound below is that of the samples it was measured on).
TEST(DepositLayers, ATallGridFallsInLayersAndOneLayerIsTheDepositAsBefore) {
  std::vector<std::string> base = testing::kSmallSceneMeasuredWith;
  base.push_back("loading.duration=0.001");
  std::vector<std::string> layered = base, tall = base;
  layered.push_back("deposit.layer_height=0.15");
  tall.push_back("deposit.layer_height=5.0");
  const Deposit once = deposit(base, "once"), in_layers = deposit(layered, "layers"),
                one_layer = deposit(tall, "tall");
  EXPECT_EQ(once.summary.at("timing").at("deposit_layers"), 1);
  EXPECT_EQ(one_layer.summary.at("timing").at("deposit_layers"), 1);
  EXPECT_EQ(one_layer.sample, once.sample);
  EXPECT_EQ(in_layers.summary.at("timing").at("deposit_layers"), 3);
  EXPECT_NE(in_layers.sample, once.sample);
  EXPECT_EQ(in_layers.summary.at("particles"), once.summary.at("particles"));
  EXPECT_TRUE(in_layers.summary.at("invariants").at("held").get<bool>())
      << in_layers.summary.at("invariants").dump();
  // The same particles, moved down as a whole: their mass to round-off (areas of moved vertices).
  const double mass = once.summary.at("mass_initial_kg").get<double>();
  EXPECT_NEAR(in_layers.summary.at("mass_initial_kg").get<double>(), mass, 1e-12 * mass);
  const double height = in_layers.summary.at("sample_height").get<double>();
  EXPECT_LT(height, 6 * 0.0741);
  // The same packing as the single drop, to within what two deposits of one sample differ by.
  EXPECT_NEAR(height, once.summary.at("sample_height").get<double>(), 0.15 * height);
}

// deposit.rest_fraction: at rest once every grain but floor(fraction x grains) is below the rest
// speed. Below one grain (12 grains x 0.08 = 0.96) it is the strict rule, bit for bit; allowing
// one of the 12 grains (0.1 x 12 = 1.2, rounded down) the same trajectory is at rest sooner,
// and the summary says how many grains still moved then. (With these deposit rules both samples
// overlap by 0.19 mm, beyond the loading's invariants: the scene's own deposit removes it.)
TEST(DepositRest, AFractionOfMovingGrainsEndsTheDepositSoonerAndBelowOneGrainChangesNothing) {
  std::vector<std::string> base = testing::kSmallSceneMeasuredWith;
  std::vector<std::string> below_one = base, one = base;
  below_one.push_back("deposit.rest_fraction=0.08");
  one.push_back("deposit.rest_fraction=0.1");
  const Deposit strict = deposit(base, "strict"), zero = deposit(below_one, "below_one"),
                loose = deposit(one, "one_grain");
  EXPECT_EQ(zero.sample, strict.sample);
  EXPECT_EQ(zero.state_hash, strict.state_hash);
  const nlohmann::json& d_strict = strict.summary.at("deposit");
  const nlohmann::json& d_loose = loose.summary.at("deposit");
  EXPECT_EQ(d_strict.at("rest_fraction").get<double>(), 0.0);
  EXPECT_EQ(d_strict.at("end").at("moving_grains").get<int>(), 0);
  EXPECT_LT(d_strict.at("end").at("largest_speed_m_per_s").get<double>(), 1e-3);
  // Here one grain still slides when the eleven others have been at rest for 0.05 s: the loose
  // rule ends 5 steps sooner (1640 steps instead of 1645), a different sample.
  EXPECT_LT(d_loose.at("steps").get<std::int64_t>(), d_strict.at("steps").get<std::int64_t>());
  EXPECT_NE(loose.sample, strict.sample);
  EXPECT_LE(d_loose.at("end").at("moving_grains").get<int>(), 1);
  // The NLGS row updates of the deposit and of the loading's steps are reported.
  EXPECT_GT(strict.summary.at("timing").at("deposit_nlgs_row_visits").get<std::uint64_t>(), 0u);
  EXPECT_GT(strict.summary.at("nlgs_row_visits").get<std::uint64_t>(), 0u);
  // A fraction above the key's range is refused by name.
  std::vector<std::string> too_many = base;
  too_many.push_back("deposit.rest_fraction=0.5");
  try {
    deposit(too_many, "too_many");
    ADD_FAILURE() << "deposit.rest_fraction = 0.5 was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("deposit.rest_fraction"), std::string::npos) << e.what();
  }
}

} // namespace
} // namespace fracture::pipeline
