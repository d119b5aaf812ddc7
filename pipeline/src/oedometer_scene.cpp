// Scene kind `oedometer` (paper §3.2, Fig. 2; issue 6): crushable grains in a rigid box under
// a rigid top platen loaded by a ramp then a constant force; the creep of the sample as grains
// break. The stages, the sample file and the replay checkpoints are described in
// fracture/pipeline/oedometer.hpp; the keys and their units in docs/oedometer.md.
//
// Bodies of the loading world, by index: 0 floor, 1 left wall, 2 right wall (all fixed),
// 3 .. 3 + n - 1 the particles, then the platen (dynamic, its weight compensated by an upward
// force so that the sample carries T alone). The platen is a box W - 2 c wide (c =
// platen.clearance) and t thick resting on the sample's highest point. The side walls keep it
// level: it can turn only until a corner meets a wall, by about 2 c / t rad when t^2 / (2 W) >> 2 c
// (a thin platen can turn much further: at t = 0.02 m, W = 0.2 m, c = 0.5 mm it tilted by 0.19
// rad). The default t = W / 4 and c = 0.1 mm bound the tilt near 2e-4 / (W / 4) rad, so no
// rotation lock is needed; summary.json reports final.platen_angle. Loading: sigma(t) = min(stress_rate t,
// hold_stress) evaluated at mid-step; T = sigma e W downwards on the platen (paper: sigma =
// |T| / (e W)). Strain eps = |U| / H with U the platen's displacement and H the settled height.
// nu = interfaces broken since the start of loading / interfaces intact at its start.
//
// The time loop is written once, as a template over the solver (World or FragmentWorld share
// add_body, add_interface, set_applied_force, step, the per-body state and interfaces()).
#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/run_control.hpp"
#include "fracture/pipeline/sample_preparation.hpp"
#include "fracture/pipeline/scenes.hpp"

#include "scene_common.hpp"

#include "fracture/mesher/mesher.hpp"
#include "fracture/mesher/outline.hpp"
#include "fracture/mesher/outline_generator.hpp"
#include "fracture/mesher/input_file.hpp"
#include "fracture/output/assembly_frames.hpp"
#include "fracture/output/atomic_file.hpp"
#include "fracture/output/json_file.hpp"
#include "fracture/output/csv_series.hpp"
#include "fracture/solver/fragment_world.hpp"
#include "fracture/solver/nscd.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

namespace fracture::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr std::uint32_t kFloor = 0, kLeftWall = 1, kRightWall = 2, kFirstParticle = 3;

struct OedometerScene {
  // grains
  std::vector<std::filesystem::path> shape_files; ///< empty when generated
  bool generated = false;
  mesher::OutlineGeneratorOptions generator;
  int count = 0;                 ///< grains used (0: all of the files)
  double particle_size = 0.0055; ///< m
  std::uint64_t mesh_seed = 1;
  // box
  PlacementOptions placement;
  double target_height = 0.0;    ///< m, 0 = none (reported against the settled height)
  double wall_thickness = 0.05;  ///< m
  double platen_thickness = 0.0; ///< m (0: a quarter of the box width)
  double platen_density = 2600.0; ///< kg/m^3
  double platen_clearance = 1e-4; ///< m, each side
  double platen_gap = 1e-4;      ///< m, above the sample's highest point
  // material
  law::Material material;
  double density = 2600.0;       ///< kg/m^3
  double compliance = 0.0;       ///< m^3/N, particle method only
  // loading
  double stress_rate = 0.0;      ///< Pa/s
  double hold_stress = 0.0;      ///< Pa
  double duration = 0.0;         ///< s of loading
  // deposit
  double rest_speed = 1e-3;      ///< m/s
  double rest_duration = 0.05;   ///< s
  double max_deposit = 5.0;      ///< s
  bool deposit_breakable = false; ///< interfaces may break during the deposit
  double deposit_tolerance = 1e-4; ///< NLGS tolerance of the deposit (it only prepares a packing)
  int deposit_max_iterations = 200;
  std::filesystem::path sample_file; ///< load this sample instead of depositing (empty: deposit)
  // solver
  std::string method = "fragment";
  solver::FragmentWorldOptions options; ///< .world serves the particle method too
  // output
  double output_interval = 0.0;  ///< s between series rows (0: every step)
  double frame_interval = 0.0;   ///< s between VTK frames (0: none but first and last)
  double checkpoint_interval = 0.0; ///< s between checkpoints (0: only on stop)
  bool pictures = true;          ///< PNG pictures through studies/oedometer_pictures.py
  std::int64_t stop_at_step = 0; ///< tests: act as if SIGINT came after this loading step (0: no)
};

int int_in(const SceneConfig& config, std::string_view key, std::int64_t fallback, std::int64_t lo,
           std::int64_t hi) {
  const std::int64_t v = config.integer_or(key, fallback);
  if (v < lo || v > hi) {
    config.fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                         "], found " + std::to_string(v));
  }
  return static_cast<int>(v);
}

double positive(const SceneConfig& config, std::string_view key, double fallback,
                std::string_view unit) {
  const double v = config.number_or(key, fallback, unit);
  if (!(v > 0.0)) config.fail(key, "expected > 0 " + std::string(unit) + ", found " + std::to_string(v));
  return v;
}

double non_negative(const SceneConfig& config, std::string_view key, double fallback,
                    std::string_view unit) {
  const double v = config.number_or(key, fallback, unit);
  if (!(v >= 0.0)) config.fail(key, "expected >= 0 " + std::string(unit) + ", found " + std::to_string(v));
  return v;
}

std::filesystem::path resolve(const SceneConfig& config, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : config.directory() / path;
}

