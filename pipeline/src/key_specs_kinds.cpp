// Each scene kind's key table (key_table.hpp): its own entries, then its keys in the order
// `fracture keys KIND` prints them (shared ones: key_specs_shared.cpp); renamed, removed last.
#include "key_specs.hpp"

#include <array>

namespace fracture::pipeline::detail {
namespace {

using namespace keys;
constexpr KeyType kNumber = KeyType::number, kInteger = KeyType::integer,
                  kBoolean = KeyType::boolean, kString = KeyType::string;
constexpr KeyStatus kExperimental = KeyStatus::experimental;

// --- interface ------------------------------------------------------------------------------
const KeySpec interface_kind{"kind",
                             kString,
                             "-",
                             "",
                             "required",
                             "\"interface\"",
                             "one glued interface pulled or sheared (paper §3.1)"};
const KeySpec interface_d0{
    "interface.d0", kNumber, "1", "0", "", ">= 0", "initial damage (below 1/m)"};
const KeySpec interface_area{"interface.area",
                             kNumber,
                             "m^2",
                             "",
                             "required",
                             "> 0",
                             "interface area S (edge length x thickness)"};
const KeySpec interface_mode{"loading.mode",
                             kString,
                             "-",
                             "\"tension\"",
                             "",
                             "\"tension\" | \"shear\"",
                             "F_N > 0 with F_t = 0, or the reverse"};
const KeySpec interface_stress_rate{
    "loading.stress_rate",
    kNumber,
    "Pa/s",
    "",
    "required",
    "> 0",
    "ramp of the stress on the interface (its force is S x this x t)"};
const KeySpec interface_hold_stress{"loading.hold_stress",
                                    kNumber,
                                    "Pa",
                                    "",
                                    "none: a ramp",
                                    "> 0",
                                    "the stress held after the ramp (creep)"};
const KeySpec interface_duration{
    "loading.duration", kNumber, "s", "", "past the fracture, or 100 eta/m past the ramp", "> 0",
    "loading time"};
const KeySpec interface_method{
    "solver.method",
    kString,
    "-",
    "\"fragment\"",
    "",
    "\"fragment\" | \"particle\" | \"law\"",
    "two glued particles in a solver, or the damage law alone (the reference)"};

const KeySpec* const kInterface[] = {&interface_kind,
                                     &material_r,
                                     &material_sigma0,
                                     &material_sigma_f,
                                     &material_m,
                                     &material_eta,
                                     &material_mu,
                                     &interface_d0,
                                     &interface_area,
                                     &interface_mode,
                                     &interface_stress_rate,
                                     &interface_hold_stress,
                                     &interface_duration,
                                     &interface_method,
                                     &solver_dt,
                                     &solver_damage_update,
                                     &solver_max_iterations,
                                     &solver_tolerance,
                                     &solver_check_every,
                                     &solver_skip_open_rows,
                                     &nlgs_norm,
                                     &nlgs_order,
                                     &nlgs_threads,
                                     &nlgs_shuffle_seed,
                                     &nlgs_relaxation,
                                     &nlgs_acceleration,
                                     &output_interval};

// --- pile -----------------------------------------------------------------------------------
const KeySpec pile_kind{"kind",
                        kString,
                        "-",
                        "",
                        "required",
                        "\"pile\"",
                        "rigid polygons falling into a box: the solver benchmark"};
const KeySpec pile_count{"pile.count", kInteger, "1", "2000", "", "[1, 1e6]", "polygons"};
const KeySpec pile_columns{"pile.columns", kInteger, "1", "68", "", "[1, 1e8]", "grid columns"};
const KeySpec pile_pitch{"pile.pitch", kNumber, "m", "7e-3", "", "> 0", "grid pitch"};
const KeySpec pile_jitter{
    "pile.jitter", kNumber, "m", "2e-4", "", ">= 0", "uniform +- jitter of each grid position"};
const KeySpec pile_diameter_min{
    "pile.diameter_min", kNumber, "m", "5e-3", "", "> 0", "smallest area-equivalent diameter"};
const KeySpec pile_diameter_max{
    "pile.diameter_max", kNumber, "m", "6e-3", "", "> 0", "largest area-equivalent diameter"};
const KeySpec pile_vertices_min{"pile.vertices_min",
                                kInteger,
                                "1",
                                "6",
                                "",
                                "[3, 1000]",
                                "fewest vertices of a regular polygon"};
const KeySpec pile_vertices_max{
    "pile.vertices_max", kInteger, "1", "8", "", "[3, 1000]", "most vertices of a regular polygon"};
const KeySpec pile_box_width{"pile.box_width",
                             kNumber,
                             "m",
                             "0.48",
                             "",
                             "> 0",
                             "inner width of the box (bottom and side walls, open top)"};
const KeySpec pile_seed{"pile.seed",
                        kInteger,
                        "1",
                        "20070101",
                        "",
                        "[0, 2^53]",
                        "fixes shapes, sizes, orientations and jitter"};
const KeySpec pile_steps{"solver.steps", kInteger, "1", "400", "", "[1, 1e8]", "time steps"};
const KeySpec pile_anticipation{"solver.anticipation_distance",
                                kNumber,
                                "m",
                                "5e-4",
                                "",
                                "> 0",
                                "contact points are kept while their gap is below this"};
const KeySpec pile_warm_start{"solver.warm_start",
                              kBoolean,
                              "-",
                              "true",
                              "",
                              "true | false",
                              "NLGS starts from the previous step's impulses"};

const KeySpec* const kPile[] = {&pile_kind,
                                &pile_count,
                                &pile_columns,
                                &pile_pitch,
                                &pile_jitter,
                                &pile_diameter_min,
                                &pile_diameter_max,
                                &pile_vertices_min,
                                &pile_vertices_max,
                                &pile_box_width,
                                &pile_seed,
                                &material_density,
                                &material_thickness,
                                &contact_friction,
                                &pile_steps,
                                &solver_dt,
                                &solver_theta,
                                &solver_gravity,
                                &pile_anticipation,
                                &pile_warm_start,
                                &solver_max_iterations,
                                &solver_tolerance,
                                &solver_check_every,
                                &solver_skip_open_rows,
                                &nlgs_norm,
                                &nlgs_order,
                                &nlgs_threads,
                                &nlgs_shuffle_seed,
                                &nlgs_relaxation,
                                &nlgs_acceleration,
                                &output_frame_interval,
                                &output_pictures,
                                &output_contact_problems_every,
                                &output_contact_problems_max};

// --- grain_crush ----------------------------------------------------------------------------
const KeySpec crush_kind{"kind",
                         kString,
                         "-",
                         "",
                         "required",
                         "\"grain_crush\"",
                         "one meshed grain, or a column, between a floor and a platen"};
const KeySpec crush_gap{"grains.gap", kNumber, "m", "0", "", ">= 0", "between stacked grains"};

#define FRACTURE_GRAIN_KEYS                                                                        \
  &grains_files, &grains_glob, &grains_generate, &grains_count, &grains_extend,                    \
      &grains_diameter_min, &grains_diameter_max, &grains_vertices_min, &grains_vertices_max,      \
      &grains_area_min, &grains_area_max, &grains_concavity, &grains_seed, &grains_particle_size,  \
      &grains_mesh_seed
#define FRACTURE_CRUSHING_SOLVER_KEYS                                                              \
  &solver_method, &solver_dt, &solver_theta, &solver_gravity, &solver_tolerance,                   \
      &solver_max_iterations, &solver_check_every, &solver_skip_open_rows, &solver_contact_solver, \
      &solver_damage_update, &solver_hinges, &solver_compliance, &solver_force_threads
#define FRACTURE_CRUSHING_EXPERIMENTAL_KEYS                                                        \
  &nlgs_norm, &nlgs_order, &nlgs_threads, &nlgs_shuffle_seed, &nlgs_relaxation,                    \
      &nlgs_acceleration, &fracture_policy, &crack_forces, &gap_closure, &newton_tolerance,        \
      &newton_impulse_growth_limit, &newton_selection_slack, &newton_diverge_iterations,           \
      &newton_max_iterations, &newton_stall_iterations, &newton_selection_threshold_factor,        \
      &newton_backoff_steps

const KeySpec* const kGrainCrush[] = {&crush_kind,
                                      FRACTURE_GRAIN_KEYS,
                                      &crush_gap,
                                      &platen_gap,
                                      &material_r,
                                      &material_sigma0,
                                      &material_sigma_f,
                                      &material_m,
                                      &material_eta,
                                      &material_mu,
                                      &material_density,
                                      &material_thickness,
                                      &contact_friction,
                                      &loading_stress_rate,
                                      &loading_hold_stress,
                                      &loading_duration,
                                      FRACTURE_CRUSHING_SOLVER_KEYS,
                                      &output_interval,
                                      &output_frame_interval,
                                      &output_pictures,
                                      FRACTURE_CRUSHING_EXPERIMENTAL_KEYS};

// --- oedometer ------------------------------------------------------------------------------
const KeySpec oedometer_kind{"kind",
                             kString,
                             "-",
                             "",
                             "required",
                             "\"oedometer\"",
                             "crushable grains in a box under a platen, ramp then hold (§3.2)"};
const KeySpec box_width{"box.width", kNumber, "m", "0.48", "", "> 0", "inner width W"};
const KeySpec box_reference_grains{
    "box.reference_grains",
    kInteger,
    "1",
    "",
    "none: the box as given",
    "[1, 1e5]",
    "box.width and box.target_height are those of this many grains, scaled by sqrt(N / this)"};
const KeySpec box_placement{"box.placement",
                            kString,
                            "-",
                            "\"grid\"",
                            "",
                            "\"grid\" | \"as_given\"",
                            "grains on a grid (turned at random), or where the files put them"};
const KeySpec box_gap_fraction{"box.gap_fraction",
                               kNumber,
                               "1",
                               "0.05",
                               "",
                               ">= 0",
                               "grid pitch = (1 + this) x the largest grain diameter"};
const KeySpec box_floor_clearance{"box.floor_clearance",
                                  kNumber,
                                  "m",
                                  "0",
                                  "",
                                  ">= 0",
                                  "extra height of the lowest row above the floor"};
const KeySpec box_placement_seed{"box.placement_seed",
                                 kInteger,
                                 "1",
                                 "1",
                                 "",
                                 "[0, 2^53]",
                                 "seed of the grid placement's rotations"};
const KeySpec box_target_height{"box.target_height",
                                kNumber,
                                "m",
                                "0",
                                "none",
                                ">= 0",
                                "the paper's H, reported next to the settled height"};
const KeySpec box_wall_thickness{
    "box.wall_thickness", kNumber, "m", "0.05", "", "> 0", "thickness of the floor and side walls"};
const KeySpec platen_thickness{"platen.thickness",       kNumber, "m", "", "box.width / 4", "> 0",
                               "thickness of the platen"};
const KeySpec platen_density{"platen.density",       kNumber, "kg/m^3", "2600", "", "> 0",
                             "density of the platen"};
const KeySpec platen_clearance{"platen.clearance",
                               kNumber,
                               "m",
                               "1e-4",
                               "",
                               ">= 0",
                               "gap between the platen and each wall (2 x this < box.width)"};
const KeySpec oedometer_mu{"material.mu",
                           kNumber,
                           "1",
                           "1",
                           "",
                           ">= 0.001",
                           "friction of a broken interface (below 1e-3 no sample comes to rest)"};
const KeySpec deposit_rest_speed{"deposit.rest_speed",
                                 kNumber,
                                 "m/s",
                                 "1e-3",
                                 "",
                                 "> 0",
                                 "at rest: every body slower than this ..."};
const KeySpec deposit_rest_duration{"deposit.rest_duration", kNumber, "s", "0.05", "", "> 0",
                                    "... for this long"};
const KeySpec deposit_rest_fraction{
    "deposit.rest_fraction",
    kNumber,
    "1",
    "0",
    "",
    "[0, 0.1]",
    "... but for at most this fraction of the grains, rounded down (docs/scaling.md)"};
const KeySpec deposit_max_duration{
    "deposit.max_duration", kNumber, "s", "5", "", "> 0", "a deposit not at rest by then fails"};
const KeySpec deposit_breakable{"deposit.breakable",
                                kBoolean,
                                "-",
                                "false",
                                "",
                                "true | false",
                                "the glue may break during the deposit"};
const KeySpec deposit_tolerance{
    "deposit.tolerance", kNumber, "1", "1e-4", "", "> 0", "NLGS tolerance of the deposit"};
const KeySpec deposit_max_iterations{"deposit.max_iterations",
                                     kInteger,
                                     "1",
                                     "200",
                                     "",
                                     "[1, 1e8]",
                                     "NLGS sweeps at most per deposit step"};
const KeySpec deposit_overlap_correction{
    "deposit.overlap_correction",
    kNumber,
    "1",
    "",
    "solver.overlap_correction",
    "[0, 1]",
    "fraction of an overlap the deposit removes per step (docs/ensembles.md)"};
const KeySpec deposit_contact_problems_every{
    "deposit.contact_problems_every",
    kInteger,
    "1",
    "0",
    "",
    "[0, 2e9]",
    "write every N-th deposit step's contact problem (0: off)"};
const KeySpec deposit_layer_height{
    "deposit.layer_height",
    kNumber,
    "m",
    "0",
    "",
    ">= 0",
    "the placement grid falls in layers at most this tall, each once the one below is at rest "
    "(0: at once; docs/scaling.md)"};
const KeySpec sample_load{"sample.load",
                          kString,
                          "-",
                          "",
                          "none: deposit",
                          "a path",
                          "a deposited sample (sample.json) to load instead of depositing"};
const KeySpec overlap_correction{
    "solver.overlap_correction",
    kNumber,
    "1",
    "0",
    "",
    "[0, 1]",
    "fraction of a contact overlap beyond the slop removed per step (0: velocity-level law)"};
const KeySpec overlap_projection{
    "experimental.overlap_projection",
    kNumber,
    "1",
    "0",
    "",
    "[0, 1]",
    "fraction of a contact overlap beyond the slop at a step's end removed by moving the bodies, "
    "velocities untouched (0: off; docs/ensembles.md)",
    kExperimental};
const KeySpec substeps_after_capped{
    "experimental.substeps_after_capped",
    kInteger,
    "1",
    "1",
    "",
    "[1, 16]",
    "a loading step after one whose contact solve stopped at its cap is done as this many "
    "substeps of solver.dt / n (1: off; docs/ensembles.md)",
    kExperimental};
const KeySpec event_jump{"solver.event_jump",
                         kBoolean,
                         "-",
                         "false",
                         "",
                         "true | false",
                         "jump from fracture to fracture while the sample is quiet "
                         "(docs/event-jump.md)"};
const KeySpec deposit_glue_forces{
    "experimental.deposit_glue_forces",
    kBoolean,
    "-",
    "false",
    "",
    "true | false",
    "the unbreakable deposit computes the glue forces it skips (the same sample; twin tests)",
    kExperimental};
const KeySpec overlap_slop{"experimental.overlap_slop",
                           kNumber,
                           "m",
                           "1e-5",
                           "",
                           ">= 0",
                           "overlap left alone by the overlap correction",
                           kExperimental};
const KeySpec quiet_speed{"experimental.quiet_speed",
                          kNumber,
                          "m/s",
                          "1e-5",
                          "",
                          "> 0",
                          "event jump: every particle slower than this (figure event_jump)",
                          kExperimental};
const KeySpec quiet_window{"experimental.quiet_window",
                           kNumber,
                           "s",
                           "0.01",
                           "",
                           "> 0",
                           "event jump: quiet for this long (figure event_jump)",
                           kExperimental};
const KeySpec quiet_force_tolerance{
    "experimental.quiet_force_tolerance",
    kNumber,
    "1",
    "1e-3",
    "",
    "> 0",
    "event jump: interface forces change by less than this (relative) per step",
    kExperimental};
const KeySpec quiet_max_slip{
    "experimental.quiet_max_slip",
    kNumber,
    "m",
    "1e-6",
    "",
    "> 0",
    "event jump: the fastest body is frozen by at most this (figure event_jump)",
    kExperimental};
const KeySpec checkpoint_interval{
    "output.checkpoint_interval",
    kNumber,
    "s",
    "0",
    "",
    ">= 0",
    "between checkpoints for --resume (0: only when stopped; at most 1e8 steps)"};
const KeySpec stop_at_step{"output.stop_at_step",
                           kInteger,
                           "1",
                           "0",
                           "",
                           "[0, 2e9]",
                           "stop as a signal would after this loading step (0: never)"};

const KeySpec* const kOedometer[] = {&oedometer_kind,
                                     FRACTURE_GRAIN_KEYS,
                                     &box_width,
                                     &box_reference_grains,
                                     &box_placement,
                                     &box_gap_fraction,
                                     &box_floor_clearance,
                                     &box_placement_seed,
                                     &box_target_height,
                                     &box_wall_thickness,
                                     &platen_thickness,
                                     &platen_density,
                                     &platen_clearance,
                                     &platen_gap,
                                     &material_r,
                                     &material_sigma0,
                                     &material_sigma_f,
                                     &material_m,
                                     &material_eta,
                                     &oedometer_mu,
                                     &material_density,
                                     &material_thickness,
                                     &contact_friction,
                                     &loading_stress_rate,
                                     &loading_hold_stress,
                                     &loading_duration,
                                     &deposit_rest_speed,
                                     &deposit_rest_duration,
                                     &deposit_rest_fraction,
                                     &deposit_max_duration,
                                     &deposit_breakable,
                                     &deposit_tolerance,
                                     &deposit_max_iterations,
                                     &deposit_overlap_correction,
                                     &deposit_contact_problems_every,
                                     &deposit_layer_height,
                                     &sample_load,
                                     FRACTURE_CRUSHING_SOLVER_KEYS,
                                     &overlap_correction,
                                     &event_jump,
                                     &output_interval,
                                     &output_frame_interval,
                                     &output_pictures,
                                     &checkpoint_interval,
                                     &output_contact_problems_every,
                                     &output_contact_problems_max,
                                     &output_overlap_events,
                                     &stop_at_step,
                                     FRACTURE_CRUSHING_EXPERIMENTAL_KEYS,
                                     &deposit_glue_forces,
                                     &overlap_slop,
                                     &overlap_projection,
                                     &substeps_after_capped,
                                     &redetections,
                                     &quiet_speed,
                                     &quiet_window,
                                     &quiet_force_tolerance,
                                     &quiet_max_slip};

#undef FRACTURE_GRAIN_KEYS
#undef FRACTURE_CRUSHING_SOLVER_KEYS
#undef FRACTURE_CRUSHING_EXPERIMENTAL_KEYS

// --- removed and renamed --------------------------------------------------------------------
constexpr std::string_view kAnticipate =
    "contacts are always anticipated by the step's motion where it exceeds the anticipation "
    "distance (docs/solver.md)";
const RemovedKey kMotionRemoved[] = {{"solver.anticipate_motion", kAnticipate}};
const RemovedKey kCrushingRemoved[] = {
    {"solver.anticipate_motion", kAnticipate},
    {"solver.newton_selection_warm_start",
     "the selection always starts from the previous step's multipliers"},
    {"solver.newton_selection_flat_escape",
     "a flat dof of the selection always steps past its first kink"}};

const KindKeys kKinds[] = {
    {"interface", "one glued interface pulled or sheared (paper §3.1, Fig. 1)", kInterface, {}},
    {"pile", "2000 rigid polygons falling into a box: the solver benchmark", kPile, kMotionRemoved},
    {"grain_crush", "one meshed grain, or a column, between a floor and a platen", kGrainCrush,
     kCrushingRemoved},
    {"oedometer", "crushable grains in a box under a platen, ramp then hold (paper §3.2, Fig. 2)",
     kOedometer, kCrushingRemoved},
};

// old name -> new name: one name per quantity across the kinds, then the solver's experimental
// settings moved out of solver.*.
constexpr RenamedKey kRenamed[] = {
    {"grains.thickness", "material.thickness"},
    {"grains.density", "material.density"},
    {"grains.file", "grains.files"},
    {"solver.friction", "contact.friction"},
    {"pile.density", "material.density"},
    {"solver.norm", "experimental.norm"},
    {"solver.order", "experimental.order"},
    {"solver.nlgs_threads", "experimental.nlgs_threads"},
    {"solver.shuffle_seed", "experimental.shuffle_seed"},
    {"solver.relaxation", "experimental.relaxation"},
    {"solver.acceleration", "experimental.acceleration"},
    {"solver.fracture_policy", "experimental.fracture_policy"},
    {"solver.crack_forces", "experimental.crack_forces"},
    {"solver.overlap_slop", "experimental.overlap_slop"},
    {"solver.newton_tolerance", "experimental.newton_tolerance"},
    {"solver.newton_impulse_growth_limit", "experimental.newton_impulse_growth_limit"},
    {"solver.newton_selection_slack", "experimental.newton_selection_slack"},
    {"solver.newton_diverge_iterations", "experimental.newton_diverge_iterations"},
    {"solver.newton_max_iterations", "experimental.newton_max_iterations"},
    {"solver.newton_stall_iterations", "experimental.newton_stall_iterations"},
    {"solver.newton_selection_threshold_factor", "experimental.newton_selection_threshold_factor"},
    {"solver.newton_backoff_steps", "experimental.newton_backoff_steps"},
    {"solver.quiet_speed", "experimental.quiet_speed"},
    {"solver.quiet_window", "experimental.quiet_window"},
    {"solver.quiet_force_tolerance", "experimental.quiet_force_tolerance"},
    {"solver.quiet_max_slip", "experimental.quiet_max_slip"},
};

} // namespace

std::span<const KindKeys> scene_kinds_keys() {
  return kKinds;
}

std::span<const RenamedKey> renamed_keys() {
  return kRenamed;
}

} // namespace fracture::pipeline::detail
