#include "scene_keys.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

namespace fracture::pipeline::detail {
namespace {
constexpr double kMaxSteps = 1e8; // steps of one run, at most
} // namespace

std::string_view to_string(SolverMethod method) {
  switch (method) {
  case SolverMethod::fragment:
    return "fragment";
  case SolverMethod::particle:
    return "particle";
  case SolverMethod::law:
    return "law";
  }
  return "?";
}

SolverMethod read_solver_method(const SceneConfig& config, bool law_allowed) {
  const std::string method =
      law_allowed ? config.choice_or("solver.method", "fragment", {"fragment", "particle", "law"})
                  : config.choice_or("solver.method", "fragment", {"fragment", "particle"});
  if (method == "particle") return SolverMethod::particle;
  if (method == "law") return SolverMethod::law;
  return SolverMethod::fragment;
}

law::Material read_material(const SceneConfig& config) {
  // Each value is checked at the key that set it (the law's own check would name only the
  // parameter, law::validate).
  law::Material m;
  m.r = config.number("material.r", "1");
  if (config.has("material.r") && !(m.r > 0.0 && m.r <= 1.0)) {
    std::ostringstream got;
    got.precision(17);
    got << m.r;
    config.defer_fail("material.r",
                      "expected a value in (0, 1] (sigma0 / sigma_f), got " + got.str());
  }
  const std::optional<double> sigma0 = config.optional_positive("material.sigma0", "Pa");
  const std::optional<double> sigma_f = config.optional_positive("material.sigma_f", "Pa");
  if (sigma0.has_value() == sigma_f.has_value()) {
    config.defer_fail(sigma0 ? "material.sigma_f" : "material.sigma0",
                      sigma0 ? "give exactly one of material.sigma0 (damage threshold) and "
                               "material.sigma_f (fracture threshold, sigma0 = r sigma_f)"
                             : "missing: give one of material.sigma0 (damage threshold, Pa) and "
                               "material.sigma_f (fracture threshold, Pa; sigma0 = r sigma_f)");
  }
  m.sigma0 = sigma0 ? *sigma0 : sigma_f ? m.r * *sigma_f : 1.0; // 1.0: a placeholder, reported
  config.set_value_used("material.sigma0", m.sigma0);
  // sigma_f = sigma0 / r is written into summary.json and sets the fracture threshold: finite.
  if ((sigma0 || sigma_f) && m.r > 0.0 && m.r <= 1.0 && !std::isfinite(m.sigma0 / m.r)) {
    std::ostringstream got;
    got << m.sigma0 << " Pa / r = " << m.r;
    config.defer_fail(sigma0 ? "material.sigma0" : "material.sigma_f",
                      "sigma_f = sigma0 / r overflows (" + got.str() + "): out of range");
  }
  m.m = config.positive_or("material.m", 1.0, "1");
  m.eta = config.positive("material.eta", "s");
  m.mu = config.non_negative_or("material.mu", 1.0, "1");
  return m;
}

double read_bodies(const SceneConfig& config, solver::WorldOptions& world) {
  world.thickness = config.positive_or("material.thickness", kDefaultThickness, "m");
  world.friction = config.non_negative_or("contact.friction", kDefaultFriction, "1");
  return config.positive_or("material.density", kDefaultDensity, "kg/m^3");
}

void read_time_stepping(const SceneConfig& config, solver::WorldOptions& world) {
  world.dt = config.positive_or("solver.dt", kDefaultDt, "s");
  // [0.5, 1]: solver::validate's range, named here at the key (theta < 0.5 makes energy).
  world.theta = config.number_in_or("solver.theta", world.theta, 0.5, 1.0, "1");
  world.gravity = {0.0, -config.non_negative_or("solver.gravity", kDefaultGravity, "m/s^2")};
}

void read_nlgs(const SceneConfig& config, solver::NlgsOptions& nlgs) {
  const solver::NlgsOptions defaults;
  nlgs.max_iterations = static_cast<int>(
      config.integer_in_or("solver.max_iterations", defaults.max_iterations, 1, 100'000'000));
  nlgs.tolerance = config.positive_or("solver.tolerance", defaults.tolerance, "1");
  nlgs.check_every = static_cast<int>(
      config.integer_in_or("solver.check_every", defaults.check_every, 1, 1'000'000));
  const std::string norm =
      config.choice_or("experimental.norm", "quad", {"quad", "maxm", "both", "residual"});
  nlgs.norm = norm == "quad"       ? solver::ConvergenceNorm::quad
              : norm == "maxm"     ? solver::ConvergenceNorm::maxm
              : norm == "residual" ? solver::ConvergenceNorm::residual
                                   : solver::ConvergenceNorm::both;
  const std::string order =
      config.choice_or("experimental.order", "fixed", {"fixed", "shuffled", "partitioned"});
  nlgs.order = order == "fixed"      ? solver::RowOrder::fixed
               : order == "shuffled" ? solver::RowOrder::shuffled
                                     : solver::RowOrder::partitioned;
  // Threads of the partitioned order (its bits do not depend on them). Measured on the collapsed
  // paper sample's 12.7k-contact problems: 1.4x on two idle cores, 2x slower with the other
  // core busy (docs/solver.md, "Two cores"), hence 1.
  nlgs.threads =
      static_cast<int>(config.integer_in_or("experimental.nlgs_threads", defaults.threads, 1, 256));
  if (nlgs.threads > 1 && nlgs.order != solver::RowOrder::partitioned) {
    config.fail("experimental.nlgs_threads", "runs only the partitioned order "
                                             "(experimental.order = \"partitioned\"), got "
                                             "experimental.order = \"" +
                                                 order + "\"");
  }
  nlgs.shuffle_seed = config.seed_or("experimental.shuffle_seed", defaults.shuffle_seed);
  nlgs.relaxation = config.number_or("experimental.relaxation", defaults.relaxation, "1");
  const std::string acceleration =
      config.choice_or("experimental.acceleration", "none", {"none", "nncg"});
  nlgs.acceleration = solver::parse_acceleration(acceleration); // a choice checked above
  nlgs.skip_open_rows = config.boolean_or("solver.skip_open_rows", defaults.skip_open_rows);
  if (!(nlgs.relaxation > 0.0 && nlgs.relaxation < 2.0)) {
    config.fail("experimental.relaxation",
                "expected a number in (0, 2), got " + std::to_string(nlgs.relaxation));
  }
  // The combinations solver::validate refuses (measured to stall, docs/solver.md).
  if (nlgs.acceleration == solver::Acceleration::nncg && nlgs.relaxation != 1.0) {
    config.fail("experimental.acceleration", "\"nncg\" needs experimental.relaxation = 1, got " +
                                                 std::to_string(nlgs.relaxation));
  }
  if (nlgs.acceleration == solver::Acceleration::nncg && nlgs.skip_open_rows) {
    config.fail("solver.skip_open_rows",
                "cannot be combined with experimental.acceleration = \"nncg\"");
  }
  if (nlgs.order == solver::RowOrder::partitioned && nlgs.skip_open_rows) {
    config.fail("solver.skip_open_rows",
                "is not implemented for experimental.order = \"partitioned\"");
  }
  if (nlgs.order == solver::RowOrder::partitioned &&
      nlgs.acceleration == solver::Acceleration::nncg) {
    config.fail("experimental.acceleration",
                "\"nncg\" needs experimental.order \"fixed\" or \"shuffled\"");
  }
}

int default_force_threads() {
  return std::thread::hardware_concurrency() >= 2 ? 2 : 1;
}

void read_solver_policies(const SceneConfig& config, solver::FragmentWorldOptions& options) {
  // The choices are the solver's names: parsing a name checked here cannot fail.
  options.world.damage_update = law::parse_damage_update(
      config.choice_or("solver.damage_update", "exact", {"exact", "explicit", "implicit"}));
  options.fracture = solver::parse_fracture_policy(
      config.choice_or("experimental.fracture_policy", "defer", {"defer", "resolve"}));
  options.hinges =
      solver::parse_hinge_policy(config.choice_or("solver.hinges", "joint", {"joint", "rigid"}));
  options.cracks = solver::parse_crack_forces(
      config.choice_or("experimental.crack_forces", "coulomb", {"coulomb", "opening"}));
  options.world.gap_closure = solver::parse_gap_closure(config.choice_or(
      "experimental.gap_closure", "end_of_step", {"end_of_step", "next_prediction"}));
  // Two threads by default where the machine has two cores (one where it has one): the results
  // are the same bits for any count, and since the pool's waiting threads sleep a second one
  // did not lose with one or two other jobs on the two cores (docs/fragment-solver.md,
  // "Threads"; the busy-waiting OpenMP team it replaced made runs 5x slower there).
  options.force_threads = static_cast<int>(
      config.integer_in_or("solver.force_threads", default_force_threads(), 1, 256));
  // Stage 6's contact solver: NLGS (the default) or the Newton solver with least-energy
  // impulses, which falls back to NLGS (same NLGS keys) where it does not converge.
  options.world.contact_solver = solver::parse_contact_solver(
      config.choice_or("solver.contact_solver", "nlgs", {"nlgs", "newton"}));
  solver::NewtonContactOptions& newton = options.world.newton;
  newton.tolerance = config.positive_or("experimental.newton_tolerance", newton.tolerance, "1");
  // Above 1 (an answer may outgrow its start); 1e300 leaves Newton's answers unguarded (to
  // reproduce the failure the guard prevents: tests/pipeline/test_box_escape.cpp).
  newton.impulse_growth_limit =
      config.number_in_or("experimental.newton_impulse_growth_limit", newton.impulse_growth_limit,
                          1.0 + 1e-9, 1e300, "1");
  newton.selection_slack = config.number_in_or("experimental.newton_selection_slack",
                                               newton.selection_slack, 1.0, 1e6, "1");
  // Iterations after which Newton gives up if its residual is still above the start's (0: never).
  newton.diverge_iterations = static_cast<int>(config.integer_in_or(
      "experimental.newton_diverge_iterations", newton.diverge_iterations, 0, 1000000));
  // Cap on Newton iterations, and the stall rule (give up when the residual has not halved in
  // that many iterations): what a failed attempt may cost before the NLGS fallback.
  newton.max_iterations = static_cast<int>(config.integer_in_or(
      "experimental.newton_max_iterations", newton.max_iterations, 1, 1000000));
  newton.stall_iterations = static_cast<int>(config.integer_in_or(
      "experimental.newton_stall_iterations", newton.stall_iterations, 1, 1000000));
  // The least-energy selection's classification threshold follows stage 1's residual by this
  // factor (0: the fixed threshold alone; docs/solver.md, "The selection in the hold").
  newton.selection_threshold_factor =
      config.number_in_or("experimental.newton_selection_threshold_factor",
                          newton.selection_threshold_factor, 0.0, 1e6, "1");
  // Backoff after failed attempts: up to this many solves go straight to NLGS (0: off).
  options.world.newton_backoff_steps = static_cast<int>(config.integer_in_or(
      "experimental.newton_backoff_steps", options.world.newton_backoff_steps, 0, 1000000));
}

double read_compliance(const SceneConfig& config, SolverMethod method,
                       solver::WorldOptions& world) {
  const double compliance = config.non_negative_or("solver.compliance", 0.0, "m^3/N");
  if (compliance > 0.0 && method == SolverMethod::fragment) {
    config.fail("solver.compliance", "the fragment method has rigid interfaces by construction; "
                                     "glue compliance is a particle-method option");
  }
  if (compliance > 0.0 && !config.has("solver.theta")) {
    world.theta = kCompliantGlueTheta;
    config.set_value_used("solver.theta", world.theta);
  }
  return compliance;
}

double read_interval(const SceneConfig& config, std::string_view key, double dt) {
  const double interval = config.non_negative_or(key, 0.0, "s");
  if (interval / dt > kMaxSteps) {
    config.fail(key, "an interval of " + std::to_string(interval) +
                         " s is more than 1e8 steps of solver.dt (" + std::to_string(dt) +
                         " s), longer than any run: give at most the run's duration (0: the "
                         "default)");
  }
  return interval;
}

FrameOutput read_frame_output(const SceneConfig& config, double dt) {
  FrameOutput f;
  f.frame_interval = read_interval(config, "output.frame_interval", dt);
  f.pictures = config.boolean_or("output.pictures", f.pictures);
  return f;
}

void check_solver_setup(const SceneConfig& config, const law::Material& material,
                        const solver::FragmentWorldOptions& options, double duration,
                        std::string_view duration_key) {
  config.check_all_used();
  try {
    law::validate(material, 1.0, 0.0);
    solver::validate(options);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(config.file().string() + ": " + e.what());
  }
  const solver::WorldOptions& w = options.world;
  const law::StabilityCheck check = law::stability_check(material, w.dt, w.damage_update);
  if (check.level == law::StabilityCheck::Level::error) {
    config.fail("solver.dt", "damage update refused: " + check.reason);
  }
  if (w.dt > duration * (1.0 + 1e-12)) {
    config.fail("solver.dt", "dt = " + std::to_string(w.dt) + " s is longer than " +
                                 std::string(duration_key) + " (" + std::to_string(duration) +
                                 " s): the run would take at most one step and end past it");
  }
  if (duration / w.dt > kMaxSteps) {
    config.fail("solver.dt", std::string(duration_key) + " / dt exceeds 1e8 steps");
  }
}

} // namespace fracture::pipeline::detail
