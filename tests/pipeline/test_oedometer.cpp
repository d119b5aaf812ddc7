// The `oedometer` scene end to end (pipeline/src/oedometer_scene.cpp, oedometer_sample.cpp) on
// a tiny sample: the shipped small scene cut down to three grains of about 14 particles. Checks
// the written files' structure, the physics of a ramp-and-hold run (nu never decreases, creep
// breakage under the constant load, mass conserved, nothing leaves the box), the VTK frames read
// back by VTK, the saved sample reused, resume == uninterrupted (state hash, series), and the
// errors for bad input.
#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/scenes.hpp"
#include "test_support.hpp"

#include "child_process.hpp"
#include "fracture/output/fclib_file.hpp"
#include "fracture/solver/worlds/fragment_world.hpp"
#include "oedometer_checkpoint.hpp"

#include <gtest/gtest.h>

#include "oedometer_run.hpp"
#include <nlohmann/json.hpp>

#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

namespace fracture::pipeline {
namespace {

const std::filesystem::path kScene =
    std::filesystem::path(FRACTURE_SOURCE_DIR) / "pipeline/scenes/oedometer_small.toml";

const std::vector<std::string>& kTiny = testing::kTinyOedometer; // (oedometer_run.hpp)

using test_support::fresh_dir;

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

nlohmann::json read_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

// checkpoint.json as a build before its checksum wrote it: format 2, no checksum.
void as_format_2(nlohmann::json& checkpoint) {
  checkpoint.erase("checksum");
  checkpoint["format"] = "fracture oedometer checkpoint 2 (state, or replay)";
}

// checkpoint.json with its checksum made to fit its fields again (what the build that wrote
// the edited fields would have written).
void rechecksum(nlohmann::json& j) {
  detail::Checkpoint c;
  c.steps = j.at("steps").get<std::int64_t>();
  c.state_hash = std::stoull(j.at("state_hash").get<std::string>());
  c.frame_times = j.at("frame_times").get<std::vector<double>>();
  if (j.contains("build")) c.build = j.at("build").get<std::string>();
  if (j.contains("state_file")) {
    c.state_file = j.at("state_file").get<std::string>();
    c.state_size = j.at("state_size").get<std::uint64_t>();
    c.state_checksum = std::stoull(j.at("state_checksum").get<std::string>());
  }
  for (const nlohmann::json& f : j.value("frame_files", nlohmann::json::array())) {
    c.frame_files.push_back({f.at("file").get<std::string>(), f.at("size").get<std::uint64_t>(),
                             std::stoull(f.at("checksum").get<std::string>())});
  }
  j["checksum"] = std::to_string(detail::checksum(detail::checkpoint_fields(c)));
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json run(const std::vector<std::string>& overrides, const std::filesystem::path& dir,
                   bool resume = false, bool replay = false) {
  return testing::run_oedometer(kScene, overrides, dir, resume, replay);
}

struct Series {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i].rfind(name + " [", 0) == 0) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Series read_series(const std::filesystem::path& file) {
  std::ifstream in(file);
  Series s;
  std::string line, cell;
  std::getline(in, line);
  std::stringstream h(line);
  while (std::getline(h, cell, ',')) s.header.push_back(cell);
  while (std::getline(in, line)) {
    std::stringstream r(line);
    std::vector<double> row;
    while (std::getline(r, cell, ',')) row.push_back(std::stod(cell));
    s.rows.push_back(row);
  }
  return s;
}

vtkSmartPointer<vtkPolyData> read_vtp(const std::filesystem::path& path) {
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.string().c_str());
  reader->Update();
  return reader->GetOutput();
}

// One uninterrupted tiny run shared by several tests.
class OedometerRun : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(fresh_dir("full"));
    summary_ = new nlohmann::json(run(kTiny, *dir_));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete summary_;
  }
  static std::filesystem::path* dir_;
  static nlohmann::json* summary_;
};
std::filesystem::path* OedometerRun::dir_ = nullptr;
nlohmann::json* OedometerRun::summary_ = nullptr;

// The invariants of summary.json are computed, not copied: the load's work is the stress
// series integrated over the platen's displacement (sigma e W dU, to the trapezoid rule's 2 %
// on 10 ms rows), the energy balance's largest rise is the series', the mass is the
// polygons', and fragments.csv tiles the sample (particles and mass add up).
TEST_F(OedometerRun, InvariantsAreMeasuredAndFragmentsTileTheSample) {
  const nlohmann::json& s = *summary_;
  ASSERT_TRUE(s.contains("invariants"));
  const nlohmann::json& checks = s["invariants"]["checks"];
  bool all = true;
  for (const char* name : {"overlap", "outside_box", "mass", "energy_gain"}) {
    ASSERT_TRUE(checks.contains(name)) << name;
    const double value = checks[name]["value"], bound = checks[name]["bound"];
    EXPECT_EQ(checks[name]["held"].get<bool>(), value <= bound) << name;
    all = all && value <= bound;
  }
  EXPECT_EQ(s["invariants"]["held"].get<bool>(), all);
  EXPECT_TRUE(checks["mass"]["held"].get<bool>());
  EXPECT_DOUBLE_EQ(checks["overlap"]["value"].get<double>(), s["max_overlap_m"].get<double>());
  EXPECT_NEAR(checks["overlap"]["bound"].get<double>(),
              0.02 * s["mean_particle_diameter_m"].get<double>(), 1e-15);

  const Series series = read_series(*dir_ / "series.csv");
  const std::size_t stress = series.column("stress"), u = series.column("platen_displacement"),
                    balance = series.column("energy_balance");
  const double eW = 1.0 * 0.13; // thickness x box width of kTiny
  double work = 0.0, worst = -1e300;
  for (std::size_t r = 1; r < series.rows.size(); ++r) {
    const auto &a = series.rows[r - 1], &b = series.rows[r];
    work += 0.5 * (a[stress] + b[stress]) * eW * (b[u] - a[u]);
  }
  // The invariant: the largest rise of the balance above its lowest value so far.
  double lowest = 0.0;
  for (const auto& row : series.rows) {
    lowest = std::min(lowest, row[balance]);
    worst = std::max(worst, row[balance] - lowest);
  }
  const double load_work = s["load_work_J"];
  ASSERT_GT(load_work, 0.0);
  EXPECT_NEAR(load_work, work, 0.02 * load_work);
  EXPECT_DOUBLE_EQ(worst, checks["energy_gain"]["value"].get<double>());
  EXPECT_LT(series.rows.back()[balance], 0.0) << "the contacts and cracks dissipate";
  // This tiny run's NLGS (1e-4, 200 sweeps) with joint hinges leaves overlaps of half a particle
  // and makes energy while pinned pairs turn into each other: the invariants say so.
  EXPECT_FALSE(checks["overlap"]["held"].get<bool>());
  EXPECT_GT(worst, 0.0);
  EXPECT_FALSE(s["invariants"]["held"].get<bool>());

  const Series fragments = read_series(*dir_ / "fragments.csv");
  double particles = 0.0, mass = 0.0;
  for (const auto& row : fragments.rows) {
    particles += row[fragments.column("particles")];
    mass += row[fragments.column("mass")];
  }
  EXPECT_EQ(fragments.rows.size(), s["final"]["fragments"].get<std::size_t>());
  EXPECT_EQ(particles, s["particles"].get<double>());
  EXPECT_NEAR(mass, s["mass_initial_kg"].get<double>(), 1e-12 * mass);
}

