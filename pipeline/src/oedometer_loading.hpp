// The oedometer's loading stage as a class: the world built from a sample, the platen pushed
// by the ramp-and-hold stress, and what is recorded along the way.
//
// The loading world is built from the sample (sample.json's doubles, so a deposited and a
// reused sample run the same): floor and side walls fixed, the particles and the intact glue,
// then the platen, a box W - 2c wide (c = platen.clearance) and platen.thickness thick, placed
// platen.gap above the highest particle, its weight compensated (platen_loading.hpp). The side
// walls keep it level: it can turn only until a corner meets a wall, by about 2 c / t rad when
// t^2 / (2 W) >> 2 c (a thin platen can turn much further: at t = 0.02 m, W = 0.2 m,
// c = 0.5 mm it tilted by 0.19 rad). The default t = W / 4 and c = 0.1 mm bound the tilt near
// 2e-4 / (W / 4) rad, so no rotation lock is needed; summary.json reports final.platen_angle.
//
// Recorded: a series row every output.interval (strain eps = |U| / H with U the platen's
// displacement and H the settled height; nu = interfaces broken since the start of loading /
// interfaces intact at its start), a VTK frame every output.frame_interval, a checkpoint every
// output.checkpoint_interval and on a stop; fractures.csv, one row per interface broken in the
// loading (its time, the loop step, the two particles, nu after it). Resuming replays the
// checkpoint's saved state (state.bin) and checks the state hash; with --replay, or from a
// checkpoint without a state, it replays the checkpoint's steps silently (no output but the
// series rows, which are rebuilt) and checks the state hash there. Internal to pipeline/src.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <utility>

#include <nlohmann/json.hpp>

#include "fracture/output/assembly_frames.hpp"
#include "fracture/output/csv_series.hpp"
#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/run_control.hpp"
#include "fracture/pipeline/scenes.hpp"

#include "glued_particles.hpp"
#include "oedometer_checkpoint.hpp"
#include "oedometer_config.hpp"
#include "overlap_origins.hpp"
#include "platen_loading.hpp"
#include "run_cost.hpp"
#include "scene_world.hpp"

