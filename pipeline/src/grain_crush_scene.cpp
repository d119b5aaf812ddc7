// Scene kind `grain_crush` (issue 5): one meshed grain, or a column of a few, between a fixed
// floor and a loading platen driven by a ramp-and-hold stress, solved by the fragment-level
// solver (default) or the particle-level one, with the same bodies, interfaces and loading.
//
// Geometry. Outlines come from a WKT file (the first `grains.count` of it). Each is turned so
// that its longest edge lies flat at the bottom, centred on x = 0 and stacked from the floor
// (y = 0) upwards with `grains.gap` between grains; it is meshed in place (mesher/). The floor is
// a fixed box below y = 0; the platen is a dynamic box twice as wide as the widest grain, resting
// `platen.gap` above the top of the column, between two fixed guides 0.1 mm clear of its ends.
// Loading. sigma(t) = min(stress_rate t, hold_stress); the platen receives the downward force
// T = sigma e W (W: width of the widest grain, e: thickness, the paper's sigma = |T|/(e W)),
// evaluated at mid-step, plus its own weight compensated, so the column carries T alone.
// Outputs. series.csv: time, stress, strain eps = (y_platen(0) - y_platen(t)) / H (H: initial
// column height), broken fraction nu, fragments (connected components of intact interfaces),
// NLGS iterations and Quad. summary.json: first_fracture_time, final.{broken_fraction, strain,
// stress, time}, steps, wall_time_s, the stage profile and the options used.
#include "fracture/pipeline/scenes.hpp"

#include "scene_common.hpp"

#include "fracture/mesher/mesher.hpp"
#include "fracture/mesher/outline.hpp"
#include "fracture/output/atomic_file.hpp"
#include "fracture/output/json_file.hpp"
#include "fracture/output/csv_series.hpp"
#include "fracture/solver/fragment_world.hpp"
#include "fracture/solver/nscd.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>

