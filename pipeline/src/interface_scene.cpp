// Scene kind `interface` (paper §3.1): one glued interface between two particles, one of them
// held fixed, loaded in tension (F_N > 0, F_t = 0) or in shear (F_t > 0, F_N = 0) by a stress
// ramp, optionally held at a constant stress (creep). Writes summary.json (simulated next to
// analytic fracture point) and series.csv.
//
// The loading stress is s(t) = min(stress_rate t, hold_stress). Over a step [t, t + dt] the
// interface carries the step-average force S * mean(s) — the impulse over the step divided by
// dt, which is what the NSCD solver hands the damage law — and d is advanced with the chosen
// update. The effective stress ratio is x = s / sigma0 in tension and s / (mu sigma0) in shear.
#include "fracture/pipeline/scenes.hpp"

#include "fracture/output/atomic_file.hpp"
#include "fracture/output/csv_series.hpp"
#include "fracture/solver/interface_law.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>

namespace fracture::pipeline {
namespace {

struct InterfaceScene {
  law::Material material;
  double initial_damage = 0.0; ///< d0
  double area = 0.0;           ///< S, m^2
  bool shear = false;          ///< loading.mode
  double stress_rate = 0.0;    ///< Pa/s
  std::optional<double> hold_stress; ///< Pa
  double duration = 0.0;       ///< s
  double dt = 0.0;             ///< s
  law::DamageUpdate update = law::DamageUpdate::exact;
  double output_interval = 0.0; ///< s; 0 writes every step
  std::vector<std::string> warnings;
};

InterfaceScene read_scene(const SceneConfig& config) {
  InterfaceScene scene;
  if (config.string_or("kind", "interface") != "interface") config.fail("kind", "expected 'interface'");
  scene.material.sigma0 = config.number("material.sigma0", "Pa");
  scene.material.r = config.number("material.r", "1");
  scene.material.m = config.number("material.m", "1");
  scene.material.eta = config.number("material.eta", "s");
  scene.material.mu = config.number_or("material.mu", 1.0, "1");
  scene.initial_damage = config.number_or("interface.d0", 0.0, "1");
  scene.area = config.number("interface.area", "m^2");
  try {
    law::validate(scene.material, scene.area, scene.initial_damage);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(config.file().string() + ": " + e.what());
  }

  const std::string mode = config.string_or("loading.mode", "tension");
  if (mode != "tension" && mode != "shear") {
    config.fail("loading.mode", "expected 'tension' or 'shear', found '" + mode + "'");
  }
  scene.shear = mode == "shear";
  if (scene.shear && scene.material.mu == 0.0) {
    config.fail("material.mu", "shear loading needs mu > 0 (with mu = 0 any shear force breaks "
                               "the interface at once)");
  }
  scene.stress_rate = config.number("loading.stress_rate", "Pa/s");
  if (!(scene.stress_rate > 0.0)) config.fail("loading.stress_rate", "expected > 0 Pa/s");
  scene.hold_stress = config.optional_number("loading.hold_stress", "Pa");
  if (scene.hold_stress && !(*scene.hold_stress > 0.0)) {
    config.fail("loading.hold_stress", "expected > 0 Pa");
  }
  // Without a hold the ramp always breaks the interface by x = 1/r; with a hold, creep may
  // take long: by default run 100 eta/m past the start of the hold.
  const double ramp_end_time =
      scene.hold_stress ? *scene.hold_stress / scene.stress_rate
                        : scene.material.sigma0 / (scene.material.r * scene.stress_rate) *
                              (scene.shear ? scene.material.mu : 1.0);
  const double default_duration =
      scene.hold_stress ? ramp_end_time + 100.0 * scene.material.eta / scene.material.m
                        : 1.01 * ramp_end_time;
  scene.duration = config.number_or("loading.duration", default_duration, "s");
  if (!(scene.duration > 0.0)) config.fail("loading.duration", "expected > 0 s");

  scene.dt = config.number("solver.dt", "s");
  if (!(scene.dt > 0.0)) config.fail("solver.dt", "expected > 0 s");
  if (scene.duration / scene.dt > 1e9) {
    config.fail("solver.dt", "duration / dt exceeds 1e9 steps; choose a larger dt");
  }
  const std::string update = config.string_or("solver.damage_update", "exact");
  try {
    scene.update = law::parse_damage_update(update);
  } catch (const std::invalid_argument& e) {
    config.fail("solver.damage_update", e.what());
  }
  const law::StabilityCheck check = law::stability_check(scene.material, scene.dt, scene.update);
  if (check.level == law::StabilityCheck::Level::error) {
    config.fail("solver.dt", "damage update '" + update + "' refused: " + check.reason);
  }
  if (check.level == law::StabilityCheck::Level::warning) {
    scene.warnings.push_back("solver.dt: damage update '" + update + "': " + check.reason);
  }
  scene.output_interval = config.number_or("output.interval", 0.0, "s");
  if (scene.output_interval < 0.0) config.fail("output.interval", "expected >= 0 s");
  config.check_all_used();
  return scene;
}

// s(t) = min(rate t, hold), Pa.
double stress_at(const InterfaceScene& scene, double t) {
  const double ramp = scene.stress_rate * t;
  return scene.hold_stress ? std::min(ramp, *scene.hold_stress) : ramp;
}

// Mean of s over [t0, t1], Pa: exact for the piecewise-linear ramp-and-hold.
double mean_stress(const InterfaceScene& scene, double t0, double t1) {
  const double t_hold = scene.hold_stress ? *scene.hold_stress / scene.stress_rate
                                          : std::numeric_limits<double>::infinity();
  if (t1 <= t_hold) return 0.5 * scene.stress_rate * (t0 + t1);
  if (t0 >= t_hold) return *scene.hold_stress;
  const double ramp_part = 0.5 * scene.stress_rate * (t0 + t_hold) * (t_hold - t0);
  return (ramp_part + *scene.hold_stress * (t1 - t_hold)) / (t1 - t0);
}

law::Force force_for(const InterfaceScene& scene, double stress) {
  return scene.shear ? law::Force{0.0, stress * scene.area} : law::Force{stress * scene.area, 0.0};
}

double stress_ratio(const InterfaceScene& scene, double stress) {
  return stress / (scene.material.sigma0 * (scene.shear ? scene.material.mu : 1.0));
}

struct Outcome {
  bool fractured = false;
  double critical_damage = 0.0;
  double critical_stress_ratio = 0.0;
  double rupture_time = 0.0;
  std::int64_t steps = 0;
};

Outcome simulate(const InterfaceScene& scene, output::CsvSeries& series) {
  Outcome out;
  double damage = scene.initial_damage;
  double next_output = 0.0;
  auto record = [&](double t, double d, bool broken) {
    const double s = stress_at(scene, t);
    const law::Force f = force_for(scene, s);
    series.add_row({t, s, stress_ratio(scene, s), d,
                    broken ? 0.0 : law::damage_yield(scene.material, scene.area, f, d),
                    broken ? 0.0 : law::fracture_yield(scene.material, scene.area, f, d),
                    broken ? 1.0 : 0.0});
    next_output = t + scene.output_interval;
  };
  record(0.0, damage, false);
  const auto total_steps = static_cast<std::int64_t>(std::ceil(scene.duration / scene.dt - 1e-9));
  for (std::int64_t n = 0; n < total_steps; ++n) {
    const double t0 = static_cast<double>(n) * scene.dt;
    const double t1 = std::min(t0 + scene.dt, scene.duration);
    const law::Force force = force_for(scene, mean_stress(scene, t0, t1));
    const law::DamageStep step =
        law::update_damage(scene.material, scene.area, force, damage, t1 - t0, scene.update);
    out.steps = n + 1;
    if (step.fractured) {
      out.fractured = true;
      out.critical_damage = step.critical_damage;
      out.rupture_time = t0 + step.fracture_fraction * (t1 - t0);
      out.critical_stress_ratio = stress_ratio(scene, stress_at(scene, out.rupture_time));
      record(out.rupture_time, step.critical_damage, false); // last point of the evolution
      record(out.rupture_time, step.damage, true);          // the jump to 1/m
      return out;
    }
    damage = step.damage;
    if (t1 >= next_output - 1e-12 * scene.dt || n + 1 == total_steps) record(t1, damage, false);
  }
  return out;
}

nlohmann::json fracture_json(bool fractures, double damage, double ratio, double time) {
  nlohmann::json j;
  j["fractured"] = fractures;
  if (fractures) {
    j["critical_damage"] = damage;
    j["critical_stress_ratio"] = ratio;
    j["rupture_time"] = time;
  }
  return j;
}

} // namespace

void run_interface_scene(const SceneConfig& config, const RunContext& context) {
  const InterfaceScene scene = read_scene(config);
  for (const std::string& w : scene.warnings) std::cerr << "fracture: warning: " << w << '\n';

  output::CsvSeries series({{"time", "s"},
                            {"stress", "Pa"},
                            {"stress_ratio", "1"},
                            {"damage", "1"},
                            {"damage_yield", "N"},
                            {"fracture_yield", "N"},
                            {"broken", "1"}});
  const auto start = std::chrono::steady_clock::now();
  const Outcome sim = simulate(scene, series);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // Closed forms in terms of the effective stress (tension: sigma_N; shear: |tau|/mu).
  const double mu_factor = scene.shear ? scene.material.mu : 1.0;
  const law::AnalyticFracture exact =
      scene.hold_stress
          ? law::ramp_hold_fracture(scene.material, scene.stress_rate / mu_factor,
                                    *scene.hold_stress / mu_factor, scene.initial_damage)
          : law::ramp_fracture(scene.material, scene.stress_rate / mu_factor, scene.initial_damage);
  const bool analytic_within_run = exact.fractures && exact.rupture_time <= scene.duration;

  nlohmann::json summary;
  summary["scene"] = config.file().string();
  summary["kind"] = "interface";
  summary["loading_mode"] = scene.shear ? "shear" : "tension";
  summary["damage_update"] = std::string(law::to_string(scene.update));
  summary["dt_s"] = scene.dt;
  summary["m_dt_over_eta"] = scene.material.m * scene.dt / scene.material.eta;
  summary["steps"] = sim.steps;
  summary["wall_time_s"] = wall;
  summary["duration_s"] = scene.duration;
  summary["simulated"] =
      fracture_json(sim.fractured, sim.critical_damage, sim.critical_stress_ratio, sim.rupture_time);
  summary["analytic"] = fracture_json(analytic_within_run, exact.critical_damage,
                                      exact.critical_stress_ratio, exact.rupture_time);
  if (sim.fractured && analytic_within_run) {
    summary["error"] = {
        {"critical_damage_abs", std::abs(sim.critical_damage - exact.critical_damage)},
        {"critical_stress_ratio_rel", std::abs(sim.critical_stress_ratio / exact.critical_stress_ratio - 1.0)},
        {"rupture_time_rel", std::abs(sim.rupture_time / exact.rupture_time - 1.0)}};
  }
  summary["warnings"] = scene.warnings;
  summary["units"] = {{"rupture_time", "s"}, {"critical_damage", "1"},
                      {"critical_stress_ratio", "1 (effective stress / sigma0)"},
                      {"dt_s", "s"}, {"wall_time_s", "s"}};

  series.write(context.out_dir / "series.csv");
  output::write_file_atomically(context.out_dir / "summary.json", summary.dump(2) + "\n");
}

} // namespace fracture::pipeline
