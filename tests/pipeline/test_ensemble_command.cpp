// `fracture ensemble` end to end (the fracture executable run as a child, as a user runs it):
// members with their own seeds or one sample with a perturbed rate, the same command resuming
// and skipping, other settings refused and --force, a stop and a resume to the same bits, the
// invariants' exit status, and the refusals.
#include "child_process.hpp"
#include "ensemble_member.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

namespace fracture::pipeline {
namespace {

using detail::ProcessResult;
using detail::run_process;
namespace fs = std::filesystem;

const std::string kScene =
    std::string(FRACTURE_SOURCE_DIR) + "/pipeline/scenes/oedometer_small.toml";

// Three coarse grains for a fraction of a second: a member in well under a second.
const std::vector<std::string> kTiny = {
    "grains.count=3",        "box.width=0.13",          "grains.particle_size=0.012",
    "material.sigma0=0.2e6", "material.eta=0.2",        "loading.hold_stress=150e3",
    "loading.duration=0.05", "solver.hinges=\"joint\"", "output.frame_interval=0",
    "output.pictures=false", "solver.tolerance=1e-4",   "solver.max_iterations=200"};

std::vector<std::string> ensemble_args(const fs::path& out, int n, std::vector<std::string> extra,
                                       const std::vector<std::string>& sets = kTiny) {
  std::vector<std::string> a = {FRACTURE_EXE,      "ensemble", kScene,      "--realisations",
                                std::to_string(n), "--out",    out.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  for (const std::string& s : sets) a.insert(a.end(), {"--set", s});
  return a;
}

nlohmann::json json_of(const fs::path& file) {
  return nlohmann::json::parse(test_support::slurp(file));
}

// 0: every member inside the invariants; 4: completed, one outside (the small samples' overlap
// bound is not held at every setting): both mean "every member completed".
bool completed(const ProcessResult& r) {
  return r.started && r.signal == 0 && (r.exit_code == 0 || r.exit_code == 4);
}

TEST(EnsembleCommand, SampleMembersGetTheirOwnSeedsAndTheSameCommandSkipsThem) {
  const fs::path dir = test_support::fresh_dir("ensemble_sample");
  const fs::path out = dir / "e";
  const auto args = ensemble_args(out, 3, {"--jobs", "2", "--first-seed", "5"});
  const ProcessResult r = run_process(args, dir / "log1.txt");
  ASSERT_TRUE(completed(r)) << r.describe() << test_support::slurp(dir / "log1.txt");
  const nlohmann::json e = json_of(out / "ensemble.json");
  EXPECT_EQ(e["vary"], "sample");
  EXPECT_EQ(e["completed"], 3);
  ASSERT_EQ(e["members"].size(), 3u);
  std::vector<std::string> samples;
  for (int k = 0; k < 3; ++k) {
    const nlohmann::json& m = e["members"][k];
    EXPECT_EQ(m["state"], "completed");
    EXPECT_EQ(m["seed"], 5 + k);
    EXPECT_GT(m["cpu_s"].get<double>(), 0.0);
    const nlohmann::json s = json_of(out / m["dir"].get<std::string>() / "summary.json");
    EXPECT_EQ(s["keys"]["supported"]["grains.mesh_seed"], 5 + k);
    EXPECT_EQ(m["invariants_held"], s["invariants"]["held"]);
    samples.push_back(test_support::slurp(out / m["dir"].get<std::string>() / "sample.json"));
  }
  EXPECT_NE(samples[0], samples[1]); // their own meshes and placements
  EXPECT_NE(samples[1], samples[2]);
  // Again: nothing to do, nothing rewritten.
  const std::string before = test_support::slurp(out / "member_001" / "summary.json");
  const auto mtime = fs::last_write_time(out / "member_001" / "summary.json");
  const ProcessResult again = run_process(args, dir / "log2.txt");
  EXPECT_EQ(again.exit_code, r.exit_code);
  const std::string log2 = test_support::slurp(dir / "log2.txt");
  EXPECT_EQ(log2.find("started"), std::string::npos) << log2;
  EXPECT_EQ(fs::last_write_time(out / "member_001" / "summary.json"), mtime);
  EXPECT_EQ(test_support::slurp(out / "member_001" / "summary.json"), before);
  fs::remove_all(dir);
}

TEST(EnsembleCommand, PerturbationMembersShareOneSampleAndDifferOnlyInTheRate) {
  const fs::path dir = test_support::fresh_dir("ensemble_perturbation");
  const fs::path out = dir / "e";
  const ProcessResult r =
      run_process(ensemble_args(out, 3, {"--vary", "perturbation"}), dir / "log.txt");
  ASSERT_TRUE(completed(r)) << r.describe() << test_support::slurp(dir / "log.txt");
  ASSERT_TRUE(fs::exists(out / "sample" / "sample.json"));
  const std::string sample = test_support::slurp(out / "sample" / "sample.json");
  const double rate = json_of(out / "member_000" / "summary.json")["loading"]["stress_rate"];
  for (int k = 0; k < 3; ++k) {
    const fs::path m = out / ("member_00" + std::to_string(k));
    EXPECT_EQ(test_support::slurp(m / "sample.json"), sample) << k;
    const nlohmann::json s = json_of(m / "summary.json");
    EXPECT_NEAR(s["loading"]["stress_rate"].get<double>(), rate * (1.0 + 1e-9 * k), 1e-6) << k;
    if (k > 0) {
      EXPECT_NE(s["loading"]["stress_rate"].get<double>(), rate) << k;
    }
  }
  EXPECT_EQ(json_of(out / "ensemble.json")["members"][2]["perturbation"].get<double>(), 2e-9);
  fs::remove_all(dir);
}

TEST(EnsembleCommand, OtherSettingsIntoTheSameDirectoryAreRefusedAndForceClearsThem) {
  const fs::path dir = test_support::fresh_dir("ensemble_settings");
  const fs::path out = dir / "e";
  ASSERT_TRUE(completed(run_process(ensemble_args(out, 2, {}), dir / "log1.txt")));
  std::vector<std::string> other = kTiny;
  other.push_back("loading.stress_rate=1e6");
  const ProcessResult refused = run_process(ensemble_args(out, 2, {}, other), dir / "log2.txt");
  EXPECT_EQ(refused.exit_code, 1);
  const std::string log = test_support::slurp(dir / "log2.txt");
  EXPECT_NE(log.find("holds an ensemble of other settings (overrides differ)"), std::string::npos)
      << log;
  EXPECT_EQ(json_of(out / "member_000" / "summary.json")["loading"]["stress_rate"], 2.3e6);
  const ProcessResult forced =
      run_process(ensemble_args(out, 2, {"--force"}, other), dir / "log3.txt");
  ASSERT_TRUE(completed(forced)) << test_support::slurp(dir / "log3.txt");
  EXPECT_EQ(json_of(out / "member_000" / "summary.json")["loading"]["stress_rate"], 1e6);
  // A directory that holds something no ensemble wrote is refused, and kept.
  const fs::path foreign = dir / "foreign";
  fs::create_directories(foreign);
  { std::ofstream(foreign / "notes.txt") << "mine\n"; }
  EXPECT_EQ(run_process(ensemble_args(foreign, 2, {"--force"}), dir / "log4.txt").exit_code, 1);
  EXPECT_NE(test_support::slurp(dir / "log4.txt").find("notes.txt"), std::string::npos);
  EXPECT_EQ(test_support::slurp(foreign / "notes.txt"), "mine\n");
  fs::remove_all(dir);
}

// The record holds the digest of the scene's settings, not of its bytes: a comment added to
// the scene file leaves the ensemble as it was (nothing rerun), a changed value is refused.
TEST(EnsembleCommand, ACommentInTheSceneKeepsTheEnsembleAChangedValueDoesNot) {
  const fs::path dir = test_support::fresh_dir("ensemble_digest");
  const fs::path scene = dir / "scene.toml";
  const std::string text = test_support::slurp(kScene);
  { std::ofstream(scene) << text; }
  std::vector<std::string> sets = kTiny;
  sets.push_back("grains.files=[\"" + std::string(FRACTURE_SOURCE_DIR) +
                 "/shapes/paper_75_grains.wkt\"]");
  const auto args = [&] {
    std::vector<std::string> a = {FRACTURE_EXE, "ensemble", scene.string(),      "--realisations",
                                  "1",          "--out",    (dir / "e").string()};
    for (const std::string& s : sets) a.insert(a.end(), {"--set", s});
    return a;
  };
  ASSERT_TRUE(completed(run_process(args(), dir / "log1.txt")))
      << test_support::slurp(dir / "log1.txt");
  { std::ofstream(scene) << "# a comment a user added\n" << text; }
  const ProcessResult again = run_process(args(), dir / "log2.txt");
  EXPECT_TRUE(completed(again)) << test_support::slurp(dir / "log2.txt");
  EXPECT_EQ(test_support::slurp(dir / "log2.txt").find("started"), std::string::npos);
  std::string changed = text;
  changed.replace(changed.find("friction = 1.0"), 14, "friction = 0.9");
  { std::ofstream(scene) << changed; }
  const ProcessResult refused = run_process(args(), dir / "log3.txt");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(test_support::slurp(dir / "log3.txt").find("scene_digest differ"), std::string::npos)
      << test_support::slurp(dir / "log3.txt");
  fs::remove_all(dir);
}

// SIGTERM to the ensemble: the members stop at a checkpoint (exit 3), the same command then
// resumes them, and every member ends with the state hash of an ensemble never interrupted.
TEST(EnsembleCommand, AStoppedEnsembleResumesToTheSameBitsAsAnUninterruptedOne) {
  const fs::path dir = test_support::fresh_dir("ensemble_stop");
  const std::vector<std::string> sets = {"loading.duration=0.3", "output.pictures=false",
                                         "output.frame_interval=0",
                                         "output.checkpoint_interval=0.02"};
  const auto whole = ensemble_args(dir / "whole", 2, {"--jobs", "2"}, sets);
  ASSERT_TRUE(completed(run_process(whole, dir / "whole.txt")))
      << test_support::slurp(dir / "whole.txt");

  const auto args = ensemble_args(dir / "stopped", 2, {"--jobs", "2"}, sets);
  const detail::StartedProcess p = detail::start_process(args, dir / "stopped.txt");
  ASSERT_GT(p.pid, 0) << p.error;
  // Stop once a member has written a checkpoint of its loading.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(dir / "stopped" / "member_000" / "checkpoint.json") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // The signal of a job-wide stop (scancel, or a terminal's Ctrl-C to every process of the
  // job): the ensemble and each running member (its pid from its run.lock) get one SIGTERM.
  ::kill(p.pid, SIGTERM);
  for (const char* m : {"member_000", "member_001"}) {
    std::ifstream lock(dir / "stopped" / m / "run.lock");
    long pid = 0;
    if (lock >> pid && pid > 1) ::kill(static_cast<pid_t>(pid), SIGTERM);
  }
  std::optional<detail::FinishedProcess> done;
  while (!(done = detail::poll_process(p.pid))) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string log = test_support::slurp(dir / "stopped.txt");
  const nlohmann::json after_stop = json_of(dir / "stopped" / "ensemble.json");
  ASSERT_LT(after_stop["completed"].get<int>(), 2) << "the stop reached no member\n" << log;
  EXPECT_EQ(done->result.exit_code, 3) << log;
  EXPECT_NE(log.find("run the same command again"), std::string::npos) << log;
  ASSERT_TRUE(completed(run_process(args, dir / "resumed.txt")))
      << test_support::slurp(dir / "resumed.txt");
  for (const char* m : {"member_000", "member_001"}) {
    const nlohmann::json a = json_of(dir / "whole" / m / "summary.json");
    const nlohmann::json b = json_of(dir / "stopped" / m / "summary.json");
    EXPECT_EQ(a["final"]["state_hash"], b["final"]["state_hash"]) << m;
    EXPECT_TRUE(b["completed"].get<bool>()) << m;
  }
  fs::remove_all(dir);
}

// An NLGS stopped after 2 sweeps leaves deep overlaps: every member completes, the ensemble
// says which member broke which invariant, and exits 4.
// A member that stops at its output.stop_at_step has not completed: the ensemble exits 5 (a
// scheduled stop, as `fracture run` does), says how many stopped and how to go on, and records
// them as stopped; the same command resumes them and exits 0 (or 4).
TEST(EnsembleCommand, MembersStoppedAtTheirScheduledStepGiveExitStatusFive) {
  const fs::path dir = test_support::fresh_dir("ensemble_scheduled_stop");
  std::vector<std::string> sets = kTiny;
  sets.push_back("output.stop_at_step=20");
  const auto args = ensemble_args(dir / "e", 2, {"--jobs", "2"}, sets);
  const ProcessResult r = run_process(args, dir / "log.txt");
  const std::string log = test_support::slurp(dir / "log.txt");
  EXPECT_EQ(r.exit_code, 5) << log;
  EXPECT_NE(log.find("2 of 2 members stopped before their end and keep their checkpoints"),
            std::string::npos)
      << log;
  const nlohmann::json e = json_of(dir / "e" / "ensemble.json");
  EXPECT_EQ(e["completed"], 0);
  for (const nlohmann::json& m : e["members"]) EXPECT_EQ(m["state"], "stopped") << m;
  ASSERT_TRUE(completed(run_process(args, dir / "resumed.txt")))
      << test_support::slurp(dir / "resumed.txt");
  EXPECT_EQ(json_of(dir / "e" / "ensemble.json")["completed"], 2);
  fs::remove_all(dir);
}

TEST(EnsembleCommand, MembersOutsideTheInvariantsGiveExitStatusFourAndAreNamed) {
  const fs::path dir = test_support::fresh_dir("ensemble_invariants");
  std::vector<std::string> sets = kTiny;
  sets.insert(sets.end(), {"solver.max_iterations=2", "loading.duration=0.2"});
  const ProcessResult r = run_process(ensemble_args(dir / "e", 2, {}, sets), dir / "log.txt");
  const std::string log = test_support::slurp(dir / "log.txt");
  EXPECT_EQ(r.exit_code, 4) << log;
  EXPECT_NE(log.find("invariants broken: "), std::string::npos) << log;
  const nlohmann::json e = json_of(dir / "e" / "ensemble.json");
  EXPECT_EQ(e["completed"], 2);
  int broken_members = 0;
  for (const nlohmann::json& m : e["members"]) {
    const nlohmann::json s = json_of(dir / "e" / m["dir"].get<std::string>() / "summary.json");
    EXPECT_EQ(m["invariants_held"], s["invariants"]["held"]);
    if (m["invariants_held"] == true) continue;
    ++broken_members;
    for (const auto& name : m["invariants_broken"]) {
      EXPECT_FALSE(s["invariants"]["checks"][name.get<std::string>()]["held"].get<bool>());
    }
    EXPECT_FALSE(m["invariants_broken"].empty());
  }
  EXPECT_GE(broken_members, 1);
  fs::remove_all(dir);
}

TEST(EnsembleCommand, RefusesBadOptionsNamingThem) {
  const fs::path dir = test_support::fresh_dir("ensemble_refusals");
  const auto expect_refused = [&](std::vector<std::string> args, int status,
                                  const std::string& part) {
    const ProcessResult r = run_process(args, dir / "log.txt");
    const std::string log = test_support::slurp(dir / "log.txt");
    EXPECT_EQ(r.exit_code, status) << log;
    EXPECT_NE(log.find(part), std::string::npos) << part << " not in: " << log;
  };
  expect_refused(ensemble_args(dir / "a", 0, {}), 1, "--realisations: expected a count");
  expect_refused(ensemble_args(dir / "a", 2, {"--vary", "seeds"}), 1,
                 "--vary: expected 'sample' or 'perturbation', got 'seeds'");
  expect_refused(ensemble_args(dir / "a", 2, {"--member", "2"}), 1,
                 "--member 2: the ensemble has members 0..1");
  std::vector<std::string> seeded = kTiny;
  seeded.push_back("grains.mesh_seed=3");
  expect_refused(ensemble_args(dir / "a", 2, {}, seeded), 1,
                 "--vary sample sets grains.mesh_seed for each member");
  std::vector<std::string> misspelt = kTiny;
  misspelt.push_back("loading.stres_rate=1");
  expect_refused(ensemble_args(dir / "a", 2, {}, misspelt), 1, "stres_rate");
  expect_refused({FRACTURE_EXE, "ensemble",
                  std::string(FRACTURE_SOURCE_DIR) + "/pipeline/scenes/polygon_pile.toml",
                  "--realisations", "2", "--out", (dir / "a").string()},
                 1, "fracture ensemble runs oedometer scenes");
  expect_refused({FRACTURE_EXE, "ensemble", kScene, "--out", (dir / "a").string()}, 2,
                 "--realisations is required");
  EXPECT_FALSE(fs::exists(dir / "a")) << "a refused ensemble writes nothing";
  fs::remove_all(dir);
}

// The scene digest that ensemble.json records keeps its start value (1469598103934665603, not
// FNV-1a's basis): the records of running ensembles are compared against it on resume.
TEST(EnsembleCommand, TheSceneDigestKeepsTheValuesEnsemblesRecorded) {
  EXPECT_EQ(detail::fnv1a_hex(""), "14650fb0739d0383");
  EXPECT_EQ(detail::fnv1a_hex("a"), "44bd8ad473cd9906");
}

} // namespace
} // namespace fracture::pipeline