namespace fracture::pipeline {
namespace {

struct CrushScene {
  std::filesystem::path shapes;   ///< WKT file
  int count = 1;                  ///< grains used, first of the file
  double particle_size = 0.0055;  ///< m
  std::uint64_t seed = 1;
  double density = 2600.0;        ///< kg/m^3
  double gap = 0.0;               ///< between stacked grains, m
  double platen_gap = 0.0;        ///< between the column and the platen, m
  law::Material material;
  double stress_rate = 0.0;       ///< Pa/s
  double hold_stress = 0.0;       ///< Pa
  double duration = 0.0;          ///< s
  std::string method = "fragment";
  solver::FragmentWorldOptions options; ///< .world serves the particle method too
  double compliance = 0.0;        ///< m^3/N, particle method only
  double output_interval = 0.0;   ///< s
};

int int_in(const SceneConfig& config, std::string_view key, std::int64_t fallback, std::int64_t lo,
           std::int64_t hi) {
  const std::int64_t v = config.integer_or(key, fallback);
  if (v < lo || v > hi) {
    config.fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

double positive(const SceneConfig& config, std::string_view key, double fallback, std::string_view unit) {
  const double v = config.number_or(key, fallback, unit);
  if (!(v > 0.0) || !std::isfinite(v)) config.fail(key, "expected > 0 " + std::string(unit));
  return v;
}

CrushScene read_scene(const SceneConfig& config) {
  CrushScene s;
  if (config.string_or("kind", "grain_crush") != "grain_crush") {
    config.fail("kind", "expected 'grain_crush'");
  }
  const std::filesystem::path file = config.string("grains.file");
  s.shapes = file.is_absolute() ? file : config.directory() / file;
  s.count = int_in(config, "grains.count", 1, 1, 100);
  s.particle_size = positive(config, "grains.particle_size", s.particle_size, "m");
  s.seed = static_cast<std::uint64_t>(int_in(config, "grains.seed", 1, 0, 1'000'000'000));
  s.density = positive(config, "grains.density", s.density, "kg/m^3");
  s.gap = config.number_or("grains.gap", s.gap, "m");
  if (!(s.gap >= 0.0)) config.fail("grains.gap", "expected >= 0 m");
  s.platen_gap = config.number_or("platen.gap", s.platen_gap, "m");
  if (!(s.platen_gap >= 0.0)) config.fail("platen.gap", "expected >= 0 m");

  s.material.sigma0 = config.number("material.sigma0", "Pa");
  s.material.r = config.number("material.r", "1");
  s.material.m = config.number_or("material.m", 1.0, "1");
  s.material.eta = config.number("material.eta", "s");
  s.material.mu = config.number_or("material.mu", 1.0, "1");

  s.stress_rate = positive(config, "loading.stress_rate", 1.0, "Pa/s");
  s.hold_stress = positive(config, "loading.hold_stress", 1.0, "Pa");
  s.duration = positive(config, "loading.duration", 1.0, "s");

  s.method = detail::read_solver_method(config);
  solver::WorldOptions& w = s.options.world;
  w.dt = positive(config, "solver.dt", 5e-4, "s");
  w.theta = config.number_or("solver.theta", w.theta, "1");
  w.gravity = {0.0, -config.number_or("solver.gravity", 9.81, "m/s^2")};
  w.thickness = positive(config, "grains.thickness", 1.0, "m");
  w.friction = config.number_or("contact.friction", 0.5, "1");
  w.nlgs.max_iterations = int_in(config, "solver.max_iterations", 500, 1, 100'000'000);
  w.nlgs.tolerance = positive(config, "solver.tolerance", 1e-4, "1");
  w.nlgs.check_every = int_in(config, "solver.check_every", 1, 1, 1'000'000);
  const std::string order = config.string_or("solver.order", "fixed");
  if (order != "fixed" && order != "shuffled") {
    config.fail("solver.order", "expected 'fixed' or 'shuffled', found '" + order + "'");
  }
  w.nlgs.order = order == "fixed" ? solver::RowOrder::fixed : solver::RowOrder::shuffled;
  w.nlgs.shuffle_seed = static_cast<std::uint64_t>(int_in(config, "solver.shuffle_seed", 1, 0, 1'000'000'000));
  detail::read_solver_policies(config, s.options);
  s.compliance = config.number_or("solver.compliance", 0.0, "m^3/N");
  if (!(s.compliance >= 0.0)) config.fail("solver.compliance", "expected >= 0 m^3/N");
  detail::check_compliance_method(config, s.compliance, s.method);
  s.output_interval = config.number_or("output.interval", 0.0, "s");
  if (!(s.output_interval >= 0.0)) config.fail("output.interval", "expected >= 0 s");
  detail::check_solver_setup(config, s.material, s.options, s.duration, "duration");
  return s;
}

// Outline turned so that its longest edge is horizontal and at the bottom, centred on x = 0,
// its lowest point at y = base.
mesher::Outline stand_on_longest_edge(const mesher::Outline& in, double base) {
  const std::vector<mesher::Point>& v = in.vertices;
  std::size_t longest = 0;
  double best = -1.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const mesher::Point& a = v[i];
    const mesher::Point& b = v[(i + 1) % v.size()];
    const double l = std::hypot(b.x - a.x, b.y - a.y);
    if (l > best) {
      best = l;
      longest = i;
    }
  }
  const mesher::Point a = v[longest], b = v[(longest + 1) % v.size()];
  // Counter-clockwise outline: the edge a -> b has the interior on its left; turning it to
  // point along +x puts the interior above it.
  const double angle = -std::atan2(b.y - a.y, b.x - a.x);
  const double c = std::cos(angle), s = std::sin(angle);
  mesher::Outline out = in;
  double min_x = 1e300, max_x = -1e300, min_y = 1e300;
  for (mesher::Point& p : out.vertices) {
    const double x = c * (p.x - a.x) - s * (p.y - a.y);
    const double y = s * (p.x - a.x) + c * (p.y - a.y);
    p = {x, y};
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
  }
  const double shift_x = -0.5 * (min_x + max_x);
  for (mesher::Point& p : out.vertices) p = {p.x + shift_x, p.y - min_y + base};
  return out;
}

struct Column {
  mesher::Assembly assembly;
  double height = 0.0;    ///< top of the highest grain, m
  double max_width = 0.0; ///< widest grain, m
};

Column build_column(const CrushScene& scene, const SceneConfig& config) {
  std::vector<mesher::Outline> outlines;
  try {
    outlines = mesher::read_outlines(scene.shapes);
  } catch (const std::exception& e) {
    config.fail("grains.file", e.what());
  }
  if (static_cast<int>(outlines.size()) < scene.count) {
    config.fail("grains.count", "the file holds " + std::to_string(outlines.size()) + " outlines, " +
                                    std::to_string(scene.count) + " requested");
  }
  Column col;
  std::vector<mesher::Outline> placed;
  double base = 0.0;
  for (int k = 0; k < scene.count; ++k) {
    mesher::Outline o = stand_on_longest_edge(outlines[static_cast<std::size_t>(k)], base);
    double top = base, min_x = 1e300, max_x = -1e300;
    for (const mesher::Point& p : o.vertices) {
      top = std::max(top, p.y);
      min_x = std::min(min_x, p.x);
      max_x = std::max(max_x, p.x);
    }
    col.max_width = std::max(col.max_width, max_x - min_x);
    col.height = top;
    base = top + scene.gap;
    placed.push_back(std::move(o));
  }
  mesher::MeshOptions mo;
  mo.particle_size = scene.particle_size;
  mo.thickness = scene.options.world.thickness;
  try {
    col.assembly = mesher::mesh_assembly(placed, mo, scene.seed);
  } catch (const std::exception& e) {
    config.fail("grains.particle_size", e.what());
  }
  return col;
}

struct Outcome {
  std::optional<double> first_fracture_time; ///< s
  double broken_fraction = 0.0;
  double strain = 0.0;
  double stress = 0.0;
  std::int64_t steps = 0;
  double wall_time = 0.0;
  double iterations_mean = 0.0;
  std::size_t fragments = 0;
  nlohmann::json profile;
  std::string state_hash;
};

// Connected components of particles through intact interfaces (the scene's own count, the
// same for both methods).
std::size_t count_fragments(std::size_t particles, std::span<const solver::GluedInterface> glue,
                            std::uint32_t first_particle) {
  std::size_t count = 0;
  detail::fragment_ids(particles, glue, first_particle, &count);
  return count;
}

// The same bodies, interfaces and loading for either solver (they share add_body,
// add_interface, set_applied_force, step, position, interfaces).
template <class W>
Outcome simulate(W& world, const CrushScene& scene, const Column& col, output::CsvSeries& series) {
  const solver::WorldOptions& w = scene.options.world;
  const double e = w.thickness;
  solver::BodyDef floor;
  floor.vertices = {{-col.max_width * 2.0, -0.02}, {col.max_width * 2.0, -0.02},
                    {col.max_width * 2.0, 0.0}, {-col.max_width * 2.0, 0.0}};
  floor.kind = solver::BodyKind::fixed;
  world.add_body(floor);
  const std::uint32_t first_particle = 1;
  for (const mesher::Particle& p : col.assembly.particles) {
    solver::BodyDef d;
    for (const mesher::Point& q : p.polygon) d.vertices.push_back({q.x, q.y});
    d.density = scene.density;
    world.add_body(d);
  }
  for (const mesher::Interface& f : col.assembly.interfaces) {
    solver::InterfaceDef d;
    d.body_a = first_particle + static_cast<std::uint32_t>(f.a);
    d.body_b = first_particle + static_cast<std::uint32_t>(f.b);
    d.point = {f.midpoint.x, f.midpoint.y};
    d.normal = {f.normal.x, f.normal.y};
    d.length = f.length;
    d.material = scene.material;
    d.compliance = scene.compliance;
    world.add_interface(d);
  }
  const double platen_bottom = col.height + scene.platen_gap;
  const double half = col.max_width;
  solver::BodyDef platen;
  platen.vertices = {{-half, platen_bottom}, {half, platen_bottom}, {half, platen_bottom + 0.02},
                     {-half, platen_bottom + 0.02}};
  platen.density = scene.density;
  const std::uint32_t platen_body = world.add_body(platen);
  // Guides: two fixed walls 20 um clear of the platen's ends keep it from toppling off a
  // grain's top vertex (a platen of thickness t tilts by at most 2 x clearance / t = 2e-3 rad).
  // They stand half a grain width away from the column, so only flying pieces touch them.
  for (double side : {-1.0, 1.0}) {
    const double inner = side * (half + 2e-5), outer = side * (half + 2e-5 + 0.01);
    solver::BodyDef guide;
    guide.vertices = {{std::min(inner, outer), 0.0}, {std::max(inner, outer), 0.0},
                      {std::max(inner, outer), platen_bottom + 0.08},
                      {std::min(inner, outer), platen_bottom + 0.08}};
    guide.kind = solver::BodyKind::fixed;
    world.add_body(guide);
  }
  const double platen_y0 = world.position(platen_body).y;
  const double platen_weight = world.mass(platen_body) * -w.gravity.y;
  const double interfaces = static_cast<double>(col.assembly.interfaces.size());

  auto stress_at = [&](double t) { return std::min(scene.stress_rate * t, scene.hold_stress); };
  Outcome out;
  double next_output = 0.0;
  std::size_t broken = 0;
  double iterations = 0.0;
  int last_iterations = 0;
  double last_quad = 0.0;
  auto record = [&](double t) {
    const double strain = (platen_y0 - world.position(platen_body).y) / platen_bottom;
    series.add_row({t, stress_at(t), strain, static_cast<double>(broken) / interfaces,
                    static_cast<double>(count_fragments(col.assembly.particles.size(),
                                                        world.interfaces(), first_particle)),
                    static_cast<double>(last_iterations), last_quad});
    next_output = t + scene.output_interval;
  };
  record(0.0);
  const auto total_steps = static_cast<std::int64_t>(std::ceil(scene.duration / w.dt - 1e-9));
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t n = 0; n < total_steps; ++n) {
    const double t_mid = world.time() + 0.5 * w.dt;
    const double force = stress_at(t_mid) * e * col.max_width;
    world.set_applied_force(platen_body, {0.0, -force + platen_weight}, 0.0);
    const auto report = world.step();
    iterations += report.solve.iterations;
    last_iterations = report.solve.iterations;
    last_quad = report.solve.quad;
    if (report.broken_this_step > 0 && !out.first_fracture_time) {
      // The law's fracture instant within the step (GluedInterface::fracture_time, seconds into
      // the step) of the earliest interface broken in it.
      double within = w.dt;
      for (const solver::GluedInterface& g : world.interfaces()) {
        if (!g.intact && g.broken_at_step == report.step) within = std::min(within, g.fracture_time);
      }
      out.first_fracture_time = world.time() - w.dt + within;
    }
    broken += report.broken_this_step;
    out.steps = n + 1;
    if (world.time() >= next_output - 1e-9 * w.dt || n + 1 == total_steps) record(world.time());
  }
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.broken_fraction = static_cast<double>(broken) / interfaces;
  out.strain = (platen_y0 - world.position(platen_body).y) / platen_bottom;
  out.stress = stress_at(world.time());
  out.iterations_mean = out.steps > 0 ? iterations / static_cast<double>(out.steps) : 0.0;
  out.fragments = count_fragments(col.assembly.particles.size(), world.interfaces(), first_particle);
  out.profile = detail::profile_json(world.total_profile());
  out.state_hash = std::to_string(world.state_hash());
  return out;
}

} // namespace

void run_grain_crush_scene(const SceneConfig& config, const RunContext& context) {
  const CrushScene scene = read_scene(config);
  const Column col = build_column(scene, config);
  output::CsvSeries series({{"time", "s"},
                            {"stress", "Pa"},
                            {"strain", "1"},
                            {"broken_fraction", "1"},
                            {"fragments", "1"},
                            {"iterations", "1"},
                            {"quad", "1"}});
  Outcome out;
  if (scene.method == "fragment") {
    solver::FragmentWorld world(scene.options);
    out = simulate(world, scene, col, series);
  } else {
    solver::World world(scene.options.world);
    out = simulate(world, scene, col, series);
  }

  nlohmann::json summary;
  summary["scene"] = config.file().string();
  summary["kind"] = "grain_crush";
  summary["method"] = scene.method;
  summary["grains"] = scene.count;
  summary["particles"] = col.assembly.particles.size();
  summary["interfaces"] = col.assembly.interfaces.size();
  summary["column_height_m"] = col.height;
  summary["grain_width_m"] = col.max_width;
  summary["dt_s"] = scene.options.world.dt;
  summary["steps"] = out.steps;
  summary["wall_time_s"] = out.wall_time;
  summary["steps_per_s"] = out.wall_time > 0.0 ? static_cast<double>(out.steps) / out.wall_time : 0.0;
  summary["iterations_mean"] = out.iterations_mean;
  summary["first_fracture_time"] =
      out.first_fracture_time ? nlohmann::json(*out.first_fracture_time) : nlohmann::json(nullptr);
  summary["final"] = {{"broken_fraction", out.broken_fraction},
                      {"strain", out.strain},
                      {"stress", out.stress},
                      {"fragments", out.fragments},
                      {"time", static_cast<double>(out.steps) * scene.options.world.dt}};
  summary["options"] = {{"fracture_policy", scene.options.fracture == solver::FracturePolicy::defer ? "defer" : "resolve"},
                        {"hinges", scene.options.hinges == solver::HingePolicy::joint ? "joint" : "rigid"},
                        {"max_iterations", scene.options.world.nlgs.max_iterations},
                        {"tolerance", scene.options.world.nlgs.tolerance},
                        {"compliance_m3_per_N", scene.compliance}};
  summary["profile"] = out.profile;
  summary["final_state_hash"] = out.state_hash;
  summary["units"] = {{"first_fracture_time", "s"}, {"final.broken_fraction", "1 (broken / initial interfaces)"},
                      {"final.strain", "1 (platen displacement / initial column height)"},
                      {"final.stress", "Pa (T / (e W))"}, {"wall_time_s", "s"}, {"dt_s", "s"}};
  series.write(context.out_dir / "series.csv");
  output::write_json_atomically(context.out_dir / "summary.json", summary);
  if (context.interactive) {
    std::cerr << "grain_crush (" << scene.method << "): " << out.steps << " steps in " << out.wall_time
              << " s, broken fraction " << out.broken_fraction << ", strain " << out.strain << '\n';
  }
}

} // namespace fracture::pipeline