namespace fracture::pipeline::detail {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct LoadingOutcome {
  nlohmann::json summary; ///< the loading's part of summary.json
  bool stopped = false;   ///< a stop signal (or output.stop_at_step) ended it early
  RunCost earlier;        ///< the run's processes before this one (a resume's checkpoint)
};

template <SceneWorld W> class OedometerLoading {
public:
  /// Builds the loading world. `resume_from`: continue the run that wrote this checkpoint.
  OedometerLoading(const OedometerScene& scene, const PreparedSample& sample,
                   const RunContext& context, const StopSignal& stop,
                   std::optional<Checkpoint> resume_from);
  /// Runs every step (or up to a stop) and writes series.csv, the frames, the checkpoints and
  /// pictures/*.json.
  LoadingOutcome run();

private:
  using StepReport = decltype(std::declval<W&>().step());
  /// Loop steps between two outputs of each kind (0: never), and the loop's length.
  struct Cadence {
    std::int64_t total = 0;      ///< steps of the whole loading
    std::int64_t series = 1;     ///< a series row every this many steps, >= 1
    std::int64_t frame = 0;      ///< a VTK frame
    std::int64_t checkpoint = 0; ///< a checkpoint
  };

  // The step loop (oedometer_loading.cpp).
  void start_loading(); ///< restore or replay a resumed run; a new run's first row and frame
  std::int64_t jump_chain(std::int64_t n_step, const Cadence& every, std::int64_t replay_until);
  bool stop_requested(std::int64_t n_step, std::int64_t replay_until) const;
  StepReport step_once(std::int64_t n_step);
  void write_step_outputs(std::int64_t done, const solver::ContactSolveReport& contact,
                          const Cadence& every);
  LoadingOutcome finish(std::int64_t steps, bool stopped, double loop_time, double replay_time);

  std::size_t broken_count() const;
  double broken_fraction() const;
  double platen_displacement() const; ///< m, downwards positive
  double overlap_now();               ///< deepest contact overlap of the last step, m
  /// Kinetic energy plus the gravity potential of the particles and the platen, J (per
  /// thickness e as the world gives it); its change minus the load's work is the energy balance.
  double mechanical_energy() const;
  /// J: mechanical energy now - at the start of loading - the load's work on the platen so far
  /// (<= 0 up to round-off in a dissipative run; > 0 is energy made by the scheme).
  double energy_balance() const;
  void check_inside(); ///< updates outside_max_
  /// Throws std::runtime_error (after writing series.csv) naming a particle or the platen that
  /// left the box by more than its width, or whose velocity is not finite, after `step` steps.
  void check_escape(std::int64_t step);
  void record(); ///< one series row
  /// Rows of fractures.csv for the interfaces broken since the last call, in time order;
  /// `done`: the loop's steps (stepped and jumped) at the end of the step or jump, `jumped`
  /// whether they broke inside an event jump.
  void note_fractures(std::int64_t done, bool jumped);
  void write_frame();
  /// In the replay of a resumed run, at a step where the run wrote a frame: writes that frame
  /// again if its files were found damaged (frames_.to_rewrite()); counts the frame either way.
  void replay_frame();
  /// At the end of the replay: every damaged frame was written again (else std::runtime_error).
  void check_frames_replayed() const;
  std::size_t replayed_frames_ = 0; ///< frames the replay has passed (frame 0: the start)
  /// series.csv, fractures.csv, state.bin and checkpoint.json after `steps` loop steps.
  void write_checkpoint_files(std::int64_t steps);
  /// The world's state and the loading's own (counters, series rows, the quiet window), as
  /// bytes for state.bin; and back. restore_state throws ConfigError naming state.bin.
  std::string save_state() const;
  void restore_state(std::string_view bytes);
  // summary.json's part (oedometer_loading_outputs.cpp).
  nlohmann::json summary(std::int64_t steps, bool stopped, double loop_time, double replay_time,
                         double final_output_time) const;
  void add_solver_summary(nlohmann::json& j, std::int64_t steps) const;

  const OedometerScene& s_;
  const PreparedSample& sample_;
  const RunContext& context_;
  const StopSignal& stop_;
  std::optional<Checkpoint> resume_from_;
  RunCost earlier_;       ///< the cost of the processes before this one (from resume_from_)
  bool restored_ = false; ///< resumed from state.bin (not by replay)
  /// Printed to stderr ("fracture: warning: ...") when they arise, and in summary.json.
  std::vector<std::string> warnings_;
  /// A warning when the saved state was written by another build than this one (or by one
  /// that recorded none): the run goes on, its later steps are this build's.
  void check_state_build(const std::filesystem::path& state_dir);

  W world_;
  GluedBodies glued_;
  std::uint32_t platen_ = 0;
  double platen_y0_ = 0.0; ///< m
  std::optional<PlatenLoad> load_;
  std::size_t initial_intact_ = 0;
  double mass_initial_ = 0.0; ///< kg, from the sample's polygons (independent of the solver)
  /// m, mean equivalent diameter sqrt(4 A / pi) of the sample's particles (the overlap warning)
  double mean_particle_diameter_ = 0.0;
  /// Warns (stderr and warnings_) when the deepest contact overlap of the run exceeds
  /// kOverlapWarningFraction of the mean particle diameter; called once, at the end.
  void warn_of_overlap();
  double build_time_ = 0.0; ///< s

  output::CsvSeries series_;
  output::CsvSeries fractures_;      ///< fractures.csv: one row per interface broken in loading
  std::vector<char> fracture_noted_; ///< per interface: broken before loading or already a row
  output::AssemblyFrameWriter frames_;
  FirstFracture first_fracture_;
  std::size_t fragments_ = 0;
  double outside_max_ = 0.0; ///< m, farthest particle vertex beyond a side wall or the floor
  double overlap_max_ = 0.0; ///< m, deepest contact overlap of any step
  std::optional<OverlapOrigins> origins_; ///< output.overlap_events: where the overlaps come from
  /// Energy bookkeeping (the invariant "no energy gain"): the mechanical energy at the start of
  /// loading and the work of the applied platen force, sum of F_y (y_after - y_before) per step
  /// (J); the lowest energy_balance() of the series rows so far and the largest rise above it
  /// (J).
  double energy_initial_ = 0.0, load_work_ = 0.0, energy_gain_max_ = 0.0;
  double energy_balance_min_ = 0.0;
  /// summary.json "invariants": the checks every run must hold whatever its settings
  /// (docs/ensembles.md, "Invariants"), with their values and bounds.
  nlohmann::json invariants(double mass_final) const;
  /// fragments.csv: one row per fragment at the end of the loading (particles, area, mass).
  void write_fragments() const;
  std::int64_t last_iterations_ = 0;
  double last_residual_ = 0.0, iterations_sum_ = 0.0;
  double last_contact_residual_ = 0.0; ///< natural map, relative
  double contact_residual_sum_ = 0.0, contact_residual_max_ = 0.0;
  std::int64_t newton_fallbacks_ = 0;  ///< steps on which the newton solver fell back to NLGS
  std::int64_t newton_skipped_ = 0;    ///< steps the newton backoff sent straight to NLGS
  double newton_failed_seconds_ = 0.0; ///< wall time of the failed newton attempts, s
  /// Steps with contacts whose impulses are not the least-energy selection (every NLGS answer;
  /// with newton its fallbacks, backoff skips and refused selections): series column
  /// `steps_without_selection`.
  std::int64_t unselected_steps_ = 0;
  std::int64_t capped_steps_ = 0; ///< the answering solver stopped above its tolerance
  /// The overlap projection (solver.overlap_projection): steps it moved bodies in, those whose
  /// sweeps ran out, its most sweeps in a step, and the deepest end-of-step overlap it found, m.
  std::int64_t projected_steps_ = 0;
  std::int64_t projection_capped_ = 0;
  std::int64_t projection_sweeps_max_ = 0;
  double overlap_unprojected_max_ = 0.0;
  /// experimental.substeps_after_capped: whether the last step's solve stopped at its cap (the
  /// next step is then sub-stepped), and the steps done as substeps.
  bool last_capped_ = false;
  std::int64_t substepped_steps_ = 0;
  /// experimental.redetections: this process's loading steps that detected again after a
  /// solve, and the detections added (not in the checkpoint: a resumed run counts its own).
  std::int64_t redetected_steps_ = 0;
  std::int64_t redetections_ = 0;
  /// Fragment solves whose cracks' active set stalled (FragmentStepReport::crack_stalls).
  std::int64_t crack_stalls_ = 0;
  std::int64_t contact_problems_written_ = 0;
  void export_contact_problem(std::int64_t step, const solver::ContactSolveReport& contact);
  double max_speed() const; ///< fastest particle or platen, m/s
  /// Event jump after a step (event_jump.hpp): when the hold is quiet, advances by whole steps
  /// up to the next fracture, output boundary or the end; returns the steps jumped (0: none).
  std::int64_t jump(std::int64_t done, std::int64_t total, std::int64_t series_every,
                    std::int64_t frame_every, std::int64_t checkpoint_every);
  std::optional<solver::QuietDetector> quiet_;
  std::int64_t jumps_ = 0, steps_jumped_ = 0;
  /// Largest speed at a jump's start x the jump's length, summed over the jumps: a bound on how
  /// far the frozen bodies would have moved at their speed then (m).
  double frozen_displacement_ = 0.0;
  double max_speed_at_jump_ = 0.0; ///< m/s, the fastest body at any jump's start
  double chain_frozen_ = 0.0;      ///< m, the frozen-displacement bound since the last step
  bool quiet_ready_ = false;       ///< the last step ended a quiet window: the next may jump
  std::size_t last_contacts_ = 0;
  double output_time_ = 0.0; ///< s spent on output inside the loop
};

} // namespace fracture::pipeline::detail