TEST_F(OedometerRun, SummaryHasTheIssueFields) {
  const nlohmann::json& s = *summary_;
  for (const char* key :
       {"grains", "particles", "interfaces_initial", "sample_height", "sample_width", "steps",
        "wall_time_s", "first_fracture_time", "timing", "t_F"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  EXPECT_EQ(s["grains"].get<int>(), 3);
  EXPECT_GT(s["particles"].get<int>(), 3 * 8);
  EXPECT_LT(s["particles"].get<int>(), 3 * 30);
  EXPECT_EQ(s["steps"].get<int>(), 1000); // 0.5 s / 5e-4 s
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_DOUBLE_EQ(s["sample_width"].get<double>(), 0.13);
  // Three grains of 5-6 cm in a 13 cm box settle two below, one on top: higher than one grain,
  // lower than three.
  EXPECT_GT(s["sample_height"].get<double>(), 0.06);
  EXPECT_LT(s["sample_height"].get<double>(), 0.18);
  for (const char* key : {"mesh_s", "deposit_s", "prepare_s", "loading_s"}) {
    EXPECT_TRUE(s["timing"].contains(key)) << key;
  }
  EXPECT_TRUE(s["first_fracture_time"].is_number());
  EXPECT_TRUE(std::filesystem::exists(*dir_ / "sample.json"));
  EXPECT_TRUE(std::filesystem::exists(*dir_ / "pictures/start.json"));
  EXPECT_TRUE(std::filesystem::exists(*dir_ / "pictures/end.json"));
}

TEST_F(OedometerRun, SeriesHasUnitsAndThePhysicsOfRampAndHold) {
  const Series s = read_series(*dir_ / "series.csv");
  const std::vector<std::string> expected = {"time [s]",
                                             "stress [Pa]",
                                             "strain [1]",
                                             "broken_fraction [1]",
                                             "platen_displacement [m]",
                                             "fragments [1]",
                                             "contacts [1]",
                                             "iterations [1]",
                                             "residual [1]"};
  ASSERT_GE(s.header.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(s.header[i], expected[i]);
  ASSERT_EQ(s.rows.size(), 51u); // t = 0 and every 0.01 s
  const std::size_t t = s.column("time"), sigma = s.column("stress"),
                    nu = s.column("broken_fraction");
  const std::size_t frag = s.column("fragments");
  double hold_start_nu = -1.0, hold_start_strain = -1.0;
  const std::size_t eps = s.column("strain");
  for (std::size_t r = 1; r < s.rows.size(); ++r) {
    EXPECT_GE(s.rows[r][nu], s.rows[r - 1][nu]) << "nu decreased at t = " << s.rows[r][t];
    EXPECT_GE(s.rows[r][frag], s.rows[r - 1][frag]);
    EXPECT_LE(s.rows[r][sigma], 150e3 * (1 + 1e-12));
    if (hold_start_nu < 0 && s.rows[r][sigma] >= 150e3 * (1 - 1e-12)) {
      hold_start_nu = s.rows[r][nu];
      hold_start_strain = s.rows[r][eps];
    }
  }
  // The ramp reaches the hold at 150e3 / 2.3e6 = 0.065 s; interfaces go on breaking at
  // constant load (delayed fracture), and grains split.
  ASSERT_GE(hold_start_nu, 0.0);
  EXPECT_GT(s.rows.back()[nu], hold_start_nu + 0.05);
  EXPECT_GT(s.rows.back()[frag], 3.0);
  // Strain creeps under the constant load as grains break (here by a collapse of the layer).
  EXPECT_GT(s.rows.back()[eps], hold_start_strain + 0.01);
  EXPECT_EQ(s.rows.back()[nu], (*summary_)["final"]["broken_fraction"].get<double>());
}

// fractures.csv: one row per interface broken in the loading, in time order, each nu the
// series' nu at the end; as many as the summary counts, the first ten times in the summary.
TEST_F(OedometerRun, FracturesFileListsEveryFractureInTimeOrder) {
  const Series f = read_series(*dir_ / "fractures.csv");
  const std::vector<std::string> expected = {
      "time [s]",       "step [1]",   "interface [1]",      "particle_a [1]",
      "particle_b [1]", "jumped [1]", "broken_fraction [1]"};
  EXPECT_EQ(f.header, expected);
  const nlohmann::json& s = *summary_;
  ASSERT_EQ(f.rows.size(), s["fractures"]["count"].get<std::size_t>());
  ASSERT_GT(f.rows.size(), 10u);
  const int initial = s["interfaces_initial"].get<int>();
  std::set<int> seen;
  for (std::size_t r = 0; r < f.rows.size(); ++r) {
    if (r > 0) {
      EXPECT_GE(f.rows[r][0], f.rows[r - 1][0]) << "row " << r;
    }
    EXPECT_GT(f.rows[r][0], 0.0);
    EXPECT_LE(f.rows[r][0], 0.5 + 1e-9);
    EXPECT_EQ(f.rows[r][5], 0.0) << "no event jump in this run";
    EXPECT_NEAR(f.rows[r][6], static_cast<double>(r + 1) / initial, 1e-12);
    EXPECT_TRUE(seen.insert(static_cast<int>(f.rows[r][2])).second) << "an interface twice";
    if (r < 10) {
      EXPECT_EQ(f.rows[r][0], s["fractures"]["first_times"][r].get<double>());
    }
  }
  EXPECT_EQ(f.rows.front()[0], s["first_fracture_time"].get<double>());
  EXPECT_DOUBLE_EQ(f.rows.back()[6], s["final"]["broken_fraction"].get<double>());
}

TEST_F(OedometerRun, MassIsConservedAndNoParticleLeavesTheBox) {
  const nlohmann::json& s = *summary_;
  EXPECT_NEAR(s["mass_final_kg"].get<double>(), s["mass_initial_kg"].get<double>(),
              1e-12 * s["mass_initial_kg"].get<double>());
  EXPECT_GT(s["mass_initial_kg"].get<double>(), 0.0);
  // A vertex may overlap a wall in a contact; a particle that left the box would be outside by
  // more than its own size. Bound: half the particle size (12 mm here). Measured: 3 mm during
  // the collapse, 0.05 mm at rest.
  EXPECT_LT(s["max_outside_box_m"].get<double>(), 0.006);
  EXPECT_LT(std::abs(s["final"]["platen_angle"].get<double>()), 0.01);
}

TEST_F(OedometerRun, VtkFramesReadBackWithTheExpectedArrays) {
  const std::filesystem::path vtk = *dir_ / "vtk";
  ASSERT_TRUE(std::filesystem::exists(vtk / "series.pvd"));
  EXPECT_EQ((*summary_)["vtk_frames"].get<int>(), 6); // t = 0, 0.1, ..., 0.5
  const int particles = (*summary_)["particles"].get<int>();
  auto p = read_vtp(vtk / "particles_000005.vtp");
  ASSERT_EQ(p->GetNumberOfCells(), particles);
  for (const char* name : {"grain_id", "fragment_id", "velocity"}) {
    EXPECT_NE(p->GetCellData()->GetArray(name), nullptr) << name;
  }
  double max_fragment = 0.0;
  for (vtkIdType c = 0; c < p->GetNumberOfCells(); ++c) {
    max_fragment = std::max(max_fragment, p->GetCellData()->GetArray("fragment_id")->GetTuple1(c));
  }
  EXPECT_EQ(max_fragment + 1.0, (*summary_)["final"]["fragments"].get<double>());
  auto f = read_vtp(vtk / "interfaces_000005.vtp");
  for (const char* name : {"damage", "broken", "interface_normal_force",
                           "interface_tangential_force", "area", "break_time"}) {
    EXPECT_NE(f->GetCellData()->GetArray(name), nullptr) << name;
  }
  // Cracks: the broken interfaces, each with a break time inside the run.
  auto cracks = read_vtp(vtk / "cracks_000005.vtp");
  ASSERT_GT(cracks->GetNumberOfCells(), 0);
  for (vtkIdType c = 0; c < cracks->GetNumberOfCells(); ++c) {
    const double tb = cracks->GetCellData()->GetArray("break_time")->GetTuple1(c);
    EXPECT_GE(tb, 0.0);
    EXPECT_LE(tb, 0.5);
  }
  EXPECT_EQ(read_vtp(vtk / "cracks_000000.vtp")->GetNumberOfCells(), 0);
  EXPECT_EQ(read_vtp(vtk / "walls_000005.vtp")->GetNumberOfCells(), 4); // floor, 2 walls, platen
  // The contact force network (fragment method): present, with compressive normal forces.
  auto contacts = read_vtp(vtk / "contacts_000005.vtp");
  ASSERT_GT(contacts->GetNumberOfCells(), 0);
  vtkDataArray* fn = contacts->GetCellData()->GetArray("contact_normal_force");
  ASSERT_NE(fn, nullptr);
  ASSERT_NE(contacts->GetCellData()->GetArray("contact_tangential_force"), nullptr);
  double min_normal = 0.0;
  for (vtkIdType c = 0; c < contacts->GetNumberOfCells(); ++c) {
    min_normal = std::min(min_normal, fn->GetTuple1(c));
  }
  EXPECT_GE(min_normal, 0.0) << "contacts push, never pull";
}

std::vector<std::int64_t> fragment_ids_of(const std::filesystem::path& particles_vtp) {
  auto p = read_vtp(particles_vtp);
  vtkDataArray* a = p->GetCellData()->GetArray("fragment_id");
  std::vector<std::int64_t> ids;
  if (!a) return ids;
  for (vtkIdType c = 0; c < p->GetNumberOfCells(); ++c) {
    ids.push_back(static_cast<std::int64_t>(a->GetTuple1(c)));
  }
  return ids;
}

// Fragment ids are stable in time (docs/output.md, "Fragment ids"): from one frame to the next
// an id stays on particles that had it (a fragment only loses pieces, which take new ids, all
// above the ids seen before), no id disappears, and a grain that never broke keeps its id
// in every frame.
TEST_F(OedometerRun, FragmentIdsAreStableFromFrameToFrame) {
  const std::filesystem::path vtk = *dir_ / "vtk";
  const int frames = (*summary_)["vtk_frames"].get<int>();
  char name[64];
  std::vector<std::vector<std::int64_t>> ids;
  for (int k = 0; k < frames; ++k) {
    std::snprintf(name, sizeof name, "particles_%06d.vtp", k);
    ids.push_back(fragment_ids_of(vtk / name));
    ASSERT_EQ(ids.back().size(), ids.front().size());
  }
  const auto first = read_vtp(vtk / "particles_000000.vtp");
  vtkDataArray* grain = first->GetCellData()->GetArray("grain_id");
  ASSERT_NE(grain, nullptr);
  bool split_seen = false;
  for (int k = 1; k < frames; ++k) {
    std::int64_t before_max = -1;
    for (const std::int64_t f : ids[k - 1]) before_max = std::max(before_max, f);
    std::set<std::int64_t> before(ids[k - 1].begin(), ids[k - 1].end()),
        now(ids[k].begin(), ids[k].end());
    for (const std::int64_t f : before) EXPECT_TRUE(now.count(f)) << "frame " << k << " lost " << f;
    for (std::size_t p = 0; p < ids[k].size(); ++p) {
      if (ids[k][p] <= before_max) {
        EXPECT_EQ(ids[k][p], ids[k - 1][p]) << "frame " << k << ", particle " << p;
      } else {
        split_seen = true;
      }
    }
  }
  EXPECT_TRUE(split_seen) << "the tiny run breaks grains into pieces";
  // Grains in one piece at the end: the id they had at the start.
  std::map<std::int64_t, std::set<std::int64_t>> ids_of_grain;
  for (std::size_t p = 0; p < ids.back().size(); ++p) {
    ids_of_grain[static_cast<std::int64_t>(grain->GetTuple1(static_cast<vtkIdType>(p)))].insert(
        ids.back()[p]);
  }
  int whole = 0;
  for (const auto& [g, set] : ids_of_grain) {
    if (set.size() != 1) continue;
    ++whole;
    for (int k = 0; k < frames; ++k) {
      for (std::size_t p = 0; p < ids[k].size(); ++p) {
        if (grain->GetTuple1(static_cast<vtkIdType>(p)) == static_cast<double>(g)) {
          EXPECT_EQ(ids[k][p], *set.begin()) << "grain " << g << ", frame " << k;
        }
      }
    }
  }
  std::cerr << whole << " of " << ids_of_grain.size() << " grains unbroken\n";
}

// The energy bound is a fraction of the load's work whatever its sign: in the first step the
// platen set on the deposited sample rises (negative work), and a balance that did not rise
// (gain 0 up to round-off) holds, with a bound that is not below zero.
TEST(OedometerEnergyBound, ARunWhosePlatenRoseHoldsTheEnergyCheckWithAPositiveBound) {
  const auto dir = fresh_dir("energy_bound");
  const nlohmann::json s = run({"loading.duration=0.0005", "output.pictures=false"}, dir);
  const nlohmann::json& gain = s["invariants"]["checks"]["energy_gain"];
  const double work = s["load_work_J"];
  ASSERT_LT(work, 0.0) << "the case this test is about: the platen rose in the one step";
  EXPECT_GE(gain["bound"].get<double>(), 1e-3 * std::abs(work));
  EXPECT_LT(gain["value"].get<double>(), 1e-3 * std::abs(work));
  EXPECT_TRUE(gain["held"].get<bool>());
  std::filesystem::remove_all(dir);
}

TEST_F(OedometerRun, ASavedSampleReusedSkipsTheDepositAndGivesTheSameRun) {
  const auto dir = fresh_dir("reuse");
  const nlohmann::json s =
      run(with(kTiny, {"sample.load=\"" + (*dir_ / "sample.json").string() + "\""}), dir);
  EXPECT_FALSE(s["timing"].contains("deposit_s"));
  EXPECT_EQ(s["final"]["state_hash"], (*summary_)["final"]["state_hash"]);
  EXPECT_EQ(read_text(dir / "series.csv"), read_text(*dir_ / "series.csv"));
  std::filesystem::remove_all(dir);
}

// The newton contact solver runs the scene (reported in the summary, the natural-map residual
// in the series), and the exported contact problems read back as FCLib files whose solution
// satisfies their own U = W r + q.
// 0.1 s: through the collapse at 0.049 s, where newton falls back on most steps. Before the
// impulse-growth guard (NewtonContactOptions::impulse_growth_limit) a converged-looking Newton
// answer with 6.7e6 N s of self-equilibrated impulses became the next warm start and particle 0
// left the box at step 123 at 5.4 km/s; the run now goes through (the box check would stop it).
// The newton backoff (experimental.newton_backoff_steps) in the scene: through the same collapse,
// where newton fails on most steps, the backoff sends steps straight to NLGS and the summary counts
// them next to the fallbacks and the wall time of the failed attempts.
// The loading's solver settings do not reach the deposit: with the faster NLGS settings and the
// newton solver (as in oedometer_creep.toml) the deposit settles the very sample of the plain
// scene, byte for byte.
TEST_F(OedometerRun, TheLoadingsSolverSettingsLeaveTheDepositAsItIs) {
  const auto dir = fresh_dir("deposit_settings");
  run(with(kTiny, {"loading.duration=0.001", "solver.check_every=10", "solver.skip_open_rows=true",
                   "solver.contact_solver=\"newton\"", "experimental.newton_backoff_steps=64"}),
      dir);
  EXPECT_EQ(read_text(dir / "sample.json"), read_text(*dir_ / "sample.json"));
  const auto nncg = fresh_dir("deposit_nncg");
  run(with(kTiny, {"loading.duration=0.001", "experimental.acceleration=\"nncg\""}), nncg);
  EXPECT_EQ(read_text(nncg / "sample.json"), read_text(*dir_ / "sample.json"));
}

// With unbreakable glue each grain is one rigid body through the deposit, which the fragment
// world solves exactly, so the particle method deposits with it: both methods load the very same
// packing, byte for byte (before, the particle world's NLGS at the deposit's 200 sweeps left
// the glued grains deforming, and the 12-grain scene's deposit never came to rest in 5 s). A
// breakable deposit needs the method's own glue law and stays the particle world's, whose
// packing differs.
TEST_F(OedometerRun, TheParticleMethodLoadsTheSampleTheFragmentMethodDeposits) {
  const auto dir = fresh_dir("deposit_particle");
  const nlohmann::json s =
      run(with(kTiny, {"loading.duration=0.001", "solver.method=\"particle\""}), dir);
  EXPECT_EQ(s["method"], "particle");
  EXPECT_EQ(read_text(dir / "sample.json"), read_text(*dir_ / "sample.json"));
  // Compliant glue loads at theta = 0.55 (docs/solver.md, "Theta with compliant glue"); the
  // rigid deposit keeps the scene's theta, so the sample is the same again.
  const auto compliant = fresh_dir("deposit_particle_compliant");
  const nlohmann::json c = run(with(kTiny, {"loading.duration=0.001", "solver.method=\"particle\"",
                                            "solver.compliance=1e-11"}),
                               compliant);
  EXPECT_EQ(c["keys"]["supported"]["solver.theta"], 0.55);
  EXPECT_EQ(read_text(compliant / "sample.json"), read_text(*dir_ / "sample.json"));
  // theta = 1/2 with that glue is refused before the deposit and before anything is written,
  // from a fresh deposit and from a saved sample alike.
  for (const bool from_sample : {false, true}) {
    const auto refused = fresh_dir(from_sample ? "theta_half_sample" : "theta_half_deposit");
    std::vector<std::string> o = {"loading.duration=0.001", "solver.method=\"particle\"",
                                  "solver.compliance=1e-11", "solver.theta=0.5"};
    if (from_sample) o.push_back("sample.load=\"" + (*dir_ / "sample.json").string() + "\"");
    try {
      run(with(kTiny, o), refused);
      ADD_FAILURE() << "theta = 1/2 with stiff compliant glue ran";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("key 'solver.theta'"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(refused / "sample.json"));
  }
  const auto breakable = fresh_dir("deposit_particle_breakable");
  const auto fragment_breakable = fresh_dir("deposit_fragment_breakable");
  run(with(kTiny,
           {"loading.duration=0.001", "solver.method=\"particle\"", "deposit.breakable=true"}),
      breakable);
  run(with(kTiny, {"loading.duration=0.001", "deposit.breakable=true"}), fragment_breakable);
  EXPECT_NE(read_text(breakable / "sample.json"), read_text(fragment_breakable / "sample.json"));
}

// The partitioned NLGS order on one and two threads: the same run, bit for bit (the two body
// ranges share no body, so the threads never touch the same velocity), another Gauss–Seidel
// method than the fixed order, and, offered for speed, kept out of the deposit.
TEST_F(OedometerRun, ThePartitionedOrderGivesTheSameRunOnOneAndTwoThreads) {
  std::vector<nlohmann::json> runs;
  for (const char* threads : {"1", "2"}) {
    const auto dir = fresh_dir(std::string("partitioned_") + threads);
    runs.push_back(run(with(kTiny, {"loading.duration=0.05", "experimental.order=\"partitioned\"",
                                    std::string("experimental.nlgs_threads=") + threads}),
                       dir));
    EXPECT_EQ(read_text(dir / "sample.json"), read_text(*dir_ / "sample.json"));
  }
  EXPECT_EQ(runs[0]["keys"]["experimental"]["experimental.order"], "partitioned");
  EXPECT_EQ(runs[1]["keys"]["experimental"]["experimental.nlgs_threads"], 2);
  EXPECT_EQ(runs[0]["final"]["state_hash"], runs[1]["final"]["state_hash"]);
  const nlohmann::json fixed =
      run(with(kTiny, {"loading.duration=0.05"}), fresh_dir("partitioned_fixed"));
  EXPECT_NE(runs[0]["final"]["state_hash"], fixed["final"]["state_hash"]);
}

TEST_F(OedometerRun, NewtonBackoffSkipsStepsAndTheSummaryCountsThem) {
  const auto run_with = [&](const std::filesystem::path& dir, int backoff) {
    return run(with(kTiny, {"sample.load=\"" + (*dir_ / "sample.json").string() + "\"",
                            "loading.duration=0.1", "solver.contact_solver=\"newton\"",
                            "experimental.newton_backoff_steps=" + std::to_string(backoff)}),
               dir);
  };
  const nlohmann::json off = run_with(fresh_dir("backoff_off"), 0);
  const auto on_dir = fresh_dir("backoff_on");
  const nlohmann::json on = run_with(on_dir, 8);
  EXPECT_EQ(off["contact_solver"]["newton_skipped_steps"], 0);
  EXPECT_EQ(on["keys"]["experimental"]["experimental.newton_backoff_steps"], 8);
  const auto fallbacks = on["contact_solver"]["newton_fallback_steps"].get<std::int64_t>();
  const auto skipped = on["contact_solver"]["newton_skipped_steps"].get<std::int64_t>();
  ASSERT_GT(off["contact_solver"]["newton_fallback_steps"].get<std::int64_t>(), 0);
  EXPECT_GT(skipped, 0);
  EXPECT_LE(fallbacks + skipped, on["steps"].get<std::int64_t>());
  // Each failure skips at most 8 steps.
  EXPECT_LE(skipped, 8 * fallbacks);
  EXPECT_GT(on["contact_solver"]["newton_failed_attempts_s"].get<double>(), 0.0);
  EXPECT_GT(off["contact_solver"]["newton_failed_attempts_s"].get<double>(), 0.0);
  // Fallbacks and skipped steps take NLGS's answer: none of them is a least-energy selection.
  for (const nlohmann::json* j : {&off, &on}) {
    const auto& c = (*j)["contact_solver"];
    const auto unselected = c["steps_without_selection"].get<std::int64_t>();
    EXPECT_GE(unselected, c["newton_fallback_steps"].get<std::int64_t>() +
                              c["newton_skipped_steps"].get<std::int64_t>());
    EXPECT_LE(unselected, (*j)["steps"].get<std::int64_t>());
    EXPECT_LE(c["capped_steps"].get<std::int64_t>(), unselected); // Newton never stops capped
  }
  // The series counts them as they come: non-decreasing, the last row is the summary's count.
  const Series series = read_series(on_dir / "series.csv");
  const std::size_t unselected = series.column("steps_without_selection");
  for (std::size_t r = 1; r < series.rows.size(); ++r) {
    EXPECT_GE(series.rows[r][unselected], series.rows[r - 1][unselected]);
  }
  EXPECT_EQ(series.rows.back()[unselected],
            on["contact_solver"]["steps_without_selection"].get<double>());
  // The backoff's count is state: a run stopped in the collapse resumes (by replay) to the
  // uninterrupted run's bits.
  const auto dir = fresh_dir("backoff_resume");
  const auto stop = with(kTiny, {"sample.load=\"" + (*dir_ / "sample.json").string() + "\"",
                                 "loading.duration=0.1", "solver.contact_solver=\"newton\"",
                                 "experimental.newton_backoff_steps=8", "output.stop_at_step=90"});
  ASSERT_FALSE(run(stop, dir)["completed"].get<bool>());
  const nlohmann::json resumed = run(stop, dir, /*resume=*/true);
  EXPECT_TRUE(resumed["completed"].get<bool>());
  EXPECT_EQ(resumed["final"]["state_hash"], on["final"]["state_hash"]);
  EXPECT_EQ(resumed["contact_solver"]["newton_skipped_steps"], skipped);
  EXPECT_EQ(read_text(dir / "series.csv"), read_text(on_dir / "series.csv"));
}

TEST_F(OedometerRun, NewtonSolverRunsAndExportedContactProblemsReadBack) {
  const auto dir = fresh_dir("newton");
  const nlohmann::json s =
      run(with(kTiny, {"sample.load=\"" + (*dir_ / "sample.json").string() + "\"",
                       "loading.duration=0.1", "solver.contact_solver=\"newton\"",
                       "output.contact_problems_every=20", "output.contact_problems_max=3"}),
          dir);
  EXPECT_EQ(s["contact_solver"]["solver"], "newton");
  EXPECT_EQ(s["contact_problems_written"], 3);
  // Newton solved the steps itself: at most 5 % of them fell back to NLGS (whose answer, at
  // this sample's 200-sweep cap, may miss the tolerance), and at 90 % of the series rows the
  // contact residual (natural map, the measure Newton converges in) is below 1e-6.
  const auto steps = s["steps"].get<std::int64_t>();
  const auto fallback = s["contact_solver"]["newton_fallback_steps"].get<std::int64_t>();
  EXPECT_LE(20 * fallback, steps) << fallback << " of " << steps << " steps fell back";
  {
    const Series rows = read_series(dir / "series.csv");
    const std::size_t c = rows.column("contact_residual");
    std::size_t small = 0;
    for (const auto& row : rows.rows) small += row[c] < 1e-6 ? 1 : 0;
    EXPECT_GE(10 * small, 9 * rows.rows.size()) << small << " of " << rows.rows.size() << " rows";
  }
  EXPECT_TRUE(s["contact_residual"]["max"].is_number());
  EXPECT_GE(s["contact_residual"]["mean"].get<double>(), 0.0);
  for (int step : {20, 40, 60}) {
    const auto file = dir / "contact_problems" / ("step_" + std::to_string(step) + ".hdf5");
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    const output::FclibLocal p = output::read_fclib_local(file);
    ASSERT_GT(p.contacts, 0) << file;
    ASSERT_EQ(p.solution_r.size(), 2u * static_cast<std::size_t>(p.contacts));
    ASSERT_EQ(p.guess_r.size(), p.solution_r.size());
    // U = W r + q, column by column (W in compressed columns)
    std::vector<double> u = p.q;
    double scale = 0.0;
    for (std::size_t j = 0; j + 1 < p.column_start.size(); ++j) {
      for (int k = p.column_start[j]; k < p.column_start[j + 1]; ++k) {
        u[static_cast<std::size_t>(p.row_index[static_cast<std::size_t>(k)])] +=
            p.value[static_cast<std::size_t>(k)] * p.solution_r[j];
      }
    }
    for (std::size_t i = 0; i < u.size(); ++i) scale = std::max(scale, std::abs(p.solution_u[i]));
    for (std::size_t i = 0; i < u.size(); ++i) {
      EXPECT_NEAR(u[i], p.solution_u[i], 1e-9 * std::max(scale, 1e-6)) << file << " row " << i;
    }
    EXPECT_NE(p.math_info.find("natural-map residual"), std::string::npos);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "contact_problems" / "step_80.hdf5"))
      << "at most output.contact_problems_max files";
  const Series series = read_series(dir / "series.csv");
  const std::size_t c = series.column("contact_residual");
  for (const auto& row : series.rows) EXPECT_TRUE(std::isfinite(row[c]) && row[c] >= 0.0);
  // The NLGS run reports the same measure.
  EXPECT_EQ((*summary_)["contact_solver"]["solver"], "nlgs");
  EXPECT_GT((*summary_)["contact_residual"]["max"].get<double>(), 0.0);
  // With NLGS no step is a least-energy selection: every step with contacts counts.
  const Series nlgs = read_series(*dir_ / "series.csv");
  const std::size_t contacts = nlgs.column("contacts");
  const std::size_t first_contact = [&] {
    for (std::size_t r = 1; r < nlgs.rows.size(); ++r) {
      if (nlgs.rows[r][contacts] > 0) return r;
    }
    return nlgs.rows.size();
  }();
  ASSERT_LT(first_contact, nlgs.rows.size());
  EXPECT_EQ((*summary_)["contact_solver"]["steps_without_selection"].get<std::int64_t>(),
            (*summary_)["steps"].get<std::int64_t>()); // the tiny sample is in contact throughout
  EXPECT_GT((*summary_)["contact_solver"]["capped_steps"].get<std::int64_t>(), 0); // cap 200
  std::filesystem::remove_all(dir);
}

TEST_F(OedometerRun, ResumeAfterAStopEqualsTheUninterruptedRun) {
  const auto dir = fresh_dir("resume");
  const auto stop = with(kTiny, {"output.stop_at_step=437"});
  const nlohmann::json stopped = run(stop, dir);
  EXPECT_FALSE(stopped["completed"].get<bool>());
  EXPECT_EQ(stopped["steps"].get<int>(), 437);
  // Every file is valid after the stop.
  EXPECT_EQ(read_series(dir / "series.csv").rows.size(), 22u); // t = 0 and every 20 steps
  EXPECT_EQ(read_json(dir / "checkpoint.json")["steps"].get<int>(), 437);
  EXPECT_GT(read_vtp(dir / "vtk/particles_000002.vtp")->GetNumberOfCells(), 0); // steps 0, 200, 400
  EXPECT_FALSE(std::filesystem::exists(dir / "vtk/particles_000003.vtp"));

  EXPECT_TRUE(std::filesystem::exists(dir / "state.bin"));
  // The checkpoint names the build that wrote it, the one the summary names.
  const std::string build = read_json(dir / "checkpoint.json")["build"].get<std::string>();
  EXPECT_TRUE(build.starts_with("exe-fnv1a-")) << build;
  EXPECT_EQ(stopped["build"]["identity"], build);
  // The same stop resumed four times: from the saved state (the default), by replaying the
  // steps, from a checkpoint.json that names no state (one written before state.bin existed:
  // replayed without being asked), and from a state that another build wrote (continued, with a
  // warning that names both builds and the replay that would check the run); and a fifth time
  // from a state whose checkpoint names no build (written before builds were recorded).
  const auto replay_dir = fresh_dir("resume_replay"), old_dir = fresh_dir("resume_old"),
             other_dir = fresh_dir("resume_other_build"), unnamed_dir = fresh_dir("resume_unnamed");
  for (const auto& d : {replay_dir, old_dir, other_dir, unnamed_dir}) {
    std::filesystem::copy(dir, d, std::filesystem::copy_options::recursive);
  }
  // The stop's checkpoint counts the stopped run's process; the old formats had no cost.
  const nlohmann::json stop_cost = read_json(dir / "checkpoint.json")["cost"];
  EXPECT_EQ(stop_cost["processes"].get<int>(), 1) << stop_cost.dump();
  EXPECT_TRUE(stop_cost["complete"].get<bool>());
  EXPECT_GT(stop_cost["wall_s"].get<double>(), 0.0);
  EXPECT_LE(stop_cost["wall_s"].get<double>(),
            stopped["cost_all_processes"]["wall_s"].get<double>());
  nlohmann::json old_checkpoint = read_json(old_dir / "checkpoint.json");
  old_checkpoint.erase("cost");
  for (const char* key : {"state_file", "state_size", "state_checksum"}) old_checkpoint.erase(key);
  as_format_2(old_checkpoint);
  std::ofstream(old_dir / "checkpoint.json") << old_checkpoint.dump(1);
  nlohmann::json other_checkpoint = read_json(other_dir / "checkpoint.json");
  other_checkpoint["build"] = "exe-fnv1a-0123456789abcdef";
  rechecksum(other_checkpoint);
  std::ofstream(other_dir / "checkpoint.json") << other_checkpoint.dump(1);
  other_checkpoint.erase("build");
  other_checkpoint.erase("cost");
  as_format_2(other_checkpoint);
  std::ofstream(unnamed_dir / "checkpoint.json") << other_checkpoint.dump(1);
  for (const int way : {0, 1, 2, 3, 4}) {
    SCOPED_TRACE(way == 0   ? "from the state"
                 : way == 1 ? "by replay"
                 : way == 2 ? "old checkpoint"
                 : way == 3 ? "another build's state"
                            : "a state of an unnamed build");
    const auto& d = way == 0   ? dir
                    : way == 1 ? replay_dir
                    : way == 2 ? old_dir
                    : way == 3 ? other_dir
                               : unnamed_dir;
    const nlohmann::json resumed = run(stop, d, /*resume=*/true, /*replay=*/way == 1);
    EXPECT_TRUE(resumed["completed"].get<bool>());
    EXPECT_EQ(resumed["resumed_from_step"].get<int>(), 437);
    EXPECT_EQ(resumed["resumed_by"], way == 1 || way == 2 ? "replay" : "state");
    // The cost adds the stopped process's (from the checkpoint) to this one's; a checkpoint
    // without a cost record gives this process's alone, marked incomplete.
    const nlohmann::json& cost = resumed["cost_all_processes"];
    const bool recorded = way != 2 && way != 4;
    EXPECT_EQ(cost["processes"].get<int>(), recorded ? 2 : 1) << cost.dump();
    EXPECT_EQ(cost["complete"].get<bool>(), recorded) << cost.dump();
    EXPECT_GE(cost["wall_s"].get<double>(), (recorded ? stop_cost["wall_s"].get<double>() : 0.0) +
                                                resumed["wall_time_s"].get<double>())
        << cost.dump();
    EXPECT_GT(cost["cpu_s"].get<double>(), recorded ? stop_cost["cpu_s"].get<double>() : 0.0);
    EXPECT_EQ(resumed["final"]["state_hash"], (*summary_)["final"]["state_hash"]);
    EXPECT_EQ(resumed["final"]["broken_fraction"], (*summary_)["final"]["broken_fraction"]);
    EXPECT_EQ(resumed["first_fracture_time"], (*summary_)["first_fracture_time"]);
    EXPECT_EQ(resumed["contact_residual"], (*summary_)["contact_residual"]);
    EXPECT_EQ(read_text(d / "series.csv"), read_text(*dir_ / "series.csv"));
    EXPECT_EQ(read_text(d / "fractures.csv"), read_text(*dir_ / "fractures.csv"));
    EXPECT_EQ(resumed["vtk_frames"], (*summary_)["vtk_frames"]);
    // The fragment ids of every frame, those written after the resume included, are the
    // uninterrupted run's (they are derived from the interfaces' break steps, not kept).
    for (const char* frame : {"particles_000003.vtp", "particles_000005.vtp"}) {
      EXPECT_EQ(fragment_ids_of(d / "vtk" / frame), fragment_ids_of(*dir_ / "vtk" / frame))
          << frame;
    }
    EXPECT_EQ(read_text(d / "fragments.csv"), read_text(*dir_ / "fragments.csv"));
    // The uninterrupted run's own warnings (this tiny sample at 1e-4 overlaps by most of a
    // particle: the overlap warning) come back the same from the restored state; a resume by
    // another build adds its own, first.
    const auto& warnings = resumed["warnings"];
    const auto& base = (*summary_)["warnings"];
    ASSERT_EQ(base.size(), 1u) << base.dump();
    EXPECT_NE(base[0].get<std::string>().find("the deepest contact overlap of the loading is"),
              std::string::npos)
        << base.dump();
    if (way < 3) {
      EXPECT_EQ(warnings, base);
      continue;
    }
    ASSERT_EQ(warnings.size(), 2u) << warnings.dump();
    EXPECT_EQ(warnings[1], base[0]);
    const std::string w = warnings[0].get<std::string>();
    if (way == 4) {
      EXPECT_NE(w.find("names no build"), std::string::npos) << w;
      continue;
    }
    for (const std::string& part :
         {std::string("another build"), std::string("exe-fnv1a-0123456789abcdef"), build,
          std::string("from step 437"),
          "fracture run --resume " + other_dir.string() + " --replay"}) {
      EXPECT_NE(w.find(part), std::string::npos) << part << " not in: " << w;
    }
  }
  for (const auto& d : {dir, replay_dir, old_dir, other_dir, unnamed_dir}) {
    std::filesystem::remove_all(d);
  }
}

// --branch: a run started from another run's saved state. With the same settings it is the
// uninterrupted run (same series, fractures, final bits); with another contact solver it goes
// its own way from the branch step, with the source's rows before it. A source without a
// saved state, or a branch that names sample.load, is refused before anything is written.
TEST_F(OedometerRun, BranchFromASavedStateContinuesWithTheBranchsSettings) {
  const auto source = fresh_dir("branch_source");
  run(with(kTiny, {"output.stop_at_step=437"}), source);
  const auto same = fresh_dir("branch_same");
  const nlohmann::json a = testing::run_oedometer(kScene, kTiny, same, false, false, source);
  EXPECT_EQ(a["resumed_by"], "branch");
  EXPECT_EQ(a["cost_all_processes"]["processes"].get<int>(), 1); // its own, not the source's
  EXPECT_EQ(a["branched_from"]["step"].get<int>(), 437);
  EXPECT_EQ(a["final"]["state_hash"], (*summary_)["final"]["state_hash"]);
  EXPECT_EQ(read_text(same / "series.csv"), read_text(*dir_ / "series.csv"));
  EXPECT_EQ(read_text(same / "fractures.csv"), read_text(*dir_ / "fractures.csv"));
  EXPECT_EQ(read_text(same / "sample.json"), read_text(source / "sample.json"));

  // (with the backoff on: its counters enter the state hash, which the source's did not have)
  const auto other = fresh_dir("branch_newton");
  const nlohmann::json b = testing::run_oedometer(
      kScene,
      with(kTiny, {"solver.contact_solver=\"newton\"", "experimental.newton_backoff_steps=8"}),
      other, false, false, source);
  EXPECT_TRUE(b["completed"].get<bool>());
  EXPECT_NE(b["final"]["state_hash"], (*summary_)["final"]["state_hash"]);
  const Series rows = read_series(other / "series.csv"), base = read_series(*dir_ / "series.csv");
  ASSERT_EQ(rows.rows.size(), base.rows.size());
  const std::size_t t = rows.column("time");
  for (std::size_t r = 0; r < rows.rows.size() && rows.rows[r][t] <= 437 * 5e-4; ++r) {
    EXPECT_EQ(rows.rows[r], base.rows[r]) << "row " << r << " is before the branch";
  }
  // The branch's steps were solved by newton: some of them have the selected (unique) impulses
  // that no NLGS step of the source has.
  EXPECT_EQ(b["contact_solver"]["solver"], "newton");
  EXPECT_LT(b["contact_solver"]["steps_without_selection"].get<int>(),
            a["contact_solver"]["steps_without_selection"].get<int>());

  // Refused: a source whose checkpoint names no state, and sample.load with --branch.
  const auto bare = fresh_dir("branch_bare");
  std::filesystem::copy(source, bare, std::filesystem::copy_options::recursive);
  nlohmann::json c = read_json(bare / "checkpoint.json");
  c.erase("state_file");
  as_format_2(c);
  std::ofstream(bare / "checkpoint.json") << c.dump(1);
  const auto refused = fresh_dir("branch_refused");
  try {
    testing::run_oedometer(kScene, kTiny, refused, false, false, bare);
    ADD_FAILURE() << "a branch from a checkpoint without a state ran";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("names no saved state"), std::string::npos) << e.what();
  }
  try {
    testing::run_oedometer(
        kScene, with(kTiny, {"sample.load=\"" + (source / "sample.json").string() + "\""}), refused,
        false, false, source);
    ADD_FAILURE() << "a branch with sample.load ran";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sample.load"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(refused / "series.csv"));
  // A state of the older format (its first section renamed, checkpoint.json's checksum made to
  // fit): the branch names the format before its directory is prepared; a resume names it too,
  // with the replay as the way out.
  const auto old_format = fresh_dir("branch_old_format");
  std::filesystem::copy(source, old_format, std::filesystem::copy_options::recursive);
  std::string state = read_text(old_format / "state.bin");
  const std::string tag(solver::FragmentWorld::kStateTag);
  const std::size_t at = state.find(tag);
  ASSERT_NE(at, std::string::npos);
  state[at + tag.size() - 1] = '1';
  std::ofstream(old_format / "state.bin", std::ios::binary) << state;
  std::uint64_t fnv = 0xcbf29ce484222325ULL;
  for (const char ch : state) fnv = (fnv ^ static_cast<unsigned char>(ch)) * 0x100000001b3ULL;
  nlohmann::json oc = read_json(old_format / "checkpoint.json");
  oc["state_checksum"] = std::to_string(fnv);
  rechecksum(oc);
  std::ofstream(old_format / "checkpoint.json") << oc.dump(1);
  const auto old_branch = refused / "from_old_format";
  try {
    testing::run_oedometer(kScene, kTiny, old_branch, false, false, old_format);
    ADD_FAILURE() << "a branch from a state of the older format ran";
  } catch (const ConfigError& e) {
    for (const char* part : {"--branch: ", "found 'fragment world 1'", "state format"}) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << part << ": " << e.what();
    }
  }
  EXPECT_FALSE(std::filesystem::exists(old_branch / "sample.json")) << "prepared before the check";
  try {
    run(with(kTiny, {"output.stop_at_step=437"}), old_format, /*resume=*/true);
    ADD_FAILURE() << "a resume from a state of the older format ran";
  } catch (const ConfigError& e) {
    for (const char* part : {"--resume: ", "state format", "--replay"}) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << part << ": " << e.what();
    }
  }
  for (const auto& d : {source, same, other, bare, refused, old_format}) {
    std::filesystem::remove_all(d);
  }
}

// A state.bin that is not the one checkpoint.json names (a byte changed, cut short, missing) is
// refused naming the file and the way out (--replay), before anything is written; the replay
// then finishes the run to the uninterrupted run's bits.
TEST_F(OedometerRun, ResumeRefusesADamagedStateAndReplaysOnRequest) {
  const auto dir = fresh_dir("damaged_state");
  const auto stop = with(kTiny, {"output.stop_at_step=437"});
  run(stop, dir);
  const std::string state = read_text(dir / "state.bin");
  const std::string series = read_text(dir / "series.csv");
  ASSERT_GT(state.size(), 1000u);
  std::string flipped = state;
  flipped[flipped.size() / 2] ^= 0x10;
  const std::pair<std::string, std::string> damages[] = {
      {flipped, "is not the state checkpoint.json names"},
      {state.substr(0, state.size() - 8), "is not the state checkpoint.json names"},
      {"", "cannot open"}};
  for (const auto& [bytes, expected] : damages) {
    if (bytes.empty()) {
      std::filesystem::remove(dir / "state.bin");
    } else {
      std::ofstream(dir / "state.bin", std::ios::binary) << bytes;
    }
    try {
      run(stop, dir, /*resume=*/true);
      ADD_FAILURE() << "a damaged state was resumed";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(expected), std::string::npos) << what;
      EXPECT_NE(what.find("state.bin"), std::string::npos) << what;
      EXPECT_NE(what.find("--replay"), std::string::npos) << what;
    }
    EXPECT_EQ(read_text(dir / "series.csv"), series) << "a refused resume wrote the series";
  }
  const nlohmann::json resumed = run(stop, dir, /*resume=*/true, /*replay=*/true);
  EXPECT_EQ(resumed["resumed_by"], "replay");
  EXPECT_EQ(resumed["final"]["state_hash"], (*summary_)["final"]["state_hash"]);
  EXPECT_EQ(read_text(dir / "series.csv"), read_text(*dir_ / "series.csv"));
  std::filesystem::remove_all(dir);
}

