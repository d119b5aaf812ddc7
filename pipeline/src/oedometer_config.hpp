// The oedometer scene's configuration: every key it reads, checked, in one struct. The keys
// shared with other kinds are read by scene_keys.hpp, grain_source.hpp and platen_loading.hpp
// (same names, same defaults); what is read here is the oedometer's own: the box and its
// placement, the platen's geometry, the deposit and the run's outputs. docs/oedometer.md lists
// every key with its unit and default.
//
// Everything is validated before anything is written: read_oedometer_scene either returns a
// scene that can run, or throws ConfigError naming the key.
// Internal to pipeline/src.
#pragma once

#include "fracture/solver/worlds/event_jump.hpp"

#include <cstdint>
#include <filesystem>

#include "fracture/pipeline/sample_preparation.hpp"
#include "fracture/pipeline/scene_config.hpp"
#include "fracture/solver/law/interface_law.hpp"
#include "fracture/solver/worlds/fragment_world.hpp"

#include "grain_source.hpp"
#include "platen_loading.hpp"
#include "scene_keys.hpp"

namespace fracture::pipeline::detail {

/// The smallest material.mu an oedometer accepts: at 0 or 1e-308 the glue's shear term
/// |F_t| / mu is inf and the deposit never came to rest (35 s, then deposit.max_duration);
/// 1e-3 and 1e-6 deposit the small scene as 1 does. Friction coefficients of rock, glue
/// joints and cracks are 0.1 to 1.
inline constexpr double kMinOedometerMu = 1e-3;

struct OedometerScene {
  GrainSource grains;
  // box
  PlacementOptions placement; ///< box.width (W, m), box.placement, .gap_fraction, ...
  double target_height = 0.0; ///< m, 0 = none (reported against the settled height)
  /// box.reference_grains: the grain count box.width and box.target_height are given for (0:
  /// none); the box is scaled by box_scale = sqrt(grains / reference_grains), 1 at the reference.
  int reference_grains = 0;
  double box_scale = 1.0;
  double wall_thickness = 0.05;          ///< m
  double platen_thickness = 0.0;         ///< m (a quarter of the box width unless given)
  double platen_density = 2600.0;        ///< kg/m^3
  double platen_clearance = 1e-4;        ///< m, each side
  double platen_gap = kDefaultPlatenGap; ///< m, above the sample's highest point
  // material
  law::Material material;
  double density = kDefaultDensity; ///< kg/m^3
  double compliance = 0.0;          ///< m^3/N, particle method only
  /// theta of an unbreakable deposit: the scene's solver.theta, or the default 0.5 when the key
  /// is absent (the compliant-glue default of options.world.theta is the loading's: with
  /// unbreakable glue the deposit's grains are rigid, so every method deposits the same sample).
  double rigid_deposit_theta = 0.5;
  RampHold loading;
  // deposit
  double rest_speed = 1e-3;    ///< m/s
  double rest_duration = 0.05; ///< s
  /// deposit.rest_fraction (1, in [0, 0.1]): at rest, at most floor(this x grains) grains may
  /// have a particle at or above rest_speed (0: every particle below it).
  double rest_fraction = 0.0;
  double max_deposit = 5.0;       ///< s
  bool deposit_breakable = false; ///< interfaces may break during the deposit
  /// experimental.deposit_glue_forces: an unbreakable deposit computes its glue forces all the
  /// same (they cannot move the damage; false, the default, skips them: the same sample bits).
  bool deposit_glue_forces = false;
  /// deposit.layer_height, m: the placement grid's rows dropped in layers at most this tall
  /// (at least one row), each once the one below is at rest (0: all at once).
  double deposit_layer_height = 0.0;
  double deposit_tolerance = 1e-4;  ///< NLGS tolerance of the deposit (it only prepares a packing)
  int deposit_max_iterations = 200; ///< NLGS cap of the deposit
  /// deposit.overlap_correction (1, in [0, 1]): the deposit's WorldOptions::overlap_correction;
  /// by default solver.overlap_correction.
  double deposit_overlap_correction = 0.0;
  /// experimental.substeps_after_capped (1, in [1, 16]): a loading step that follows one whose
  /// contact solve stopped at its cap is done as this many substeps (FragmentWorld::step(int)).
  int substeps_after_capped = 1;
  /// Export every N-th deposit step's contact problem (0: off) as
  /// contact_problems/deposit_step_<n>.hdf5, at most contact_problems_max files, steps.
  std::int64_t deposit_contact_problems_every = 0;
  std::filesystem::path sample_file; ///< load this sample instead of depositing (empty: deposit)
  // solver
  SolverMethod method = SolverMethod::fragment;
  solver::FragmentWorldOptions options; ///< .world serves the particle method too
  // event-driven hold (solver/.../event_jump.hpp): off unless solver.event_jump
  bool event_jump = false;
  solver::QuietOptions quiet; ///< experimental.quiet_speed (m/s), quiet_window (s),
                              ///< quiet_force_tolerance, quiet_max_slip (m)
  // output
  double output_interval = 0.0;     ///< s between series rows (0: every step)
  double frame_interval = 0.0;      ///< s between VTK frames (0: none but first and last)
  double checkpoint_interval = 0.0; ///< s between checkpoints (0: only on stop)
  bool pictures = true;             ///< PNG pictures through studies/oedometer_pictures.py
  /// Export every N-th loading step's contact problem in FCLib's format (0: off), steps.
  std::int64_t contact_problems_every = 0;
  std::int64_t contact_problems_max = 20; ///< at most this many files
  bool overlap_events = false; ///< output.overlap_events: overlap_events.csv (overlap_origins.hpp)
  std::int64_t stop_at_step = 0; ///< tests: act as if SIGINT came after this loading step (0: no)

  /// Loading steps of the run.
  std::int64_t total_steps() const { return step_count(loading.duration, options.world.dt); }
};

OedometerScene read_oedometer_scene(const SceneConfig& config);

} // namespace fracture::pipeline::detail
