// Scene kind `oedometer` (paper §3.2, Fig. 2; issue 6): crushable grains in a rigid box under
// a rigid top platen loaded by a ramp then a constant force; the creep of the sample as grains
// break. This file runs the stages in order and writes summary.json; the stages themselves are
// in their own files:
//   oedometer_config    every key, checked before anything is written (docs/oedometer.md)
//   oedometer_deposit   placement, meshing and the deposit to rest (sample.json)
//   oedometer_loading   the loading world and its time loop (series, frames, checkpoints)
//   oedometer_frames    VTK frames, picture JSON and the pictures' child process
//   oedometer_checkpoint  replay checkpoints for `fracture run --resume DIR`
// The stages, the sample file and the replay checkpoints are described in
// fracture/pipeline/oedometer.hpp.
#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/run_control.hpp"
#include "fracture/pipeline/scenes.hpp"

#include "glued_particles.hpp"
#include "key_table.hpp"
#include "oedometer_checkpoint.hpp"
#include "oedometer_config.hpp"
#include "oedometer_deposit.hpp"
#include "oedometer_frames.hpp"
#include "oedometer_loading.hpp"
#include "scene_common.hpp"
#include "scene_world.hpp"

#include "fracture/output/atomic_file.hpp"
#include "fracture/output/json_file.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>