// The event-driven hold on the small scene (12 grains; the deposit and NLGS rules it was measured
// with, oedometer_run.hpp) with the newton contact solver (unique forces): its first fracture
// comes in the hold, after 0.45 s at rest. Stepped and jumped runs from one sample agree on it to
// within a step and on nu and the strain at the end; the jumped run skips most steps; a run
// stopped between jumps resumes to the same bits.
TEST(OedometerEventJump, AgreesWithSteppingAndResumesToTheSameBits) {
  const auto base = fresh_dir("jump_base");
  const std::vector<std::string> common =
      with(testing::kSmallSceneMeasuredWith,
           {"loading.duration=0.7", "output.pictures=false", "solver.contact_solver=\"newton\"",
            "output.checkpoint_interval=0.25"});
  run(with(common, {"loading.duration=0.001"}), base); // deposit once
  const std::vector<std::string> from_sample =
      with(common, {"sample.load=\"" + (base / "sample.json").string() + "\""});
  const auto plain_dir = fresh_dir("jump_plain");
  const nlohmann::json plain = run(from_sample, plain_dir);
  const auto jump_dir = fresh_dir("jump_on");
  const auto jumping = with(from_sample, {"solver.event_jump=true"});
  const nlohmann::json jumped = run(jumping, jump_dir);
  const double dt = 5e-4;
  ASSERT_TRUE(plain["first_fracture_time"].is_number());
  const double t_plain = plain["first_fracture_time"], t_jump = jumped["first_fracture_time"];
  EXPECT_GT(t_plain, 0.3) << "the first fracture must come in the hold (ramp ends at 0.17 s)";
  EXPECT_NEAR(t_jump, t_plain, dt);
  EXPECT_NEAR(jumped["final"]["broken_fraction"].get<double>(),
              plain["final"]["broken_fraction"].get<double>(), 0.005);
  EXPECT_NEAR(jumped["final"]["strain"].get<double>(), plain["final"]["strain"].get<double>(),
              1e-5);
  EXPECT_GT(jumped["event_jump"]["jumps"].get<int>(), 0);
  EXPECT_GT(jumped["event_jump"]["steps_saved"].get<int>(), 700) << "of 1400 steps";
  EXPECT_EQ(plain["event_jump"]["jumps"].get<int>(), 0);
  // Stopped in the hold (between jumps), resumed: the same bits as the uninterrupted jumped run.
  const auto resume_dir = fresh_dir("jump_resume");
  const auto stop = with(jumping, {"output.stop_at_step=900"});
  const nlohmann::json stopped = run(stop, resume_dir);
  EXPECT_FALSE(stopped["completed"].get<bool>());
  const nlohmann::json resumed = run(stop, resume_dir, /*resume=*/true);
  EXPECT_TRUE(resumed["completed"].get<bool>());
  EXPECT_EQ(resumed["final"]["state_hash"], jumped["final"]["state_hash"]);
  EXPECT_EQ(read_text(resume_dir / "series.csv"), read_text(jump_dir / "series.csv"));
  EXPECT_EQ(read_text(resume_dir / "fractures.csv"), read_text(jump_dir / "fractures.csv"));
  for (const auto& d : {base, plain_dir, jump_dir, resume_dir}) std::filesystem::remove_all(d);
}