OedometerScene read_scene(const SceneConfig& config) {
  OedometerScene s;
  if (config.string_or("kind", "oedometer") != "oedometer") config.fail("kind", "expected 'oedometer'");
  // --- grains: files, a glob, or generated -----------------------------------------------
  const bool has_files = config.has("grains.files"), has_glob = config.has("grains.glob");
  s.generated = config.boolean_or("grains.generate", false);
  if (int(has_files) + int(has_glob) + int(s.generated) != 1) {
    config.fail(has_files ? "grains.files" : has_glob ? "grains.glob" : "grains.generate",
                "give exactly one of grains.files (a list of WKT files), grains.glob (a pattern) "
                "or grains.generate = true");
  }
  if (has_files) {
    for (const std::string& f : config.string_list_or("grains.files", {})) {
      s.shape_files.push_back(resolve(config, f));
    }
    if (s.shape_files.empty()) config.fail("grains.files", "the list is empty");
  } else if (has_glob) {
    const std::filesystem::path pattern = resolve(config, config.string("grains.glob"));
    try {
      s.shape_files = glob_files(pattern);
    } catch (const std::exception& e) {
      config.fail("grains.glob", e.what());
    }
    if (s.shape_files.empty()) config.fail("grains.glob", "no file matches " + pattern.string());
  }
  mesher::OutlineGeneratorOptions& g = s.generator;
  g.grid_layout = false;
  if (s.generated) {
    g.count = int_in(config, "grains.count", g.count, 1, 100000);
    g.diameter_min = positive(config, "grains.diameter_min", g.diameter_min, "m");
    g.diameter_max = positive(config, "grains.diameter_max", g.diameter_max, "m");
    g.vertices_min = int_in(config, "grains.vertices_min", g.vertices_min, 3, 1000);
    g.vertices_max = int_in(config, "grains.vertices_max", g.vertices_max, 3, 1000);
    g.area_min = non_negative(config, "grains.area_min", 0.0, "m^2");
    g.area_max = non_negative(config, "grains.area_max", 0.0, "m^2");
    g.seed = static_cast<std::uint64_t>(int_in(config, "grains.seed", 1, 0, 2'000'000'000));
    s.count = g.count;
  } else {
    s.count = int_in(config, "grains.count", 0, 0, 100000);
  }
  s.particle_size = positive(config, "grains.particle_size", s.particle_size, "m");
  s.mesh_seed = static_cast<std::uint64_t>(int_in(config, "grains.mesh_seed", 1, 0, 2'000'000'000));

  // --- box ---------------------------------------------------------------------------
  s.placement.box_width = positive(config, "box.width", 0.48, "m");
  const std::string placement = config.string_or("box.placement", "grid");
  if (placement == "grid") {
    s.placement.placement = Placement::grid;
  } else if (placement == "as_given") {
    s.placement.placement = Placement::as_given;
  } else {
    config.fail("box.placement", "expected 'grid' or 'as_given', found '" + placement + "'");
  }
  s.placement.gap_fraction = non_negative(config, "box.gap_fraction", s.placement.gap_fraction, "1");
  s.placement.floor_clearance = non_negative(config, "box.floor_clearance", 0.0, "m");
  s.placement.seed = static_cast<std::uint64_t>(int_in(config, "box.placement_seed", 1, 0, 2'000'000'000));
  s.target_height = non_negative(config, "box.target_height", 0.0, "m");
  s.wall_thickness = positive(config, "box.wall_thickness", s.wall_thickness, "m");
  s.platen_thickness = non_negative(config, "platen.thickness", 0.0, "m");
  if (s.platen_thickness == 0.0) s.platen_thickness = 0.25 * s.placement.box_width;
  s.platen_density = positive(config, "platen.density", s.platen_density, "kg/m^3");
  s.platen_clearance = non_negative(config, "platen.clearance", s.platen_clearance, "m");
  s.platen_gap = non_negative(config, "platen.gap", s.platen_gap, "m");
  if (2.0 * s.platen_clearance >= s.placement.box_width) {
    config.fail("platen.clearance", "leaves no platen: 2 x clearance >= box.width");
  }

  // --- material ----------------------------------------------------------------------
  s.material.r = config.number("material.r", "1");
  const std::optional<double> sigma0 = config.optional_number("material.sigma0", "Pa");
  const std::optional<double> sigma_f = config.optional_number("material.sigma_f", "Pa");
  if (sigma0.has_value() == sigma_f.has_value()) {
    config.fail(sigma0 ? "material.sigma_f" : "material.sigma0",
                "give exactly one of material.sigma0 (damage threshold) and material.sigma_f "
                "(fracture threshold, sigma0 = r sigma_f)");
  }
  s.material.sigma0 = sigma0 ? *sigma0 : s.material.r * *sigma_f;
  s.material.m = config.number_or("material.m", 1.0, "1");
  s.material.eta = config.number("material.eta", "s");
  s.material.mu = config.number_or("material.mu", 1.0, "1");
  s.density = positive(config, "material.density", s.density, "kg/m^3");
  solver::WorldOptions& w = s.options.world;
  w.thickness = positive(config, "material.thickness", 1.0, "m");
  w.friction = non_negative(config, "contact.friction", 1.0, "1");

  // --- loading -----------------------------------------------------------------------
  s.stress_rate = positive(config, "loading.stress_rate", 1.0, "Pa/s");
  s.hold_stress = positive(config, "loading.hold_stress", 1.0, "Pa");
  s.duration = positive(config, "loading.duration", 1.0, "s");

  // --- deposit -----------------------------------------------------------------------
  s.rest_speed = positive(config, "deposit.rest_speed", s.rest_speed, "m/s");
  s.rest_duration = positive(config, "deposit.rest_duration", s.rest_duration, "s");
  s.max_deposit = positive(config, "deposit.max_duration", s.max_deposit, "s");
  s.deposit_breakable = config.boolean_or("deposit.breakable", false);
  s.deposit_tolerance = positive(config, "deposit.tolerance", s.deposit_tolerance, "1");
  s.deposit_max_iterations =
      int_in(config, "deposit.max_iterations", s.deposit_max_iterations, 1, 100'000'000);
  if (config.has("sample.load")) s.sample_file = resolve(config, config.string("sample.load"));

  // --- solver ------------------------------------------------------------------------
  s.method = detail::read_solver_method(config);
  w.dt = positive(config, "solver.dt", 5e-4, "s");
  w.theta = config.number_or("solver.theta", w.theta, "1");
  w.gravity = {0.0, -non_negative(config, "solver.gravity", 9.81, "m/s^2")};
  w.nlgs.max_iterations = int_in(config, "solver.max_iterations", 200, 1, 100'000'000);
  w.nlgs.tolerance = positive(config, "solver.tolerance", 1e-4, "1");
  w.nlgs.check_every = int_in(config, "solver.check_every", 1, 1, 1'000'000);
  w.overlap_correction = non_negative(config, "solver.overlap_correction", 0.0, "1");
  w.overlap_slop = non_negative(config, "solver.overlap_slop", w.overlap_slop, "m");
  detail::read_solver_policies(config, s.options);
  s.compliance = non_negative(config, "solver.compliance", 0.0, "m^3/N");
  detail::check_compliance_method(config, s.compliance, s.method);

  // --- output ------------------------------------------------------------------------
  s.output_interval = non_negative(config, "output.interval", 0.0, "s");
  s.frame_interval = non_negative(config, "output.frame_interval", 0.0, "s");
  s.checkpoint_interval = non_negative(config, "output.checkpoint_interval", 0.0, "s");
  s.pictures = config.boolean_or("output.pictures", true);
  s.stop_at_step = int_in(config, "output.stop_at_step", 0, 0, 2'000'000'000);

  detail::check_solver_setup(config, s.material, s.options, s.duration, "loading.duration");
  return s;
}

// --- preparation --------------------------------------------------------------------------

std::vector<mesher::Outline> read_grains(const OedometerScene& s, const SceneConfig& config) {
  std::vector<mesher::Outline> outlines;
  if (s.generated) {
    try {
      for (mesher::GeneratedOutline& g : mesher::generate_outlines(s.generator)) {
        outlines.push_back(std::move(g.outline));
      }
    } catch (const std::exception& e) {
      config.fail("grains.generate", e.what());
    }
    return outlines;
  }
  const char* key = config.has("grains.files") ? "grains.files" : "grains.glob";
  for (const std::filesystem::path& f : s.shape_files) {
    if (!std::filesystem::exists(f)) config.fail(key, "shape file " + f.string() + " does not exist");
    try {
      for (mesher::Outline& o : mesher::read_outlines(f)) outlines.push_back(std::move(o));
    } catch (const std::exception& e) {
      config.fail(key, e.what());
    }
  }
  if (s.count > 0) {
    if (static_cast<int>(outlines.size()) < s.count) {
      config.fail("grains.count", "the shape files hold " + std::to_string(outlines.size()) +
                                      " outlines, " + std::to_string(s.count) + " requested");
    }
    outlines.resize(static_cast<std::size_t>(s.count));
  }
  return outlines;
}

solver::BodyDef box_body(double x0, double y0, double x1, double y1, solver::BodyKind kind,
                         double density) {
  solver::BodyDef d;
  d.vertices = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  d.kind = kind;
  d.density = density;
  return d;
}

// Floor and side walls (bodies 0, 1, 2), up to `height`.
template <class W>
void add_box(W& world, const OedometerScene& s, double width, double height) {
  const double t = s.wall_thickness;
  world.add_body(box_body(-t, -t, width + t, 0.0, solver::BodyKind::fixed, 1.0));
  world.add_body(box_body(-t, 0.0, 0.0, height, solver::BodyKind::fixed, 1.0));
  world.add_body(box_body(width, 0.0, width + t, height, solver::BodyKind::fixed, 1.0));
}

template <class W> W make_world(const OedometerScene& s);
template <> solver::World make_world<solver::World>(const OedometerScene& s) {
  return solver::World(s.options.world);
}
template <> solver::FragmentWorld make_world<solver::FragmentWorld>(const OedometerScene& s) {
  return solver::FragmentWorld(s.options);
}

// Adds the particles and intact interfaces of a sample to a world whose bodies 0-2 are the box.
// Returns, per sample interface, its index in the world (-1: broken in the deposit, not glued).
// `edge_local`: the shared edge's end points in body a's frame, for output.
template <class W>
std::vector<std::int64_t> add_sample(W& world, const OedometerScene& s, const PreparedSample& sample,
                                     std::vector<std::array<solver::Vec2, 2>>& edge_local) {
  for (const PreparedSample::Particle& p : sample.particles) {
    solver::BodyDef d;
    for (const auto& v : p.vertices) d.vertices.push_back({v[0], v[1]});
    d.density = s.density;
    world.add_body(d);
  }
  std::vector<std::int64_t> index(sample.interfaces.size(), -1);
  edge_local.clear();
  for (std::size_t k = 0; k < sample.interfaces.size(); ++k) {
    const PreparedSample::Interface& f = sample.interfaces[k];
    const std::uint32_t a = kFirstParticle + f.a;
    const solver::Vec2 start{f.start[0], f.start[1]}, end{f.end[0], f.end[1]};
    edge_local.push_back({start - world.position(a), end - world.position(a)});
    if (f.broken) continue;
    solver::InterfaceDef d;
    d.body_a = a;
    d.body_b = kFirstParticle + f.b;
    d.point = 0.5 * (start + end);
    d.normal = {f.normal[0], f.normal[1]};
    d.length = f.length;
    d.material = s.material;
    d.damage = f.damage;
    d.compliance = s.compliance;
    index[k] = static_cast<std::int64_t>(world.add_interface(d));
  }
  return index;
}

// Largest |v| + |w| R over the particles (R: largest vertex distance); `which` gets its body.
template <class W>
double max_particle_speed(const W& world, std::size_t particles, std::uint32_t* which = nullptr) {
  double vmax = 0.0;
  for (std::uint32_t b = kFirstParticle; b < kFirstParticle + particles; ++b) {
    const double v = solver::length(world.velocity(b)) +
                     std::abs(world.angular_velocity(b)) * world.polygon(b).radius;
    if (v > vmax) {
      vmax = v;
      if (which) *which = b;
    }
  }
  return vmax;
}

std::vector<solver::Vec2> world_vertices(const solver::Polygon& polygon, const solver::Transform& t) {
  std::vector<solver::Vec2> out;
  out.reserve(polygon.vertices.size());
  for (const solver::Vec2& v : polygon.vertices) out.push_back(solver::apply(t, v));
  return out;
}

struct DepositReport {
  double wall_time = 0.0;
  bool stopped = false;
};

// Places, meshes and deposits the grains; returns the settled sample. Throws ConfigError when
// the sample does not come to rest within deposit.max_duration.
template <class W>
PreparedSample deposit(const OedometerScene& s, const SceneConfig& config, const StopSignal& stop,
                       bool interactive, nlohmann::json& timing, bool& stopped) {
  const auto t0 = Clock::now();
  const std::vector<mesher::Outline> outlines = read_grains(s, config);
  PlacedGrains placed;
  try {
    placed = place_grains(outlines, s.placement);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    config.fail(what.find("overlap") != std::string::npos || what.find("outside") != std::string::npos
                    ? "box.placement"
                    : "box.width",
                what);
  }
  mesher::MeshOptions mo;
  mo.particle_size = s.particle_size;
  mo.thickness = s.options.world.thickness;
  mesher::Assembly assembly;
  try {
    assembly = mesher::mesh_assembly(placed.outlines, mo, s.mesh_seed);
  } catch (const std::exception& e) {
    config.fail("grains.particle_size", e.what());
  }
  timing["mesh_s"] = seconds_since(t0);

  // The deposit world: the loading world's box with walls above the placed grains, no platen.
  const auto t1 = Clock::now();
  PreparedSample raw;
  raw.box_width = s.placement.box_width;
  raw.thickness = s.options.world.thickness;
  raw.grains = static_cast<int>(assembly.grains.size());
  for (const mesher::Particle& p : assembly.particles) {
    PreparedSample::Particle q;
    q.grain = p.grain;
    for (const mesher::Point& v : p.polygon) q.vertices.push_back({v.x, v.y});
    raw.particles.push_back(std::move(q));
  }
  for (const mesher::Interface& f : assembly.interfaces) {
    PreparedSample::Interface g;
    g.a = static_cast<std::uint32_t>(f.a);
    g.b = static_cast<std::uint32_t>(f.b);
    g.start = {f.start.x, f.start.y};
    g.end = {f.end.x, f.end.y};
    g.normal = {f.normal.x, f.normal.y};
    g.length = f.length;
    raw.interfaces.push_back(g);
  }
  // Glue on and, unless deposit.breakable, unbreakable: grains dropped from the placement grid
  // hit each other at up to ~1 m/s, and the impulsive contact forces of rigid impacts would
  // break interfaces that the loading has not touched (441 of 12,855 in the paper sample at
  // NLGS tolerance 1e-7). The deposit only prepares a packing, with its own NLGS settings.
  OedometerScene ds = s;
  if (!s.deposit_breakable) ds.material.sigma0 = 1e30; // Pa: g_d < 0 for any force
  ds.options.world.nlgs.tolerance = s.deposit_tolerance;
  ds.options.world.nlgs.max_iterations = s.deposit_max_iterations;
  W world = make_world<W>(ds);
  add_box(world, ds, raw.box_width, placed.top * 1.5 + s.wall_thickness);
  std::vector<std::array<solver::Vec2, 2>> edge_local;
  const std::vector<std::int64_t> index = add_sample(world, ds, raw, edge_local);
  const std::size_t n = raw.particles.size();
  const double dt = s.options.world.dt;
  const auto rest_steps = static_cast<std::int64_t>(std::ceil(s.rest_duration / dt - 1e-9));
  const auto max_steps = static_cast<std::int64_t>(std::ceil(s.max_deposit / dt - 1e-9));
  std::int64_t quiet = 0;
  ProgressLine progress(interactive, s.max_deposit);
  double speed = 0.0;
  std::int64_t steps = 0;
  // Rest criterion: every particle's speed |v| + |w| R (R: its largest vertex distance) stays
  // below deposit.rest_speed for deposit.rest_duration in a row. Free fall from rest reaches
  // g dt = 4.9 mm/s after one step of 5e-4 s, above the default 1 mm/s, so the grains cannot be
  // taken as at rest before they have fallen.
  while (quiet < rest_steps) {
    if (steps >= max_steps) {
      std::uint32_t b = 0;
      speed = max_particle_speed(world, n, &b);
      const solver::Vec2 x = world.position(b);
      config.fail("deposit.max_duration",
                  "the sample did not come to rest within " + std::to_string(s.max_deposit) +
                      " s: largest particle speed " + std::to_string(speed) + " m/s (rest speed " +
                      std::to_string(s.rest_speed) + " m/s), particle " +
                      std::to_string(b - kFirstParticle) + " of grain " +
                      std::to_string(raw.particles[b - kFirstParticle].grain) + " at (" +
                      std::to_string(x.x) + ", " + std::to_string(x.y) + ") m, angular velocity " +
                      std::to_string(world.angular_velocity(b)) + " rad/s");
    }
    if (stop.requested()) {
      stopped = true;
      break;
    }
    world.step();
    ++steps;
    speed = max_particle_speed(world, n);
    quiet = speed < s.rest_speed ? quiet + 1 : 0;
    progress.update(world.time(), steps, "deposit, max speed " + std::to_string(speed) + " m/s");
  }
  progress.finish();

  PreparedSample out = raw;
  out.deposit_time = world.time();
  out.deposit_steps = steps;
  out.settled_height = 0.0;
  for (std::uint32_t p = 0; p < n; ++p) {
    const std::uint32_t b = kFirstParticle + p;
    out.particles[p].vertices.clear();
    for (const solver::Vec2& v : world_vertices(world.polygon(b), world.transform(b))) {
      out.particles[p].vertices.push_back({v.x, v.y});
      out.settled_height = std::max(out.settled_height, v.y);
    }
  }
  const std::span<const solver::GluedInterface> glue = world.interfaces();
  for (std::size_t k = 0; k < out.interfaces.size(); ++k) {
    PreparedSample::Interface& f = out.interfaces[k];
    const solver::Transform ta = world.transform(kFirstParticle + f.a);
    const solver::Vec2 start = solver::apply(ta, edge_local[k][0]);
    const solver::Vec2 end = solver::apply(ta, edge_local[k][1]);
    const solver::Vec2 normal = solver::rotate(ta.q, glue[static_cast<std::size_t>(index[k])].normal_a);
    f.start = {start.x, start.y};
    f.end = {end.x, end.y};
    f.normal = {normal.x, normal.y};
    const solver::GluedInterface& g = glue[static_cast<std::size_t>(index[k])];
    f.damage = g.intact ? g.damage : 0.0;
    f.broken = !g.intact;
  }
  timing["deposit_s"] = seconds_since(t1);
  return out;
}

// --- loading --------------------------------------------------------------------------------

using Checkpoint = OedometerCheckpoint; // declared in oedometer.hpp (fuzz/checkpoint_fuzz.cpp)

void write_checkpoint(const std::filesystem::path& dir, const Checkpoint& c) {
  nlohmann::json j;
  j["format"] = "fracture oedometer checkpoint 1 (replay)";
  j["steps"] = c.steps;
  j["state_hash"] = std::to_string(c.state_hash);
  j["frame_times"] = c.frame_times;
  output::write_file_atomically(dir / "checkpoint.json", j.dump(1) + "\n");
}

} // namespace

OedometerCheckpoint read_oedometer_checkpoint(const std::filesystem::path& dir) {
  if (!std::filesystem::exists(dir / "checkpoint.json")) {
    throw ConfigError("--resume: " + (dir / "checkpoint.json").string() + " not found");
  }
  try {
    // Size-capped like every input file (mesher/input_file.hpp).
    const nlohmann::json j =
        nlohmann::json::parse(mesher::read_input_file(dir / "checkpoint.json", "checkpoint"));
    Checkpoint c;
    c.steps = output::json_integer(j.at("steps"), "steps", 0, INT64_MAX); // get<> of 1e20 is UB
    c.state_hash = std::stoull(j.at("state_hash").get<std::string>());
    c.frame_times = j.at("frame_times").get<std::vector<double>>();
    return c;
  } catch (const std::exception& e) {
    throw ConfigError("--resume: " + (dir / "checkpoint.json").string() + " is malformed: " + e.what());
  }
}

namespace {

Checkpoint read_checkpoint(const std::filesystem::path& dir) { return read_oedometer_checkpoint(dir); }

struct Loading {
  const OedometerScene& scene;
  const PreparedSample& sample;
  const RunContext& context;
  const StopSignal& stop;
  std::optional<Checkpoint> resume_from;
};

struct LoadingOutcome {
  nlohmann::json summary;
  bool stopped = false;
};

nlohmann::json picture_json(const output::AssemblyFrame& f, const std::string& title) {
  nlohmann::json j;
  j["title"] = title;
  j["time"] = f.time;
  j["particles"] = f.particle_polygons;
  j["fragment_id"] = f.fragment_id;
  j["grain_id"] = f.grain_id;
  nlohmann::json cracks = nlohmann::json::array();
  for (std::size_t k = 0; k < f.interface_segments.size(); ++k) {
    if (f.broken[k]) cracks.push_back(f.interface_segments[k]);
  }
  j["cracks"] = std::move(cracks);
  j["walls"] = f.wall_polygons;
  return j;
}

template <class W> LoadingOutcome run_loading(const Loading& L) {
  const OedometerScene& s = L.scene;
  const PreparedSample& sample = L.sample;
  const solver::WorldOptions& wo = s.options.world;
  const double dt = wo.dt, e = wo.thickness, width = sample.box_width;
  const double H = sample.settled_height;
  const auto t_build = Clock::now();

  W world = make_world<W>(s);
  const double platen_bottom = H + s.platen_gap;
  const double wall_top = platen_bottom + s.platen_thickness + 0.5 * H + s.wall_thickness;
  add_box(world, s, width, wall_top);
  std::vector<std::array<solver::Vec2, 2>> edge_local;
  const std::vector<std::int64_t> index = add_sample(world, s, sample, edge_local);
  const std::size_t n = sample.particles.size();
  const std::uint32_t platen = world.add_body(
      box_body(s.platen_clearance, platen_bottom, width - s.platen_clearance,
               platen_bottom + s.platen_thickness, solver::BodyKind::dynamic, s.platen_density));
  const double platen_y0 = world.position(platen).y;
  const double platen_weight = world.mass(platen) * -wo.gravity.y;
  std::size_t initial_intact = 0;
  for (std::int64_t k : index) initial_intact += k >= 0 ? 1 : 0;
  double mass_initial = 0.0; // from the sample's polygons (shoelace), independent of the solver
  for (const PreparedSample::Particle& p : sample.particles) {
    double a2 = 0.0;
    for (std::size_t i = 0; i < p.vertices.size(); ++i) {
      const auto& u = p.vertices[i];
      const auto& v = p.vertices[(i + 1) % p.vertices.size()];
      a2 += u[0] * v[1] - v[0] * u[1];
    }
    mass_initial += 0.5 * std::abs(a2) * e * s.density;
  }
  const double build_time = seconds_since(t_build);

  auto stress_at = [&](double t) { return std::min(s.stress_rate * t, s.hold_stress); };
  auto broken_count = [&]() {
    std::size_t broken = 0;
    for (const solver::GluedInterface& g : world.interfaces()) broken += g.intact ? 0 : 1;
    return broken;
  };
  auto interval_steps = [&](double interval) {
    return interval > 0.0 ? std::max<std::int64_t>(1, std::llround(interval / dt)) : 0;
  };
  const auto total_steps = static_cast<std::int64_t>(std::ceil(s.duration / dt - 1e-9));
  const std::int64_t series_every = std::max<std::int64_t>(1, interval_steps(s.output_interval));
  const std::int64_t frame_every = interval_steps(s.frame_interval);
  const std::int64_t checkpoint_every = interval_steps(s.checkpoint_interval);
  const std::int64_t replay_until = L.resume_from ? L.resume_from->steps : 0;

  output::CsvSeries series({{"time", "s"},
                            {"stress", "Pa"},
                            {"strain", "1"},
                            {"broken_fraction", "1"},
                            {"platen_displacement", "m"},
                            {"fragments", "1"},
                            {"contacts", "1"},
                            {"iterations", "1"},
                            {"residual", "1"},
                            {"kinetic_energy", "J"},
                            {"platen_velocity", "m/s"},
                            {"max_overlap", "m"}});
  std::vector<double> previous_frames;
  if (L.resume_from) previous_frames = L.resume_from->frame_times;
  output::AssemblyFrameWriter frames(L.context.out_dir / "vtk", previous_frames);

  std::size_t fragments = 0;
  double outside_max = 0.0; // largest distance of a particle vertex outside the box, m
  auto frame_of = [&]() {
    output::AssemblyFrame f;
    f.time = world.time();
    const std::vector<std::int64_t> frag =
        detail::fragment_ids(n, world.interfaces(), kFirstParticle, &fragments);
    for (std::uint32_t p = 0; p < n; ++p) {
      const std::uint32_t b = kFirstParticle + p;
      std::vector<output::Xy> poly;
      for (const solver::Vec2& v : world_vertices(world.polygon(b), world.transform(b))) {
        poly.push_back({v.x, v.y});
      }
      f.particle_polygons.push_back(std::move(poly));
      f.grain_id.push_back(sample.particles[p].grain);
      f.fragment_id.push_back(frag[p]);
      const solver::Vec2 v = world.velocity(b);
      f.particle_velocity.push_back({v.x, v.y});
    }
    const std::span<const solver::GluedInterface> glue = world.interfaces();
    for (std::size_t k = 0; k < sample.interfaces.size(); ++k) {
      const PreparedSample::Interface& si = sample.interfaces[k];
      const solver::Transform ta = world.transform(kFirstParticle + si.a);
      const solver::Vec2 a = solver::apply(ta, edge_local[k][0]), b = solver::apply(ta, edge_local[k][1]);
      f.interface_segments.push_back({output::Xy{a.x, a.y}, output::Xy{b.x, b.y}});
      f.area.push_back(si.length * e);
      if (index[k] < 0) { // broken during the deposit
        f.damage.push_back(1.0 / s.material.m);
        f.normal_force.push_back(0.0);
        f.tangential_force.push_back(0.0);
        f.break_time.push_back(0.0);
        f.broken.push_back(1);
        continue;
      }
      const solver::GluedInterface& g = glue[static_cast<std::size_t>(index[k])];
      const law::Force force = g.intact ? solver::interface_force(g.impulse_n, g.impulse_t, dt)
                                        : law::Force{};
      f.damage.push_back(g.damage);
      f.normal_force.push_back(force.normal);
      f.tangential_force.push_back(force.tangential);
      f.break_time.push_back(g.intact ? -1.0
                                      : static_cast<double>(g.broken_at_step) * dt + g.fracture_time);
      f.broken.push_back(g.intact ? 0 : 1);
    }
    // The contact force network, body centroid to body centroid (a wall's centroid is its own).
    for (const solver::ContactPoint& c : world.contacts()) {
      const solver::Vec2 a = world.position(c.body_a), b = world.position(c.body_b);
      f.contact_segments.push_back({output::Xy{a.x, a.y}, output::Xy{b.x, b.y}});
      f.contact_normal_force.push_back(c.normal_force);
      f.contact_tangential_force.push_back(c.tangential_force);
    }
    for (std::uint32_t b : {kFloor, kLeftWall, kRightWall, platen}) {
      std::vector<output::Xy> poly;
      for (const solver::Vec2& v : world_vertices(world.polygon(b), world.transform(b))) {
        poly.push_back({v.x, v.y});
      }
      f.wall_polygons.push_back(std::move(poly));
    }
    return f;
  };
  // Deepest overlap of the last step's contact points (-gap at the predicted configuration):
  // the velocity-level Signorini condition does not push overlaps out, so NLGS residuals leave
  // a drift that this column and summary.max_overlap_m measure (docs/oedometer.md).
  double overlap_max = 0.0;
  auto overlap_now = [&]() {
    double worst = 0.0;
    for (const solver::ContactPoint& c : world.contacts()) worst = std::max(worst, -c.gap);
    overlap_max = std::max(overlap_max, worst);
    return worst;
  };
  auto check_inside = [&]() {
    const double top = world.position(platen).y - 0.5 * s.platen_thickness;
    for (std::uint32_t b = kFirstParticle; b < kFirstParticle + n; ++b) {
      for (const solver::Vec2& v : world_vertices(world.polygon(b), world.transform(b))) {
        outside_max = std::max({outside_max, -v.x, v.x - width, -v.y, v.y - top});
      }
    }
  };

  nlohmann::json pictures;
  std::optional<double> first_fracture;
  std::int64_t last_iterations = 0;
  double last_residual = 0.0, iterations_sum = 0.0;
  std::size_t last_contacts = 0;
  double output_time = 0.0;
  auto record = [&]() {
    const auto t0 = Clock::now();
    detail::fragment_ids(n, world.interfaces(), kFirstParticle, &fragments);
    const double u = platen_y0 - world.position(platen).y;
    series.add_row({world.time(), stress_at(world.time()), u / H,
                    static_cast<double>(broken_count()) / static_cast<double>(initial_intact), u,
                    static_cast<double>(fragments), static_cast<double>(last_contacts),
                    static_cast<double>(last_iterations), last_residual, world.kinetic_energy(),
                    world.velocity(platen).y, overlap_now()});
    check_inside();
    output_time += seconds_since(t0);
  };
  auto write_frame = [&]() {
    const auto t0 = Clock::now();
    frames.write(frame_of());
    output_time += seconds_since(t0);
  };

  record();
  std::filesystem::create_directories(L.context.out_dir / "pictures");
  if (!L.resume_from) {
    const output::AssemblyFrame first = frame_of();
    frames.write(first);
    pictures["start"] = picture_json(first, "start of loading");
    output::write_file_atomically(L.context.out_dir / "pictures" / "start.json", pictures["start"].dump() + "\n");
  }
  ProgressLine progress(L.context.interactive, s.duration);
  const auto t_loop = Clock::now();
  double replay_time = 0.0;
  bool stopped = false;
  std::int64_t n_step = 0;
  for (; n_step < total_steps; ++n_step) {
    const bool replaying = n_step < replay_until;
    if (!replaying && (L.stop.requested() || (s.stop_at_step > replay_until && n_step == s.stop_at_step))) {
      stopped = true;
      break;
    }
    const double t_mid = world.time() + 0.5 * dt;
    world.set_applied_force(platen, {0.0, -stress_at(t_mid) * e * width + platen_weight}, 0.0);
    const auto report = world.step();
    last_iterations = report.solve.iterations;
    last_residual = report.solve.quad;
    last_contacts = report.contact_points;
    iterations_sum += report.solve.iterations;
    if (report.broken_this_step > 0 && !first_fracture) {
      double t_first = world.time();
      for (const solver::GluedInterface& g : world.interfaces()) {
        if (!g.intact && g.broken_at_step == report.step) {
          t_first = std::min(t_first, static_cast<double>(g.broken_at_step) * dt + g.fracture_time);
        }
      }
      first_fracture = t_first;
    }
    const std::int64_t done = n_step + 1;
    if (done % series_every == 0 || done == total_steps) record();
    if (replaying) {
      if (done == replay_until) {
        replay_time = seconds_since(t_loop);
        if (world.state_hash() != L.resume_from->state_hash) {
          throw std::runtime_error("--resume: the replayed state at step " + std::to_string(done) +
                                   " differs from the checkpoint's (scene, sample or build changed)");
        }
      }
      continue;
    }
    if ((frame_every > 0 && done % frame_every == 0) || done == total_steps) write_frame();
    if (checkpoint_every > 0 && done % checkpoint_every == 0 && done < total_steps) {
      series.write(L.context.out_dir / "series.csv");
      write_checkpoint(L.context.out_dir, {done, world.state_hash(), frames.times()});
    }
    if (L.context.interactive) {
      char extra[64];
      std::snprintf(extra, sizeof extra, "nu = %.4f", static_cast<double>(broken_count()) /
                                                          static_cast<double>(initial_intact));
      progress.update(world.time(), done, extra);
    }
  }
  progress.finish();
  const double loop_time = seconds_since(t_loop);
  const std::int64_t steps = n_step;
  if (stopped) write_checkpoint(L.context.out_dir, {steps, world.state_hash(), frames.times()});

  const auto t_out = Clock::now();
  series.write(L.context.out_dir / "series.csv");
  const output::AssemblyFrame last = frame_of();
  output::write_file_atomically(L.context.out_dir / "pictures" / "end.json",
                                picture_json(last, stopped ? "stopped" : "end of loading").dump() + "\n");
  check_inside();
  double mass_final = 0.0;
  for (std::uint32_t b = kFirstParticle; b < kFirstParticle + n; ++b) mass_final += world.mass(b);
  const double u = platen_y0 - world.position(platen).y;

  LoadingOutcome out;
  out.stopped = stopped;
  nlohmann::json& j = out.summary;
  j["steps"] = steps;
  j["steps_total"] = total_steps;
  j["completed"] = !stopped;
  j["resumed_from_step"] = replay_until;
  j["interfaces_initial"] = initial_intact;
  j["interfaces_broken_in_deposit"] = sample.interfaces.size() - initial_intact;
  j["first_fracture_time"] = first_fracture ? nlohmann::json(*first_fracture) : nlohmann::json(nullptr);
  // Paper: t_F = F0f / |T_dot|, F0f of an interface of the mean area S: sigma_f S / (sigma_dot e W).
  double mean_area = 0.0;
  for (const PreparedSample::Interface& f : sample.interfaces) mean_area += f.length * e;
  mean_area /= static_cast<double>(std::max<std::size_t>(1, sample.interfaces.size()));
  j["t_F"] = law::fracture_yield_force(s.material, mean_area) / (s.stress_rate * e * width);
  j["mean_interface_area"] = mean_area;
  j["final"] = {{"time", world.time()},
                {"strain", u / H},
                {"broken_fraction", static_cast<double>(broken_count()) / static_cast<double>(initial_intact)},
                {"platen_displacement", u},
                {"stress", stress_at(world.time())},
                {"fragments", fragments},
                {"platen_angle", world.angle(platen)},
                {"state_hash", std::to_string(world.state_hash())}};
  j["mass_initial_kg"] = mass_initial;
  j["mass_final_kg"] = mass_final;
  j["max_outside_box_m"] = outside_max;
  j["max_overlap_m"] = overlap_max;
  j["iterations_mean"] = steps > 0 ? iterations_sum / static_cast<double>(steps) : 0.0;
  if constexpr (requires { world.factorizations(); }) {
    j["force_factorizations"] = world.factorizations(); // fragments formed + closed-crack sets
  }
  j["vtk_frames"] = frames.frames();
  j["profile"] = detail::profile_json(world.total_profile());
  j["timing"] = {{"build_s", build_time},
                 {"loading_s", loop_time},
                 {"replay_s", replay_time},
                 {"output_in_loop_s", output_time},
                 {"final_output_s", seconds_since(t_out)}};
  return out;
}

void draw_pictures(const RunContext& context, nlohmann::json& summary) {
  const std::filesystem::path script =
      std::filesystem::path(FRACTURE_SOURCE_DIR) / "studies" / "oedometer_pictures.py";
  const std::string command = "/usr/bin/python3 '" + script.string() + "' '" +
                              context.out_dir.string() + "' > '" +
                              (context.out_dir / "pictures" / "log.txt").string() + "' 2>&1";
  const int rc = std::system(command.c_str());
  summary["pictures"] = rc == 0 ? nlohmann::json({"pictures/start.png", "pictures/end.png"})
                                : nlohmann::json("failed (exit " + std::to_string(rc) +
                                                 "): see pictures/log.txt");
}

template <class W>
void run_with(const OedometerScene& s, const SceneConfig& config, const RunContext& context) {
  const auto t_start = Clock::now();
  StopSignal stop;
  nlohmann::json summary;
  summary["scene"] = config.file().string();
  summary["kind"] = "oedometer";
  summary["method"] = s.method;
  nlohmann::json timing;

  // Stage 1: the sample (resume: the run's own; else sample.load, else a fresh deposit).
  const std::filesystem::path sample_path = context.out_dir / "sample.json";
  PreparedSample sample;
  std::optional<Checkpoint> checkpoint;
  const auto t_prepare = Clock::now();
  std::string sample_source;
  if (context.resume) {
    checkpoint = read_checkpoint(context.out_dir);
    sample = read_prepared_sample(sample_path);
    sample_source = "resumed run: " + sample_path.string();
  } else if (!s.sample_file.empty()) {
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
    write_prepared_sample(sample_path, sample);
    sample_source = s.sample_file.string();
  } else {
    bool stopped = false;
    const PreparedSample settled = deposit<W>(s, config, stop, context.interactive, timing, stopped);
    if (stopped) {
      summary["completed"] = false;
      summary["stopped_in"] = "deposit";
      summary["stop_signal"] = stop.signal_number();
      output::write_json_atomically(context.out_dir / "summary.json", summary);
      return;
    }
    write_prepared_sample(sample_path, settled);
    sample = read_prepared_sample(sample_path); // the loading world starts from the file's doubles
    sample_source = "deposited";
  }
  timing["prepare_s"] = seconds_since(t_prepare);

  // Stage 2: loading.
  const LoadingOutcome outcome = run_loading<W>({s, sample, context, stop, checkpoint});
  summary.update(outcome.summary);
  summary["sample"] = sample_source;
  summary["grains"] = sample.grains;
  summary["particles"] = sample.particles.size();
  summary["sample_height"] = sample.settled_height;
  summary["sample_width"] = sample.box_width;
  summary["target_height"] = s.target_height > 0.0 ? nlohmann::json(s.target_height) : nlohmann::json(nullptr);
  summary["deposit"] = {{"time_s", sample.deposit_time}, {"steps", sample.deposit_steps},
                        {"rest_speed_m_per_s", s.rest_speed}, {"rest_duration_s", s.rest_duration}};
  summary["dt_s"] = s.options.world.dt;
  summary["material"] = {{"sigma0", s.material.sigma0}, {"sigma_f", s.material.sigma0 / s.material.r},
                         {"r", s.material.r}, {"m", s.material.m}, {"eta", s.material.eta},
                         {"mu", s.material.mu}, {"density", s.density},
                         {"thickness", s.options.world.thickness}, {"contact_friction", s.options.world.friction}};
  summary["loading"] = {{"stress_rate", s.stress_rate}, {"hold_stress", s.hold_stress},
                        {"duration", s.duration}, {"ramp_end_time", s.hold_stress / s.stress_rate}};
  if (outcome.stopped) summary["stop_signal"] = stop.signal_number();
  for (const auto& [k, v] : summary["timing"].items()) timing[k] = v;
  if (s.pictures) {
    const auto t_pic = Clock::now();
    draw_pictures(context, summary);
    timing["pictures_s"] = seconds_since(t_pic);
  }
  summary["wall_time_s"] = seconds_since(t_start);
  summary["timing"] = timing;
  summary["units"] = {{"time", "s"}, {"stress", "Pa (|T| / (e W))"},
                      {"strain", "1 (platen displacement / sample_height)"},
                      {"broken_fraction", "1 (broken / interfaces_initial)"},
                      {"sample_height", "m"}, {"sample_width", "m"}, {"wall_time_s", "s"},
                      {"t_F", "s (F0f / |T_dot| = sigma_f S_mean / (stress_rate e W))"}};
  output::write_json_atomically(context.out_dir / "summary.json", summary);
  if (context.interactive) {
    std::cerr << "oedometer (" << s.method << "): " << summary["steps"] << " steps, strain "
              << summary["final"]["strain"] << ", nu " << summary["final"]["broken_fraction"]
              << (outcome.stopped ? " (stopped; resume with fracture run --resume DIR)" : "") << '\n';
  }
}

} // namespace

void run_oedometer_scene(const SceneConfig& config, const RunContext& context) {
  const OedometerScene scene = read_scene(config);
  if (scene.method == "fragment") {
    run_with<solver::FragmentWorld>(scene, config, context);
  } else {
    run_with<solver::World>(scene, config, context);
  }
}

} // namespace fracture::pipeline