namespace fracture::pipeline {
namespace {

using detail::OedometerScene;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The sample of a run (stage 1) and where it came from; `stopped`: a stop signal ended the
// deposit (summary.json then says so).
struct SampleStage {
  PreparedSample sample;
  std::optional<detail::Checkpoint> checkpoint; ///< of the resumed or branched run
  std::string source;
  bool stopped = false;
  /// How far from rest the deposit of this run ended (null: the sample was loaded or resumed).
  nlohmann::json deposit_end;
};

// What stage 1 prepared before the run directory was touched (run_oedometer_scene): the
// sample of sample.load, read and checked, or the grains of a fresh deposit, meshed.
struct Prepared {
  std::optional<PreparedSample> loaded;
  std::optional<detail::MeshedDeposit> meshed;
};

// sample.load, read and checked against the scene (before the run directory is touched).
PreparedSample load_sample(const OedometerScene& s, const SceneConfig& config) {
  PreparedSample sample;
  try {
    sample = read_prepared_sample(s.sample_file);
  } catch (const std::exception& e) {
    config.fail("sample.load", e.what());
  }
  if (std::abs(sample.box_width - s.placement.box_width) > 1e-12 ||
      std::abs(sample.thickness - s.options.world.thickness) > 1e-12) {
    config.fail("sample.load", "the sample was prepared for box.width " +
                                   std::to_string(sample.box_width) + " m and thickness " +
                                   std::to_string(sample.thickness) + " m");
  }
  detail::check_sample_weight(s, sample, sample.settled_height, /*deposit=*/false, config);
  detail::check_glue_damping(s.options.world, sample, s.density, s.compliance);
  return sample;
}

// Stage 1: the sample (resume: the run's own; else sample.load, else a fresh deposit).
template <detail::SceneWorld W>
SampleStage prepare_sample(const OedometerScene& s, const SceneConfig& config,
                           const RunContext& context, const StopSignal& stop,
                           nlohmann::json& timing, Prepared& prepared) {
  const std::filesystem::path sample_path = context.out_dir / "sample.json";
  SampleStage out;
  if (context.resume) {
    out.checkpoint = detail::read_checkpoint(context.out_dir, s.total_steps());
    out.sample = read_prepared_sample(sample_path);
    out.source = "resumed run: " + sample_path.string();
  } else if (!context.branch_from.empty()) {
    // A branch: the source run's sample and saved state (checked before the run directory was
    // prepared, check_branch_source), this scene's settings from there on.
    out.checkpoint = detail::read_checkpoint(context.branch_from, s.total_steps());
    out.sample = read_prepared_sample(context.branch_from / "sample.json");
    write_prepared_sample(sample_path, out.sample);
    out.source = "branched from " + context.branch_from.string() + " at step " +
                 std::to_string(out.checkpoint->steps);
  } else if (prepared.loaded) {
    out.sample = std::move(*prepared.loaded);
    write_prepared_sample(sample_path, out.sample);
    out.source = s.sample_file.string();
  } else {
    // With unbreakable glue every grain is one rigid body for the whole deposit: the fragment
    // world solves exactly that, so it deposits for both methods (the particle world's NLGS at
    // the deposit's 200 sweeps leaves glued grains deforming, and the small scene's deposit
    // never came to rest in 5 s at glue compliance 0 or 1e-11: docs/oedometer.md, "Stages of a
    // run"). Both methods then load the same packing. A breakable deposit needs the method's own
    // glue law.
    const detail::MeshedDeposit& meshed = prepared.meshed.value();
    const detail::DepositOutcome deposited =
        s.deposit_breakable
            ? detail::deposit_sample<W>(s, meshed, config, stop, context.interactive, timing,
                                        context.out_dir)
            : detail::deposit_sample<solver::FragmentWorld>(
                  s, meshed, config, stop, context.interactive, timing, context.out_dir);
    if (deposited.stopped) {
      out.stopped = true;
      return out;
    }
    write_prepared_sample(sample_path, deposited.sample);
    out.sample = read_prepared_sample(sample_path); // the loading starts from the file's doubles
    out.source = "deposited";
    out.deposit_end = {{"largest_speed_m_per_s", deposited.largest_speed},
                       {"moving_grains", deposited.moving_grains}};
  }
  return out;
}

// summary.json's record of the scene: the sample, the keys, the material, the loading.
void add_scene_summary(nlohmann::json& summary, const OedometerScene& s, const SceneConfig& config,
                       const PreparedSample& sample, const std::string& sample_source,
                       const nlohmann::json& deposit_end) {
  summary["sample"] = sample_source;
  summary["grains"] = sample.grains;
  summary["particles"] =
      sample.particles.empty() ? 0 : sample.particle_of(sample.particles.size() - 1) + 1;
  if (sample.has_pieces()) summary["pieces"] = sample.particles.size(); // non-convex grains
  summary["sample_height"] = sample.settled_height;
  summary["sample_width"] = sample.box_width;
  summary["box_scale"] = s.box_scale;
  summary["target_height"] =
      s.target_height > 0.0 ? nlohmann::json(s.target_height) : nlohmann::json(nullptr);
  summary["deposit"] = {{"time_s", sample.deposit_time},      {"steps", sample.deposit_steps},
                        {"rest_speed_m_per_s", s.rest_speed}, {"rest_duration_s", s.rest_duration},
                        {"rest_fraction", s.rest_fraction},   {"end", deposit_end}};
  summary["dt_s"] = s.options.world.dt;
  summary["keys"] = detail::keys_json(config, *detail::find_kind_keys("oedometer"));
  summary["material"] = {{"sigma0", s.material.sigma0},
                         {"sigma_f", s.material.sigma0 / s.material.r},
                         {"r", s.material.r},
                         {"m", s.material.m},
                         {"eta", s.material.eta},
                         {"mu", s.material.mu},
                         {"density", s.density},
                         {"thickness", s.options.world.thickness},
                         {"contact_friction", s.options.world.friction}};
  summary["loading"] = {{"stress_rate", s.loading.stress_rate},
                        {"hold_stress", s.loading.hold_stress},
                        {"duration", s.loading.duration},
                        {"ramp_end_time", s.loading.ramp_end_time()}};
}

// summary.json's units: every number's, with what it measures where the name does not say.
void set_summary_units(nlohmann::json& summary) {
  detail::set_units(
      summary, {{"final.time", "s"},
                {"final.stress", "Pa", "|T| / (e W): the platen load over thickness x box width"},
                {"final.strain", "1", "platen displacement / sample_height"},
                {"final.broken_fraction", "1",
                 "nu: interfaces broken in the loading / interfaces intact at its start"},
                {"final.fragments", "1", "connected components of intact interfaces"},
                {"final.platen_displacement", "m", "downwards positive"},
                {"final.platen_angle", "rad"},
                {"first_fracture_time", "s"},
                {"sample_height", "m", "settled height of the sample"},
                {"deposit.rest_fraction", "1",
                 "at rest: at most floor(this x grains) grains at or above the rest speed"},
                {"deposit.end.moving_grains", "1",
                 "grains with a particle at or above the rest speed at the deposit's last step"},
                {"sample_width", "m"},
                {"profile", "s", "wall-clock seconds per step stage over the loading"},
                {"profile_cpu", "s",
                 "process CPU seconds (all threads) per step stage, this process's steps"},
                {"nlgs_row_visits", "1",
                 "NLGS row updates of this process's loading steps (rows x sweeps less the open "
                 "rows skipped): the work of the iterate stage"},
                {"redetections.redetected_steps", "1",
                 "this process's loading steps that detected contacts again after their solve "
                 "(experimental.redetections)"},
                {"box_scale", "1", "sqrt(grains / box.reference_grains): box.width's factor"},
                {"t_F", "s", "F0f / |T_dot| = sigma_f S_mean / (stress_rate e W)"},
                {"dt_s", "s"},
                {"wall_time_s", "s"},
                {"cost_all_processes", "s",
                 "wall_s and cpu_s: wall and CPU (user + system, every thread) seconds of every "
                 "process that ran this run, resumed ones and this one; processes: how many; "
                 "complete: false when an earlier process's cost was not recorded (a checkpoint "
                 "of an older build), the sums then lower bounds. A process killed without a "
                 "checkpoint counts up to its last one; a branch counts its own processes"},
                {"load_work_J", "J"},
                {"mass_initial_kg", "kg"},
                {"mass_final_kg", "kg"},
                {"max_overlap_m", "m"},
                {"max_outside_box_m", "m"},
                {"mean_particle_diameter_m", "m", "mean of sqrt(4 A / pi) over the particles"},
                {"mean_interface_area", "m^2"},
                {"loading.stress_rate", "Pa/s"},
                {"loading.hold_stress", "Pa"},
                {"loading.duration", "s"},
                {"loading.ramp_end_time", "s"}});
}

template <detail::SceneWorld W>
void run_with(const OedometerScene& s, const SceneConfig& config, const RunContext& context,
              Prepared prepared_stage) {
  const auto t_start = Clock::now();
  StopSignal stop;
  nlohmann::json summary;
  summary["scene"] = config.file().string();
  summary["kind"] = "oedometer";
  summary["method"] = detail::to_string(s.method);
  nlohmann::json timing;

  // Stage 1: the sample.
  const auto t_prepare = Clock::now();
  SampleStage prepared = prepare_sample<W>(s, config, context, stop, timing, prepared_stage);
  if (prepared.stopped) {
    summary["completed"] = false;
    summary["stopped_in"] = "deposit";
    context.stopped_in("deposit");
    summary["stop_signal"] = stop.signal_number();
    summary["cost_all_processes"] = detail::cost_json(detail::this_process(context));
    output::write_json_atomically(context.out_dir / "summary.json", summary);
    return;
  }
  const PreparedSample& sample = prepared.sample;
  timing["prepare_s"] = seconds_since(t_prepare);

  // Stage 2: loading.
  const detail::LoadingOutcome outcome =
      detail::OedometerLoading<W>(s, sample, context, stop, std::move(prepared.checkpoint)).run();
  summary.update(outcome.summary);
  add_scene_summary(summary, s, config, sample, prepared.source, prepared.deposit_end);
  if (outcome.stopped) summary["stop_signal"] = stop.signal_number();
  // Stopped without a signal: at output.stop_at_step.
  if (outcome.stopped && stop.signal_number() == 0) {
    context.stopped_at_step(summary["steps"].get<std::int64_t>());
  } else if (outcome.stopped) {
    context.stopped_in("loading");
  }
  for (const auto& [k, v] : summary["timing"].items()) timing[k] = v;
  if (s.pictures) {
    const auto t_pic = Clock::now();
    detail::draw_pictures(context.out_dir, summary);
    timing["pictures_s"] = seconds_since(t_pic);
    // A signal while the pictures were drawn: every other result is complete.
    if (!outcome.stopped && stop.requested()) context.stopped_in("pictures");
  }
  summary["wall_time_s"] = seconds_since(t_start);
  summary["cost_all_processes"] =
      detail::cost_json(outcome.earlier + detail::this_process(context));
  summary["timing"] = timing;
  set_summary_units(summary);
  output::write_json_atomically(context.out_dir / "summary.json", summary);
  detail::print_run_end(std::cout, context.out_dir, summary);
}

// --branch DIR: what the branch reads from DIR, checked with the keys (before the run directory
// is prepared, so a wrong DIR leaves an earlier run in the new one as it was).
void check_branch_source(const OedometerScene& s, const SceneConfig& config,
                         const std::filesystem::path& dir) {
  if (!s.sample_file.empty()) {
    config.fail("sample.load",
                "is not used with --branch (the sample is " + (dir / "sample.json").string() + ")");
  }
  try {
    const detail::Checkpoint c = detail::read_checkpoint(dir, s.total_steps());
    if (c.state_file.empty()) {
      throw ConfigError("--branch: " + (dir / "checkpoint.json").string() +
                        " names no saved state (a checkpoint of an older build)");
    }
    const std::string state = detail::read_checkpoint_state(dir, c);
    detail::with_world_type(s.method, [&]<class W>(std::type_identity<W>) {
      detail::check_state_format<W>(dir / "state.bin", state, "--branch: ");
    });
    (void)read_prepared_sample(dir / "sample.json");
  } catch (const std::runtime_error& e) {
    // The readers speak of --resume; here the directory is a branch's source.
    std::string what = e.what();
    if (what.rfind("--resume: ", 0) == 0) what = what.substr(10);
    if (what.rfind("--branch: ", 0) != 0) what = "--branch: " + what;
    throw ConfigError(what);
  }
}

} // namespace

void run_oedometer_scene(const SceneConfig& config, const RunContext& context) {
  const OedometerScene scene = detail::read_oedometer_scene(config);
  if (!context.branch_from.empty()) check_branch_source(scene, config, context.branch_from);
  // Every check stage 1 makes comes before the run directory is touched: the sample to load,
  // or the placement, mesh and glue of a fresh deposit. A refusal there leaves an earlier run
  // (--force) as it was, and --check (which stops at scene_checked) refuses what the run would.
  Prepared prepared;
  if (!context.resume && context.branch_from.empty()) {
    if (!scene.sample_file.empty()) {
      prepared.loaded = load_sample(scene, config);
    } else {
      prepared.meshed = detail::mesh_deposit(scene, config);
    }
  }
  context.scene_checked();
  detail::with_world_type(scene.method, [&]<class W>(std::type_identity<W>) {
    run_with<W>(scene, config, context, std::move(prepared));
  });
}

} // namespace fracture::pipeline