// A sample.json edited between the stop and the resume (the interfaces' damage) is caught, not
// resumed silently: by the saved state's fingerprint of the sample, and by the replay's state
// hash (which covers the interfaces' damage).
TEST_F(OedometerRun, ResumeRefusesASampleWhoseDamageWasEdited) {
  const auto dir = fresh_dir("edited");
  const auto stop = with(kTiny, {"output.stop_at_step=300"});
  run(stop, dir);
  nlohmann::json sample = read_json(dir / "sample.json");
  // Every unbroken interface gets a damage of 1e-6: invisible in the geometry and the first
  // steps' motion, not in the law (those still intact at the stop carry it in the state).
  for (auto& f : sample["interfaces"]) {
    if (!f["broken"].get<bool>()) f["damage"] = f["damage"].get<double>() + 1e-6;
  }
  std::ofstream(dir / "sample.json") << sample.dump(1);
  // Caught both ways: the saved state carries the sample's fingerprint, the replay its hash.
  for (const bool replay : {false, true}) {
    try {
      run(stop, dir, /*resume=*/true, replay);
      ADD_FAILURE() << "an edited sample was resumed" << (replay ? " by replay" : "");
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("differs from the checkpoint"), std::string::npos)
          << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

#ifdef FRACTURE_EXE
// `fracture ARGS...` without a shell (the arguments are passed as they are), output to `log`.
int fracture_cli(std::vector<std::string> args, const std::filesystem::path& log) {
  args.insert(args.begin(), FRACTURE_EXE);
  return detail::run_process(args, log).exit_code;
}

TEST(OedometerCommand, ResumeDirContinuesTheRunFromTheCommandLine) {
  const auto logs = fresh_dir("cli_logs"); // beside the run: a run directory holds one run only
  const auto dir = logs / "run";
  std::vector<std::string> args = {"run", kScene.string(), "--out", dir.string()};
  for (const std::string& o : with(kTiny, {"output.stop_at_step=300", "loading.duration=0.2"})) {
    args.insert(args.end(), {"--set", o});
  }
  const int stopped = fracture_cli(args, logs / "log1.txt");
  // output.stop_at_step stops without a signal: exit 5 with completed = false (a signal's stop
  // exits 3: tests/pipeline/test_run_command.cpp).
  EXPECT_EQ(stopped, 5) << read_text(logs / "log1.txt");
  EXPECT_FALSE(read_json(dir / "summary.json")["completed"].get<bool>());
  EXPECT_EQ(read_json(dir / "summary.json")["steps"].get<int>(), 300);
  ASSERT_EQ(fracture_cli({"run", "--resume", dir.string()}, logs / "log2.txt"), 0)
      << read_text(logs / "log2.txt");
  const nlohmann::json s = read_json(dir / "summary.json");
  EXPECT_EQ(s["steps"].get<int>(), 400);
  EXPECT_EQ(s["resumed_from_step"].get<int>(), 300);
  EXPECT_TRUE(s["completed"].get<bool>());
  // Two processes ran it: the cost counts both, the wall time this one only.
  EXPECT_EQ(s["cost_all_processes"]["processes"].get<int>(), 2) << s["cost_all_processes"].dump();
  EXPECT_GT(s["cost_all_processes"]["wall_s"].get<double>(), s["wall_time_s"].get<double>());
  std::filesystem::remove_all(logs);
}
#endif

// The pictures' child process gets the run directory as one argument, never through a shell:
// a directory whose name holds quotes, spaces, $() and a newline is a plain path (issue 11).
TEST(OedometerPictures, AnOutputPathWithQuotesSpacesDollarAndNewlinesIsAPlainPath) {
  const auto parent = fresh_dir("pictures");
  const auto dir = parent / ("x';touch " + (parent / "PWNED").string() + ";' $(touch " +
                             (parent / "PWNED2").string() + ") \"q\"\nline");
  std::filesystem::create_directories(dir);
  const nlohmann::json s = run(with(kTiny, {"loading.duration=0.02", "output.pictures=true"}), dir);
  EXPECT_FALSE(std::filesystem::exists(parent / "PWNED"));
  EXPECT_FALSE(std::filesystem::exists(parent / "PWNED2"));
  ASSERT_TRUE(s["pictures"].is_array()) << s["pictures"] << "\n"
                                        << read_text(dir / "pictures/log.txt");
  EXPECT_TRUE(std::filesystem::exists(dir / "pictures/start.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "pictures/end.png"));
  std::filesystem::remove_all(parent);
}

// --- bad input ------------------------------------------------------------------------------

std::string error_of(const std::vector<std::string>& overrides) {
  const auto dir = fresh_dir("error");
  try {
    run(overrides, dir);
  } catch (const ConfigError& e) {
    std::filesystem::remove_all(dir);
    return e.what();
  }
  std::filesystem::remove_all(dir);
  return "no error";
}

TEST(OedometerErrors, MissingShapeFileIsNamed) {
  const std::string e = error_of(with(kTiny, {"grains.files=[\"no_such_grains.wkt\"]"}));
  EXPECT_NE(e.find("grains.files"), std::string::npos) << e;
  EXPECT_NE(e.find("no_such_grains.wkt"), std::string::npos) << e;
}

TEST(OedometerErrors, OverlappingShapesAsGivenAreRefused) {
  const auto dir = fresh_dir("overlap");
  std::ofstream(dir / "two.wkt")
      << "POLYGON ((0.01 0.01, 0.05 0.01, 0.05 0.05, 0.01 0.05, 0.01 0.01))\n"
         "POLYGON ((0.03 0.03, 0.07 0.03, 0.07 0.07, 0.03 0.07, 0.03 0.03))\n";
  const std::string e =
      error_of(with(kTiny, {"grains.files=[\"" + (dir / "two.wkt").string() + "\"]",
                            "grains.count=2", "box.placement=\"as_given\""}));
  EXPECT_NE(e.find("overlap"), std::string::npos) << e;
  EXPECT_NE(e.find("box.placement"), std::string::npos) << e;
  std::filesystem::remove_all(dir);
}

TEST(OedometerErrors, BoxNarrowerThanAGrainIsRefused) {
  const std::string e = error_of(with(kTiny, {"box.width=0.03"}));
  EXPECT_NE(e.find("box.width"), std::string::npos) << e;
}

TEST(OedometerErrors, NegativeHoldStressIsRefused) {
  const std::string e = error_of(with(kTiny, {"loading.hold_stress=-1e5"}));
  EXPECT_NE(e.find("loading.hold_stress"), std::string::npos) << e;
  EXPECT_NE(e.find("expected > 0"), std::string::npos) << e;
}

TEST(OedometerErrors, UnknownKeyIsRefused) {
  const std::string e = error_of(with(kTiny, {"loading.hold_strss=1e5"}));
  EXPECT_NE(e.find("loading.hold_strss"), std::string::npos) << e;
}

// The keys of the contact solver, the event jump and the contact-problem export refuse bad
// values naming the key: an unknown solver, NaN, negative, zero and huge values.
TEST(OedometerErrors, ContactSolverEventJumpAndExportKeysRefuseBadValues) {
  for (const auto& [override, key] : std::vector<std::pair<std::string, std::string>>{
           {"solver.contact_solver=\"cg\"", "solver.contact_solver"},
           {"experimental.newton_tolerance=nan", "experimental.newton_tolerance"},
           {"experimental.newton_tolerance=0", "experimental.newton_tolerance"},
           {"experimental.newton_impulse_growth_limit=1",
            "experimental.newton_impulse_growth_limit"},
           {"experimental.newton_impulse_growth_limit=nan",
            "experimental.newton_impulse_growth_limit"},
           {"experimental.newton_impulse_growth_limit=inf",
            "experimental.newton_impulse_growth_limit"},
           {"experimental.newton_impulse_growth_limit=\"big\"",
            "experimental.newton_impulse_growth_limit"},
           {"experimental.newton_selection_slack=0.5", "experimental.newton_selection_slack"},
           {"experimental.newton_selection_slack=nan", "experimental.newton_selection_slack"},
           {"experimental.newton_selection_slack=1e300", "experimental.newton_selection_slack"},
           {"experimental.newton_diverge_iterations=-1", "experimental.newton_diverge_iterations"},
           {"experimental.newton_diverge_iterations=2.5", "experimental.newton_diverge_iterations"},
           {"experimental.newton_diverge_iterations=1e300",
            "experimental.newton_diverge_iterations"},
           {"experimental.newton_max_iterations=0", "experimental.newton_max_iterations"},
           {"experimental.newton_stall_iterations=0", "experimental.newton_stall_iterations"},
           {"experimental.newton_stall_iterations=1.5", "experimental.newton_stall_iterations"},
           {"experimental.newton_backoff_steps=-1", "experimental.newton_backoff_steps"},
           {"experimental.newton_backoff_steps=0.5", "experimental.newton_backoff_steps"},
           {"experimental.newton_backoff_steps=10000000", "experimental.newton_backoff_steps"},
           {"experimental.newton_backoff_steps=nan", "experimental.newton_backoff_steps"},
           {"experimental.newton_selection_threshold_factor=-1",
            "experimental.newton_selection_threshold_factor"},
           {"experimental.newton_selection_threshold_factor=nan",
            "experimental.newton_selection_threshold_factor"},
           {"experimental.newton_selection_threshold_factor=1e300",
            "experimental.newton_selection_threshold_factor"},
           {"experimental.newton_selection_threshold_factor=\"high\"",
            "experimental.newton_selection_threshold_factor"},
           {"experimental.acceleration=\"cg\"", "experimental.acceleration"},
           {"solver.skip_open_rows=2", "solver.skip_open_rows"},
           {"experimental.relaxation=3", "experimental.relaxation"},
           {"experimental.norm=\"l2\"", "experimental.norm"},
           {"deposit.contact_problems_every=-1", "deposit.contact_problems_every"},
           {"deposit.overlap_correction=1.5", "deposit.overlap_correction"},
           {"deposit.overlap_correction=-0.1", "deposit.overlap_correction"},
           {"deposit.overlap_correction=nan", "deposit.overlap_correction"},
           {"deposit.overlap_correction=\"on\"", "deposit.overlap_correction"},
           {"experimental.overlap_projection=1.5", "experimental.overlap_projection"},
           {"experimental.substeps_after_capped=0", "experimental.substeps_after_capped"},
           {"experimental.substeps_after_capped=17", "experimental.substeps_after_capped"},
           {"experimental.substeps_after_capped=1.5", "experimental.substeps_after_capped"},
           {"experimental.redetections=-1", "experimental.redetections"},
           {"experimental.redetections=9", "experimental.redetections"},
           {"experimental.redetections=1.5", "experimental.redetections"},
           {"experimental.redetections=true", "experimental.redetections"},
           {"experimental.overlap_projection=-0.1", "experimental.overlap_projection"},
           {"experimental.overlap_projection=\"on\"", "experimental.overlap_projection"},
           {"deposit.contact_problems_every=1e300", "deposit.contact_problems_every"},
           {"solver.event_jump=3", "solver.event_jump"},
           {"experimental.quiet_speed=-1e-5", "experimental.quiet_speed"},
           {"experimental.quiet_window=inf", "experimental.quiet_window"},
           {"experimental.quiet_force_tolerance=0", "experimental.quiet_force_tolerance"},
           {"experimental.quiet_max_slip=0", "experimental.quiet_max_slip"},
           {"experimental.quiet_max_slip=nan", "experimental.quiet_max_slip"},
           {"output.contact_problems_every=-1", "output.contact_problems_every"},
           {"output.contact_problems_every=1e300", "output.contact_problems_every"},
           {"output.contact_problems_max=0", "output.contact_problems_max"}}) {
    const std::string e = error_of(with(kTiny, {override}));
    EXPECT_NE(e.find(key), std::string::npos) << override << ": " << e;
  }
}

// The deposit's overlap correction hands the loading an overlap-free sample: the same seeds
// deposited without it start the loading with the deposit's overlaps, which the velocity-level
// law keeps (the small scene's 12 grains, one loading step each).
TEST(OedometerDeposit, ItsOverlapCorrectionHandsTheLoadingAnOverlapFreeSample) {
  const auto deposit = [](double beta) {
    const std::filesystem::path dir = fresh_dir("deposit_beta_" + std::to_string(beta));
    const nlohmann::json s = testing::run_oedometer(
        kScene,
        {"loading.duration=5e-4", "output.pictures=false", "output.frame_interval=0",
         "deposit.overlap_correction=" + std::to_string(beta)},
        dir);
    std::filesystem::remove_all(dir);
    return s["invariants"]["checks"]["overlap"];
  };
  const nlohmann::json without = deposit(0.0), with_correction = deposit(1.0);
  EXPECT_LT(with_correction["value"].get<double>(), 0.25 * without["value"].get<double>());
  EXPECT_TRUE(with_correction["held"].get<bool>()) << with_correction.dump();
}

// The loading's overlap projection removes what the velocity-level law keeps: the same
// uncorrected deposit loaded for ten steps keeps its overlaps without it and is down to the
// slop with it, every later row of series.csv; the summary says how deep it found them.
TEST(OedometerLoading, ItsOverlapProjectionRemovesTheOverlapsTheVelocityLawKeeps) {
  const auto load = [](double fraction) {
    const std::filesystem::path dir = fresh_dir("projection_" + std::to_string(fraction));
    const nlohmann::json s = testing::run_oedometer(
        kScene,
        {"loading.duration=5e-3", "output.interval=1e-3", "output.pictures=false",
         "output.frame_interval=0", "deposit.overlap_correction=0.0",
         "experimental.overlap_projection=" + std::to_string(fraction)},
        dir);
    const Series series = read_series(dir / "series.csv");
    std::filesystem::remove_all(dir);
    return std::make_pair(s, series.rows.back()[series.column("max_overlap")]);
  };
  const auto [plain, plain_last] = load(0.0);
  const auto [projected, projected_last] = load(1.0);
  EXPECT_GT(plain_last, 2e-5) << "the uncorrected deposit's overlaps stay";
  EXPECT_LT(projected_last, 2e-5) << "the projection brought them down to the slop (1e-5 m)";
  const nlohmann::json& p = projected["overlap_projection"];
  EXPECT_EQ(p["fraction"].get<double>(), 1.0);
  EXPECT_GE(p["projected_steps"].get<int>(), 1);
  EXPECT_EQ(p["capped_steps"].get<int>(), 0);
  EXPECT_GT(p["deepest_unprojected_m"].get<double>(), plain_last * 0.5);
  EXPECT_EQ(plain["overlap_projection"]["projected_steps"].get<int>(), 0);
}

// Sub-stepping after a capped step (experimental.substeps_after_capped): with a sweep cap the
// tiny sample's solves often reach, the steps after a capped one are done as two substeps (one
// per capped step but the last at most), and the substeps cap as well; the clock still ends at
// the duration, and a run
// stopped and resumed from its state ends with the uninterrupted run's state hash (the loading
// saves whether the last step capped).
TEST(OedometerLoading, SubstepsAfterACappedStepResumeToTheSameState) {
  const auto over = with(kTiny, {"solver.max_iterations=30", "solver.check_every=1",
                                 "experimental.substeps_after_capped=2"});
  const auto whole_dir = fresh_dir("substeps_whole"), split_dir = fresh_dir("substeps_split");
  const nlohmann::json whole = run(over, whole_dir);
  const std::int64_t capped = whole["contact_solver"]["capped_steps"].get<std::int64_t>();
  const std::int64_t substepped =
      whole["substeps_after_capped"]["substepped_steps"].get<std::int64_t>();
  EXPECT_GT(capped, 10) << "the cap must be reached for the test to mean anything";
  EXPECT_LE(substepped, capped);
  // Where it breaks down: half the step does not bring these solves under their cap either, so
  // once one step caps nearly every later one is sub-stepped (687 of the 688 capped steps here),
  // at twice the cost, as in the ensembles' cascades (docs/ensembles.md).
  EXPECT_GT(substepped, 0.9 * static_cast<double>(capped));
  EXPECT_NEAR(whole["final"]["time"].get<double>(), 0.5, 1e-9);
  run(with(over, {"output.stop_at_step=437"}), split_dir);
  const nlohmann::json resumed = run(over, split_dir, /*resume=*/true);
  EXPECT_EQ(resumed["final"]["state_hash"], whole["final"]["state_hash"]);
  EXPECT_EQ(resumed["substeps_after_capped"]["substepped_steps"].get<std::int64_t>(), substepped);
  std::filesystem::remove_all(whole_dir);
  std::filesystem::remove_all(split_dir);
}

TEST(OedometerErrors, NncgWithRelaxationOrRowSkippingIsRefusedNamingTheKey) {
  EXPECT_NE(
      error_of(with(kTiny, {"experimental.acceleration=\"nncg\"", "experimental.relaxation=1.2"}))
          .find("experimental.acceleration"),
      std::string::npos);
  EXPECT_NE(
      error_of(with(kTiny, {"experimental.acceleration=\"nncg\"", "solver.skip_open_rows=true"}))
          .find("solver.skip_open_rows"),
      std::string::npos);
}

// The partitioned order runs on threads; the other orders do not, and it takes neither row
// skipping nor NNCG (solver::validate refuses them): each refused naming the key to change.
TEST(OedometerErrors, PartitionedOrderCombinationsAreRefusedNamingTheKey) {
  EXPECT_NE(
      error_of(with(kTiny, {"experimental.nlgs_threads=2"})).find("experimental.nlgs_threads"),
      std::string::npos);
  for (const char* threads : {"0", "257", "1e300", "1.5", "nan", "\"two\""}) {
    EXPECT_NE(error_of(with(kTiny, {"experimental.order=\"partitioned\"",
                                    std::string("experimental.nlgs_threads=") + threads}))
                  .find("experimental.nlgs_threads"),
              std::string::npos)
        << threads;
  }
  EXPECT_NE(error_of(with(kTiny, {"experimental.order=\"diagonal\""})).find("experimental.order"),
            std::string::npos);
  EXPECT_NE(
      error_of(with(kTiny, {"experimental.order=\"partitioned\"", "solver.skip_open_rows=true"}))
          .find("solver.skip_open_rows"),
      std::string::npos);
  EXPECT_NE(error_of(with(kTiny, {"experimental.order=\"partitioned\"",
                                  "experimental.acceleration=\"nncg\""}))
                .find("experimental.acceleration"),
            std::string::npos);
}

TEST(OedometerErrors, BothSigma0AndSigmaFAreRefused) {
  const std::string e = error_of(with(kTiny, {"material.sigma_f=1e6"}));
  EXPECT_NE(e.find("sigma_f"), std::string::npos) << e;
}

TEST(OedometerErrors, ResumeWithoutCheckpointIsRefused) {
  const auto dir = fresh_dir("nockpt");
  RunContext context;
  context.out_dir = dir;
  context.resume = true;
  EXPECT_THROW(run_oedometer_scene(SceneConfig::load(kScene, kTiny), context), ConfigError);
  std::filesystem::remove_all(dir);
}

TEST(OedometerErrors, GrainCountZeroIsRefusedNotTakenAsAll) {
  const std::string e = error_of(with(kTiny, {"grains.count=0"}));
  EXPECT_NE(e.find("grains.count"), std::string::npos) << e;
  EXPECT_NE(e.find("found 0"), std::string::npos) << e;
}

TEST(OedometerErrors, AnOutputIntervalOf1e300IsRefusedNotTakenAsEveryStep) {
  for (const std::string key :
       {"output.interval", "output.frame_interval", "output.checkpoint_interval"}) {
    const std::string e = error_of(with(kTiny, {key + "=1e300"}));
    EXPECT_NE(e.find("key '" + key + "'"), std::string::npos) << e;
    EXPECT_NE(e.find("more than 1e8 steps of solver.dt"), std::string::npos) << e;
  }
}

TEST(OedometerErrors, ADtLongerThanTheDurationIsRefused) {
  const std::string e = error_of(with(kTiny, {"solver.dt=0.6"}));
  EXPECT_NE(e.find("'solver.dt'"), std::string::npos) << e;
  EXPECT_NE(e.find("longer than loading.duration"), std::string::npos) << e;
}

// --resume checks the checkpoint's step count against the scene before replaying anything.
std::string resume_error_with_checkpoint_steps(const std::string& name, long long steps) {
  const auto dir = fresh_dir(name);
  std::ofstream(dir / "checkpoint.json")
      << "{\"steps\": " << steps << ", \"state_hash\": \"1\", \"frame_times\": []}\n";
  RunContext context;
  context.out_dir = dir;
  context.resume = true;
  std::string message = "no error";
  try {
    run_oedometer_scene(SceneConfig::load(kScene, kTiny), context);
  } catch (const ConfigError& e) {
    message = e.what();
  }
  message += "\n(dir " + dir.string() + ")";
  std::filesystem::remove_all(dir);
  return message;
}

TEST(OedometerErrors, ResumeRefusesACheckpointWithNegativeSteps) {
  const std::string e = resume_error_with_checkpoint_steps("negative", -5);
  EXPECT_NE(e.find("checkpoint.json: steps = -5 is negative"), std::string::npos) << e;
}

TEST(OedometerErrors, ResumeRefusesACheckpointBeyondTheScenesLastStep) {
  const std::string e = resume_error_with_checkpoint_steps("beyond", 1001); // 0.5 s / 5e-4 s = 1000
  EXPECT_NE(e.find("checkpoint.json: steps = 1001 is beyond the scene's last step (1000"),
            std::string::npos)
      << e;
}

TEST(OedometerGlob, MatchesWildcardsInTheFileName) {
  const auto dir = fresh_dir("glob");
  for (const char* name : {"a1.wkt", "a2.wkt", "b1.wkt", "a1.txt"})
    std::ofstream(dir / name) << "x";
  const auto files = glob_files(dir / "a?.wkt");
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].filename(), "a1.wkt");
  EXPECT_EQ(glob_files(dir / "*1*").size(), 3u);
  EXPECT_TRUE(glob_files(dir / "c*").empty());
  std::filesystem::remove_all(dir);
}

} // namespace
} // namespace fracture::pipeline
