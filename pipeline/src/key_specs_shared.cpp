// The key-table entries several scene kinds share (key_specs.hpp). Each default is the one the
// reader uses (scene_keys.cpp, grain_source.cpp, platen_loading.cpp), each range the one it
// checks: tests/pipeline/test_keys.cpp reads every key left out, set to its default and set just
// outside its range, and compares.
#include "key_specs.hpp"

namespace fracture::pipeline::detail::keys {
namespace {
constexpr KeyType kNumber = KeyType::number, kInteger = KeyType::integer,
                  kBoolean = KeyType::boolean, kString = KeyType::string,
                  kStrings = KeyType::strings;
constexpr KeyStatus kExperimental = KeyStatus::experimental;
} // namespace

// --- the interface law --------------------------------------------------------------------
const KeySpec material_r{"material.r",
                         kNumber,
                         "1",
                         "",
                         "required",
                         "(0, 1]",
                         "sigma0 / sigma_f: the damage threshold over the fracture threshold"};
const KeySpec material_sigma0{"material.sigma0",
                              kNumber,
                              "Pa",
                              "",
                              "this or material.sigma_f",
                              "> 0",
                              "damage yield stress (F0d = sigma0 S)"};
const KeySpec material_sigma_f{"material.sigma_f",
                               kNumber,
                               "Pa",
                               "",
                               "this or material.sigma0",
                               "> 0",
                               "fracture yield stress; sigma0 = r sigma_f"};
const KeySpec material_m{
    "material.m", kNumber, "1", "1", "", "> 0", "softening: damage lives in [0, 1/m]"};
const KeySpec material_eta{
    "material.eta", kNumber, "s", "", "required", "> 0", "characteristic time of damage growth"};
const KeySpec material_mu{"material.mu",
                          kNumber,
                          "1",
                          "1",
                          "",
                          ">= 0",
                          "friction of a broken interface (its shear yield is mu sigma0)"};

// --- bodies and contacts --------------------------------------------------------------------
const KeySpec material_thickness{"material.thickness",
                                 kNumber,
                                 "m",
                                 "1",
                                 "",
                                 "> 0",
                                 "out-of-plane thickness e (masses, interface areas, stress)"};
const KeySpec material_density{"material.density",
                               kNumber,
                               "kg/m^3",
                               "2600",
                               "",
                               "> 0",
                               "density of the grains (or polygons)"};
const KeySpec contact_friction{"contact.friction",
                               kNumber,
                               "1",
                               "0.5",
                               "",
                               ">= 0",
                               "Coulomb friction of every contact (grain-grain and grain-wall)"};

// --- time stepping --------------------------------------------------------------------------
const KeySpec solver_dt{
    "solver.dt", kNumber, "s", "5e-4", "", "> 0", "time step h (no longer than the loading)"};
const KeySpec solver_theta{"solver.theta",
                           kNumber,
                           "1",
                           "0.5",
                           "0.55 with compliant glue",
                           "[0.5, 1]",
                           "Moreau-Jean theta (docs/solver.md, \"Theta with compliant glue\")"};
const KeySpec solver_gravity{"solver.gravity",    kNumber, "m/s^2", "9.81", "", ">= 0",
                             "gravity, downwards"};

// --- NLGS -----------------------------------------------------------------------------------
const KeySpec solver_max_iterations{
    "solver.max_iterations", kInteger, "1", "500", "", "[1, 1e8]", "NLGS sweeps at most per step"};
const KeySpec solver_tolerance{"solver.tolerance",
                               kNumber,
                               "1",
                               "1e-4",
                               "",
                               "> 0",
                               "NLGS tolerance on its convergence norm (quad by default)"};
const KeySpec solver_check_every{"solver.check_every",
                                 kInteger,
                                 "1",
                                 "1",
                                 "",
                                 "[1, 1e6]",
                                 "NLGS tests its convergence every N sweeps"};
const KeySpec solver_skip_open_rows{
    "solver.skip_open_rows",
    kBoolean,
    "-",
    "false",
    "",
    "true | false",
    "NLGS skips open contact rows between its checks (pays with solver.check_every > 1)"};
const KeySpec nlgs_norm{"experimental.norm",
                        kString,
                        "-",
                        "\"quad\"",
                        "",
                        "\"quad\" | \"maxm\" | \"both\" | \"residual\"",
                        "NLGS convergence norm (residual: the natural map)",
                        kExperimental};
const KeySpec nlgs_order{
    "experimental.order",
    kString,
    "-",
    "\"fixed\"",
    "",
    "\"fixed\" | \"shuffled\" | \"partitioned\"",
    "NLGS row order (shuffled: a new permutation every sweep; figure fragment_failures)",
    kExperimental};
const KeySpec nlgs_threads{
    "experimental.nlgs_threads",
    kInteger,
    "1",
    "1",
    "",
    "[1, 256]",
    "threads of the partitioned order (experimental.order = \"partitioned\"; same bits)",
    kExperimental};
const KeySpec nlgs_shuffle_seed{
    "experimental.shuffle_seed",  kInteger,     "1", "1", "", "[0, 2^53]",
    "seed of the shuffled order", kExperimental};
const KeySpec nlgs_relaxation{"experimental.relaxation",
                              kNumber,
                              "1",
                              "1",
                              "",
                              "(0, 2)",
                              "NLGS over-relaxation omega (1: plain Gauss-Seidel)",
                              kExperimental};
const KeySpec nlgs_acceleration{
    "experimental.acceleration",
    kString,
    "-",
    "\"none\"",
    "",
    "\"none\" | \"nncg\"",
    "NLGS acceleration (nncg: needs relaxation 1, no row skipping, not partitioned)",
    kExperimental};

// --- method and policies --------------------------------------------------------------------
const KeySpec solver_method{"solver.method",
                            kString,
                            "-",
                            "\"fragment\"",
                            "",
                            "\"fragment\" | \"particle\"",
                            "fragments as rigid bodies (least-energy interface forces) or "
                            "every particle a body (docs/fragment-solver.md)"};
const KeySpec solver_damage_update{"solver.damage_update",
                                   kString,
                                   "-",
                                   "\"exact\"",
                                   "",
                                   "\"exact\" | \"explicit\" | \"implicit\"",
                                   "damage update over a step (docs/interface-law.md)"};
const KeySpec solver_hinges{
    "solver.hinges",
    kString,
    "-",
    "\"joint\"",
    "",
    "\"joint\" | \"rigid\"",
    "fragment method: a particle held by one interface is a joint, or carried rigidly"};
const KeySpec solver_force_threads{
    "solver.force_threads",
    kInteger,
    "1",
    "",
    "2, or 1 on a one-core machine",
    "[1, 256]",
    "threads of the fragment method's interface-force stage (same bits for any count)"};
const KeySpec solver_contact_solver{
    "solver.contact_solver",
    kString,
    "-",
    "\"nlgs\"",
    "",
    "\"nlgs\" | \"newton\"",
    "contact solver: NLGS, or Newton with least-energy impulses (falls back to NLGS)"};
const KeySpec solver_compliance{"solver.compliance",
                                kNumber,
                                "m^3/N",
                                "0",
                                "",
                                ">= 0",
                                "glue compliance c (particle method only; jump = c F / S)"};
const KeySpec fracture_policy{
    "experimental.fracture_policy",
    kString,
    "-",
    "\"defer\"",
    "",
    "\"defer\" | \"resolve\"",
    "fragment method: the breaks of a step wait for the next, or re-solve within it (figure "
    "fragment_failures)",
    kExperimental};
const KeySpec crack_forces{"experimental.crack_forces",
                           kString,
                           "-",
                           "\"coulomb\"",
                           "",
                           "\"coulomb\" | \"opening\"",
                           "fragment method: closed cracks in their Coulomb cones, or the "
                           "opening rule they replaced (figure crack_rules compares them)",
                           kExperimental};
const KeySpec gap_closure{"experimental.gap_closure",
                          kString,
                          "-",
                          "\"end_of_step\"",
                          "",
                          "\"end_of_step\" | \"next_prediction\"",
                          "where an open contact gap may close: by the end of the step (its "
                          "landing overlaps the next prediction by the gap at theta = 1/2) or by "
                          "the next step's prediction (docs/solver.md)",
                          kExperimental};
const KeySpec redetections{
    "experimental.redetections",
    kInteger,
    "1",
    "0",
    "",
    "[0, 8]",
    "detections a loading step may add after its solve when a particle's solved motion outruns "
    "its reach by a tenth of solver.anticipation_distance (0: off; docs/solver.md)",
    kExperimental};
const KeySpec newton_tolerance{
    "experimental.newton_tolerance",        kNumber,      "1", "1e-8", "", "> 0",
    "Newton's target natural-map residual", kExperimental};
const KeySpec newton_impulse_growth_limit{
    "experimental.newton_impulse_growth_limit",
    kNumber,
    "1",
    "100",
    "",
    "(1, 1e300]",
    "a Newton answer with impulses beyond this x the start's falls back (1e300: no guard)",
    kExperimental};
const KeySpec newton_selection_slack{
    "experimental.newton_selection_slack",
    kNumber,
    "1",
    "2",
    "",
    "[1, 1e6]",
    "the least-energy selection is kept up to this x experimental.newton_tolerance",
    kExperimental};
const KeySpec newton_diverge_iterations{
    "experimental.newton_diverge_iterations",
    kInteger,
    "1",
    "0",
    "",
    "[0, 1e6]",
    "Newton gives up when still above its start's residual after N iterations (0: never)",
    kExperimental};
const KeySpec newton_max_iterations{"experimental.newton_max_iterations",
                                    kInteger,
                                    "1",
                                    "60",
                                    "",
                                    "[1, 1e6]",
                                    "Newton iterations at most before the NLGS fallback",
                                    kExperimental};
const KeySpec newton_stall_iterations{
    "experimental.newton_stall_iterations",
    kInteger,
    "1",
    "12",
    "",
    "[1, 1e6]",
    "Newton gives up when its residual has not halved within N iterations",
    kExperimental};
const KeySpec newton_selection_threshold_factor{
    "experimental.newton_selection_threshold_factor",
    kNumber,
    "1",
    "30",
    "",
    "[0, 1e6]",
    "the selection classifies rows at min(1e-6, max(this x stage 1's residual, 1e-12)); 0: "
    "1e-6 (figure selection_threshold)",
    kExperimental};
const KeySpec newton_backoff_steps{
    "experimental.newton_backoff_steps",
    kInteger,
    "1",
    "64",
    "",
    "[0, 1e6]",
    "after k failed Newton attempts the next min(2^(k-1), N) steps go to NLGS (0: off; figure "
    "branch_solvers)",
    kExperimental};

// --- grains ---------------------------------------------------------------------------------
const KeySpec grains_files{"grains.files",
                           kStrings,
                           "-",
                           "",
                           "one of files, glob, generate",
                           "a path or a list",
                           "WKT outline files, relative to the scene file"};
const KeySpec grains_glob{"grains.glob",
                          kString,
                          "-",
                          "",
                          "one of files, glob, generate",
                          "a pattern",
                          "WKT files matching one pattern ('*', '?' in the name)"};
const KeySpec grains_generate{"grains.generate",
                              kBoolean,
                              "-",
                              "false",
                              "",
                              "true | false",
                              "rock-like outlines drawn as by `fracture shapes generate`"};
const KeySpec grains_count{
    "grains.count", kInteger, "1", "", "all (75 generated)", "[1, 1e5]", "the first N outlines"};
const KeySpec grains_extend{
    "grains.extend",
    kBoolean,
    "-",
    "false",
    "",
    "true | false",
    "beyond the files' outlines, grains.count is made up by the generator that wrote them "
    "(docs/scaling.md)"};
const KeySpec grains_diameter_min{"grains.diameter_min",         kNumber, "m", "0.05", "", "> 0",
                                  "generated: smallest diameter"};
const KeySpec grains_diameter_max{"grains.diameter_max",        kNumber, "m", "0.06", "", "> 0",
                                  "generated: largest diameter"};
const KeySpec grains_vertices_min{"grains.vertices_min",       kInteger, "1", "5", "", "[3, 1000]",
                                  "generated: fewest vertices"};
const KeySpec grains_vertices_max{"grains.vertices_max",     kInteger, "1", "6", "", "[3, 1000]",
                                  "generated: most vertices"};
const KeySpec grains_area_min{
    "grains.area_min", kNumber, "m^2", "0", "", ">= 0", "generated: smallest area (0: no bound)"};
const KeySpec grains_area_max{
    "grains.area_max", kNumber, "m^2", "0", "", ">= 0", "generated: largest area (0: no bound)"};
const KeySpec grains_concavity{"grains.concavity",
                               kNumber,
                               "1",
                               "0",
                               "",
                               "[0, 1]",
                               "generated: dented, non-convex outlines of the same areas (0: "
                               "convex; docs/mesher.md)"};
const KeySpec grains_seed{
    "grains.seed", kInteger, "1", "1", "", "[0, 2^53]", "generated: seed of the outline generator"};
const KeySpec grains_particle_size{"grains.particle_size",
                                   kNumber,
                                   "m",
                                   "0.0055",
                                   "",
                                   "> 0",
                                   "target particle equivalent diameter (below the grains')"};
const KeySpec grains_mesh_seed{
    "grains.mesh_seed", kInteger, "1", "1", "", "[0, 2^53]", "Poisson-disk seed of the mesher"};

// --- loading --------------------------------------------------------------------------------
const KeySpec loading_stress_rate{"loading.stress_rate",
                                  kNumber,
                                  "Pa/s",
                                  "",
                                  "required",
                                  "> 0",
                                  "ramp of the stress sigma = |T| / (e W)"};
const KeySpec loading_hold_stress{
    "loading.hold_stress", kNumber, "Pa", "", "required", "> 0", "the stress held after the ramp"};
const KeySpec loading_duration{"loading.duration", kNumber, "s",           "",
                               "required",         "> 0",   "loading time"};
const KeySpec platen_gap{"platen.gap",
                         kNumber,
                         "m",
                         "1e-4",
                         "",
                         ">= 0",
                         "gap between the sample's top and the platen at the start"};

// --- outputs --------------------------------------------------------------------------------
const KeySpec output_interval{"output.interval",
                              kNumber,
                              "s",
                              "0",
                              "",
                              ">= 0",
                              "between series rows (0: every step; at most 1e8 steps)"};
const KeySpec output_frame_interval{
    "output.frame_interval",
    kNumber,
    "s",
    "0",
    "",
    ">= 0",
    "between VTK frames (0: the first and the last only; at most 1e8 steps)"};
const KeySpec output_pictures{"output.pictures",
                              kBoolean,
                              "-",
                              "true",
                              "",
                              "true | false",
                              "PNG pictures of the first and the last frame"};
const KeySpec output_contact_problems_every{
    "output.contact_problems_every",
    kInteger,
    "1",
    "0",
    "",
    "[0, 2e9]",
    "write every N-th step's contact problem (FCLib, contact_problems/; 0: off)"};
const KeySpec output_overlap_events{
    "output.overlap_events",
    kBoolean,
    "-",
    "false",
    "",
    "true | false",
    "overlap_events.csv: each overlap deeper than 1 % of the mean particle diameter that grew by "
    "as much in one step, and where it came from (landing, deepening, appeared, "
    "broken_interface; docs/ensembles.md)"};
const KeySpec output_contact_problems_max{
    "output.contact_problems_max",     kInteger, "1", "20", "", "[1, 1e5]",
    "contact problems written at most"};

} // namespace fracture::pipeline::detail::keys
