// Scene kinds. Each kind reads its keys from a SceneConfig, runs, and writes its results into
// the run directory (at least summary.json and series.csv, both atomically). The table in
// run_command.cpp maps the scene's `kind` key to one of these functions.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "fracture/pipeline/scene_config.hpp"

namespace fracture::pipeline {

/// User + system CPU seconds of this process so far, every thread (getrusage), s.
double process_cpu_seconds();

struct RunContext {
  /// When the run started in this process: its cost (summary.json `cost_all_processes`) is
  /// measured from here, so a run inside a longer process (a test) counts its own part only.
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  double cpu_at_start = process_cpu_seconds(); ///< s
  std::filesystem::path out_dir;               ///< created before the scene runs
  bool interactive = false;                    ///< stderr is a terminal: progress lines are welcome
  bool resume = false; ///< continue the interrupted run in out_dir (`--resume DIR`)
  /// With resume: replay the steps from the sample even when the checkpoint has a saved state
  /// (`--replay`: checks the whole run against the checkpoint's hash).
  bool replay = false;
  /// `--branch DIR`: start this (oedometer) run from the state DIR's last checkpoint saved, with
  /// this run's scene and settings, into out_dir (a new run directory). Empty: not a branch.
  std::filesystem::path branch_from;
  /// Every scene calls this once all its keys are read and checked, before it writes anything:
  /// the run command then clears an earlier run (--force) and records run.json, so a scene that
  /// fails its checks leaves the directory, and an earlier run in it, as they were.
  std::function<void()> scene_checked = [] {};
  /// Called by a scene that stopped at output.stop_at_step (no signal), with the step: the run
  /// command then exits with status 5 (exit_status.hpp), not 0.
  std::function<void(std::int64_t)> stopped_at_step = [](std::int64_t) {};
  /// Called by a scene that a signal stopped, with the stage it was in ("deposit", "loading",
  /// "pictures": after every result but the pictures was written), for the run command's
  /// message.
  std::function<void(const std::string&)> stopped_in = [](const std::string&) {};
};

/// kind = "interface": one glued interface between two particles (paper §3.1).
void run_interface_scene(const SceneConfig& config, const RunContext& context);

/// kind = "pile": the reference polygon pile through the NSCD solver (issue 3 benchmark).
void run_pile_scene(const SceneConfig& config, const RunContext& context);

/// kind = "grain_crush": one meshed grain (or a column of a few) between a floor and a platen
/// under a ramp-and-hold stress, fragment or particle solver (issue 5).
void run_grain_crush_scene(const SceneConfig& config, const RunContext& context);

/// kind = "oedometer": crushable grains under oedometric ramp-and-hold loading (paper §3.2,
/// Fig. 2; issue 6). Supports context.resume.
void run_oedometer_scene(const SceneConfig& config, const RunContext& context);

} // namespace fracture::pipeline
