#include "oedometer_config.hpp"

#include "key_table.hpp"

#include <cmath>
#include <optional>
#include <sstream>
#include <string>

namespace fracture::pipeline::detail {

namespace {

// box.reference_grains = R: box.width and box.target_height are the box of R grains; a scene of
// N grains gets a box sqrt(N / R) times as wide and as tall (the same aspect ratio, the same
// grains per unit area: the packing of the R-grain sample). N = R leaves both as given.
void scale_box_to_grains(const SceneConfig& config, OedometerScene& s) {
  const std::optional<std::int64_t> reference =
      config.optional_count("box.reference_grains", 100000);
  if (!reference) return;
  s.reference_grains = static_cast<int>(*reference);
  const int n = grain_count(s.grains, config);
  if (n == s.reference_grains) return;
  s.box_scale = std::sqrt(static_cast<double>(n) / static_cast<double>(s.reference_grains));
  s.placement.box_width *= s.box_scale;
  s.target_height *= s.box_scale;
}

// box.* and platen.*: the box (scaled to the grain count), the placement, the platen.
void read_box_and_platen(const SceneConfig& config, OedometerScene& s) {
  s.placement.box_width = config.positive_or("box.width", 0.48, "m");
  const std::string placement = config.choice_or("box.placement", "grid", {"grid", "as_given"});
  s.placement.placement = placement == "grid" ? Placement::grid : Placement::as_given;
  s.placement.gap_fraction =
      config.non_negative_or("box.gap_fraction", s.placement.gap_fraction, "1");
  s.placement.floor_clearance = config.non_negative_or("box.floor_clearance", 0.0, "m");
  s.placement.seed = config.seed_or("box.placement_seed", 1);
  s.target_height = config.non_negative_or("box.target_height", 0.0, "m");
  scale_box_to_grains(config, s);
  if (s.grains.extend && s.grains.count && s.placement.placement == Placement::as_given) {
    GrainSource files = s.grains;
    files.count.reset();
    if (static_cast<int>(read_grain_outlines(files, config).size()) < *s.grains.count) {
      config.defer_fail("grains.extend",
                        "the generated outlines have no place of their own in the box: use "
                        "box.placement = \"grid\" with them");
    }
  }
  s.wall_thickness = config.positive_or("box.wall_thickness", s.wall_thickness, "m");
  s.platen_thickness = config.positive_or("platen.thickness", 0.25 * s.placement.box_width, "m");
  s.platen_density = config.positive_or("platen.density", s.platen_density, "kg/m^3");
  s.platen_clearance = config.non_negative_or("platen.clearance", s.platen_clearance, "m");
  s.platen_gap = config.non_negative_or("platen.gap", s.platen_gap, "m");
  if (2.0 * s.platen_clearance >= s.placement.box_width) {
    config.defer_fail("platen.clearance", "leaves no platen: 2 x clearance >= box.width");
  }
}

// material.*, bodies and loading.*, with the physical bounds that refuse what can only give an inf.
void read_material_and_loading(const SceneConfig& config, OedometerScene& s) {
  s.material = read_material(config);
  s.density = read_bodies(config, s.options.world);
  s.loading = read_ramp_hold(config);
  // Physical bounds (docs/oedometer.md): values that would give nothing but an inf or a sample
  // that never settles are refused with their key before anything runs.
  if (s.material.mu < kMinOedometerMu) {
    std::ostringstream mu;
    mu << "mu = " << s.material.mu << " is below " << kMinOedometerMu;
    config.defer_fail(
        "material.mu",
        mu.str() + ": the interfaces' shear term |F_t| / mu breaks the glue under the "
                   "smallest shear (at 0 or 1e-308 even the deposit's unbreakable glue) and the "
                   "cracks carry no friction, so the sample cannot come to rest");
  }
  if (!std::isfinite(s.material.sigma0 / s.material.r / s.loading.stress_rate)) {
    config.defer_fail("loading.stress_rate",
                      "t_F = sigma_f S / (stress_rate e W) overflows: stress_rate is out of range");
  }
}

// deposit.* and sample.load.
void read_deposit(const SceneConfig& config, OedometerScene& s) {
  s.rest_speed = config.positive_or("deposit.rest_speed", s.rest_speed, "m/s");
  s.rest_duration = config.positive_or("deposit.rest_duration", s.rest_duration, "s");
  s.rest_fraction = config.number_in_or("deposit.rest_fraction", 0.0, 0.0, 0.1, "1");
  s.max_deposit = config.positive_or("deposit.max_duration", s.max_deposit, "s");
  s.deposit_breakable = config.boolean_or("deposit.breakable", false);
  s.deposit_glue_forces = config.boolean_or("experimental.deposit_glue_forces", false);
  s.deposit_layer_height = config.non_negative_or("deposit.layer_height", 0.0, "m");
  s.deposit_tolerance = config.positive_or("deposit.tolerance", s.deposit_tolerance, "1");
  s.deposit_max_iterations = static_cast<int>(
      config.integer_in_or("deposit.max_iterations", s.deposit_max_iterations, 1, 100'000'000));
  s.deposit_contact_problems_every =
      config.integer_in_or("deposit.contact_problems_every", 0, 0, 2'000'000'000);
  if (config.has("sample.load")) {
    s.sample_file = resolve_path(config, config.string("sample.load"));
    require_regular_file(config, "sample.load", "sample file", s.sample_file);
  }
}

// solver.*: method, time stepping, NLGS, overlap correction, policies, compliance.
void read_oedometer_solver(const SceneConfig& config, OedometerScene& s) {
  s.method = read_solver_method(config);
  read_time_stepping(config, s.options.world);
  read_nlgs(config, s.options.world.nlgs);
  s.options.world.overlap_correction =
      config.number_in_or("solver.overlap_correction", 0.0, 0.0, 1.0, "1");
  s.options.world.overlap_slop =
      config.non_negative_or("experimental.overlap_slop", s.options.world.overlap_slop, "m");
  s.options.world.overlap_projection =
      config.number_in_or("experimental.overlap_projection", 0.0, 0.0, 1.0, "1");
  s.options.world.redetections =
      static_cast<int>(config.integer_in_or("experimental.redetections", 0, 0, 8));
  s.substeps_after_capped =
      static_cast<int>(config.integer_in_or("experimental.substeps_after_capped", 1, 1, 16));
  // The deposit's overlap correction, by default the loading's: a deposit that removes the
  // overlaps its falling grains make hands an overlap-free sample to a loading that need not
  // correct (docs/ensembles.md, "Invariants").
  s.deposit_overlap_correction = config.number_in_or(
      "deposit.overlap_correction", s.options.world.overlap_correction, 0.0, 1.0, "1");
  read_solver_policies(config, s.options);
  s.rigid_deposit_theta = s.options.world.theta;
  s.compliance = read_compliance(config, s.method, s.options.world);
}

// output.*, the event jump and its quiet-sample test.
void read_oedometer_output(const SceneConfig& config, OedometerScene& s) {
  const double dt = s.options.world.dt;
  s.output_interval = read_interval(config, "output.interval", dt);
  const FrameOutput frames = read_frame_output(config, dt);
  s.frame_interval = frames.frame_interval;
  s.pictures = frames.pictures;
  s.checkpoint_interval = read_interval(config, "output.checkpoint_interval", dt);
  s.event_jump = config.boolean_or("solver.event_jump", false);
  s.quiet.speed = config.positive_or("experimental.quiet_speed", s.quiet.speed, "m/s");
  s.quiet.window = config.positive_or("experimental.quiet_window", s.quiet.window, "s");
  s.quiet.force_tolerance =
      config.positive_or("experimental.quiet_force_tolerance", s.quiet.force_tolerance, "1");
  s.quiet.max_slip = config.positive_or("experimental.quiet_max_slip", s.quiet.max_slip, "m");
  s.contact_problems_every =
      config.integer_in_or("output.contact_problems_every", 0, 0, 2'000'000'000);
  s.contact_problems_max = config.integer_in_or("output.contact_problems_max", 20, 1, 100'000);
  s.overlap_events = config.boolean_or("output.overlap_events", false);
  s.stop_at_step = config.integer_in_or("output.stop_at_step", 0, 0, 2'000'000'000);
}

} // namespace

OedometerScene read_oedometer_scene(const SceneConfig& config) {
  OedometerScene s;
  begin_reading(config, "oedometer");
  s.grains = read_grain_source(config);
  // The sections in the order their errors are listed.
  read_box_and_platen(config, s);
  read_material_and_loading(config, s);
  read_deposit(config, s);
  read_oedometer_solver(config, s);
  read_oedometer_output(config, s);
  check_solver_setup(config, s.material, s.options, s.loading.duration, "loading.duration");
  if (s.sample_file.empty()) check_particle_size(config, s.grains); // a loaded sample is meshed
  return s;
}

} // namespace fracture::pipeline::detail
