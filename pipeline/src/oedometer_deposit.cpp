#include "oedometer_deposit.hpp"

#include "fracture/pipeline/sample_preparation.hpp"

#include "glued_particles.hpp"
#include "oedometer_box.hpp"
#include "platen_loading.hpp"
#include "scene_common.hpp"

#include "fracture/output/fclib_file.hpp"
#include "fracture/pipeline/contact_problem_file.hpp"

#include <filesystem>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

namespace fracture::pipeline::detail {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// ", layer 2 of 4" in the progress line of a layered deposit.
std::string layer_text(std::size_t layer, std::size_t layers) {
  return ", layer " + std::to_string(layer + 1) + " of " + std::to_string(layers);
}

// A particle's speed |v| + |w| R (R: its largest vertex distance), m/s.
template <SceneWorld W> double particle_speed(const W& world, std::uint32_t b) {
  return solver::length(world.velocity(b)) +
         std::abs(world.angular_velocity(b)) * world.polygon(b).radius;
}

// Largest particle speed over the particles; `which` gets its body.
template <SceneWorld W>
double max_particle_speed(const W& world, std::size_t particles, std::uint32_t* which = nullptr) {
  double vmax = 0.0;
  for (std::uint32_t b = kFirstParticle; b < kFirstParticle + particles; ++b) {
    const double v = particle_speed(world, b);
    if (v > vmax) {
      vmax = v;
      if (which) *which = b;
    }
  }
  return vmax;
}

// How far a deposit is from rest: its largest particle speed, and how many grains have a
// particle at or above the rest speed (a speed that is not finite counts as moving).
struct RestState {
  double largest_speed = 0.0; ///< m/s, |v| + |w| R
  std::size_t moving_grains = 0;
};

// The rest state of particles [0, n) (numbered grain by grain: a grain's particles are
// consecutive).
template <SceneWorld W>
RestState rest_state(const W& world, const PreparedSample& raw, std::size_t n, double rest_speed) {
  RestState r;
  bool grain_moving = false;
  for (std::size_t p = 0; p < n; ++p) {
    const auto b = static_cast<std::uint32_t>(kFirstParticle + p);
    if (p > 0 && raw.particles[p].grain != raw.particles[p - 1].grain) grain_moving = false;
    const double v = particle_speed(world, b);
    if (v > r.largest_speed) r.largest_speed = v;
    if (!(v < rest_speed) && !grain_moving) {
      grain_moving = true;
      ++r.moving_grains;
    }
  }
  return r;
}

PlacedGrains place(const OedometerScene& s, const SceneConfig& config,
                   const std::vector<mesher::Outline>& outlines) {
  try {
    return place_grains(outlines, s.placement);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    config.fail(what.find("overlap") != std::string::npos ||
                        what.find("outside") != std::string::npos
                    ? "box.placement"
                    : "box.width",
                what);
  }
}

} // namespace

// The deposit's world options and glue: the loading's physics with the deposit's own NLGS
// settings (the deposit only prepares a packing), and with unbreakable glue rigid grains.
struct DepositSettings {
  solver::FragmentWorldOptions options;
  GlueMaterial glue;
};

DepositSettings deposit_settings(const OedometerScene& s) {
  solver::FragmentWorldOptions options = s.options;
  options.world.nlgs.tolerance = s.deposit_tolerance;
  options.world.nlgs.max_iterations = s.deposit_max_iterations;
  options.world.overlap_correction = s.deposit_overlap_correction;
  options.world.overlap_projection = 0.0; // the loading's: samples do not depend on it
  options.world.redetections = 0;         // likewise
  // The deposit only prepares a packing at a loose tolerance: NLGS whatever solver.contact_solver
  // says, so that both solvers load the same sample (the newton solver made the small scene's
  // deposit 10 times slower and, through a different packing, a different run).
  options.world.contact_solver = solver::ContactSolverKind::nlgs;
  // For the same reason the loading's NLGS speed settings do not reach the deposit: a scene
  // that checks convergence every 10 sweeps, skips open rows or accelerates its NLGS still
  // settles the sample of the scene without them (oedometer_creep.toml loads the sample of
  // oedometer.toml).
  options.world.nlgs.check_every = 1;
  options.world.nlgs.skip_open_rows = false;
  options.world.nlgs.acceleration = solver::Acceleration::none;
  // The partitioned order is offered for its speed on two idle cores: like the settings above it
  // does not reach the deposit.
  if (options.world.nlgs.order == solver::RowOrder::partitioned) {
    options.world.nlgs.order = solver::RowOrder::fixed;
  }
  options.world.nlgs.threads = 1;
  GlueMaterial glue{s.density, s.material, s.compliance};
  if (!s.deposit_breakable) {
    glue.law.sigma0 = 1e30; // Pa: g_d < 0 for any force
    glue.compliance = 0.0;  // rigid grains (the fragment world's)
    options.world.theta = s.rigid_deposit_theta;
    // Forces that cannot move the damage are not computed: the same bits at about half the
    // deposit's cost (experimental.deposit_glue_forces = true computes them all the same).
    options.skip_glue_forces = !s.deposit_glue_forces;
  }
  return {options, glue};
}

// The deposit.max_duration refusal, naming the fastest particle.
template <SceneWorld W>
[[noreturn]] void fail_not_at_rest(const W& world, const OedometerScene& s,
                                   const SceneConfig& config, const PreparedSample& raw,
                                   std::size_t n) {
  std::uint32_t b = 0;
  const double speed = max_particle_speed(world, n, &b);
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

// The settled state into `settled` (the raw sample's copy): vertices, edges and normals carried
// by each particle's motion, the damage and fractures of the deposit.
template <SceneWorld W>
void record_settled(const W& world, const GluedBodies& glued, std::int64_t steps,
                    PreparedSample& settled) {
  const std::size_t n = settled.particles.size();
  settled.deposit_time = world.time();
  settled.deposit_steps = steps;
  settled.settled_height = 0.0;
  for (std::uint32_t p = 0; p < n; ++p) {
    const std::uint32_t b = kFirstParticle + p;
    settled.particles[p].vertices = world_vertices(world.polygon(b), world.transform(b));
    for (const solver::Vec2& v : settled.particles[p].vertices) {
      settled.settled_height = std::max(settled.settled_height, v.y);
    }
  }
  const std::span<const solver::GluedInterface> interfaces = world.interfaces();
  for (std::size_t k = 0; k < settled.interfaces.size(); ++k) {
    PreparedSample::Interface& f = settled.interfaces[k];
    const solver::GluedInterface& g =
        interfaces[static_cast<std::size_t>(glued.interface_index[k])];
    const solver::Transform ta = world.transform(kFirstParticle + f.a);
    f.start = solver::apply(ta, glued.edge_local[k][0]);
    f.end = solver::apply(ta, glued.edge_local[k][1]);
    f.normal = solver::rotate(ta.q, g.normal_a);
    f.damage = g.intact ? g.damage : 0.0;
    f.broken = !g.intact;
  }
}

void check_sample_weight(const OedometerScene& s, const PreparedSample& sample, double top,
                         bool deposit, const SceneConfig& config) {
  double area = 0.0;
  for (const PreparedSample::Particle& p : sample.particles) {
    area += solver::polygon_mass_properties(p.vertices).area;
  }
  const solver::WorldOptions& w = s.options.world;
  const double g = solver::length(w.gravity);
  const double mass = s.density * area * w.thickness; // kg
  const double impulse = mass * g * w.dt, energy = mass * g * top;
  char text[640];
  if (!(impulse <= kMaxWeightScale) || !(energy <= kMaxWeightScale)) {
    std::snprintf(text, sizeof text,
                  "%.6g kg/m^3 gives the sample (%.6g kg) a weight impulse per step M g dt = "
                  "%.3g N s and a potential energy M g H = %.3g J: above %.0e, their squares "
                  "(the contact solver's norms, the energy balance) overflow, and the grains "
                  "would fall through the floor",
                  s.density, mass, impulse, energy, kMaxWeightScale);
    config.fail("material.density", text);
  }
  const double stress = mass * g / (sample.box_width * w.thickness); // Pa
  if (deposit && !(stress <= kMaxDepositWeightStress)) {
    std::snprintf(text, sizeof text,
                  "%.6g kg/m^3 gives the sample a weight of %.3g Pa on the floor (M g / (W e)): "
                  "above %.0e Pa, a thousandth of the strength that makes the deposit's glue "
                  "unbreakable (1e30 Pa), the impacts of the falling grains break it, and the "
                  "deposit slows or never comes to rest (docs/reliability.md, \"Physical "
                  "bounds\")",
                  s.density, stress, kMaxDepositWeightStress);
    config.fail("material.density", text);
  }
}

MeshedDeposit mesh_deposit(const OedometerScene& s, const SceneConfig& config) {
  const auto t0 = Clock::now();
  const PlacedGrains placed = place(s, config, read_grain_outlines(s.grains, config));
  MeshedDeposit out;
  out.raw = sample_of(mesh_grains(placed.outlines, s.grains, s.options.world.thickness, config));
  out.raw.box_width = s.placement.box_width;
  out.raw.thickness = s.options.world.thickness;
  out.top = placed.top;
  out.columns = placed.columns;
  out.pitch = placed.pitch;
  out.layer_gap = s.placement.gap_fraction * placed.max_diameter;
  out.mesh_s = seconds_since(t0);
  // The sample's weight and the loading's glue, checked before an hour of deposit (a breakable
  // deposit runs with the loading's glue).
  check_sample_weight(s, out.raw, out.top, !s.deposit_breakable, config);
  check_glue_damping(s.options.world, out.raw, s.density, s.compliance);
  return out;
}

// The loading's escape check (platen_loading.hpp) during the deposit: a particle whose centre
// went through the floor or a wall, or whose velocity is not finite, stops the deposit at once
// (it would otherwise run to deposit.max_duration, or on into the loading).
template <SceneWorld W>
void check_no_escape(const W& world, const OedometerScene& s, const PreparedSample& raw,
                     std::size_t n, double wall_height, std::int64_t steps) {
  const BoxBounds box{0.0, raw.box_width, 0.0, wall_height + raw.box_width};
  if (const std::optional<Escape> e = escaped_body(world, kFirstParticle, n, box, 0.0)) {
    throw ConfigError(escape_message(*e,
                                     "particle " + std::to_string(e->body - kFirstParticle) +
                                         " (body " + std::to_string(e->body) + ")",
                                     steps, world.time(), box, 0.0) +
                      " during the deposit: the grains went through the box (material.density = " +
                      std::to_string(s.density) +
                      " kg/m^3, solver.dt = " + std::to_string(s.options.world.dt) + " s)");
  }
}

// deposit.layer_height = H > 0: the grid's rows in layers of max(1, floor(H / pitch)) rows,
// bottom first; each layer's particles (a contiguous range: particles are numbered grain by
// grain, the grid row by row) enter the world once the ones before it are at rest, moved down so
// that their lowest vertex is the grid's gap above the highest deposited one. Returns the first
// particle of each layer and the particle count as the last entry; one layer without H (or
// without a grid).
std::vector<std::size_t> deposit_layers(const OedometerScene& s, const MeshedDeposit& meshed) {
  const PreparedSample& raw = meshed.raw;
  std::vector<std::size_t> first{0};
  if (s.deposit_layer_height > 0.0 && meshed.columns > 0) {
    const double rows = std::max(1.0, std::floor(s.deposit_layer_height / meshed.pitch));
    const double grains = rows * meshed.columns;
    const int grains_per_layer = grains < 1e9 ? static_cast<int>(grains) : 1'000'000'000;
    for (std::size_t p = 1; p < raw.particles.size(); ++p) {
      if (raw.particles[p].grain / grains_per_layer !=
          raw.particles[p - 1].grain / grains_per_layer) {
        first.push_back(p);
      }
    }
  }
  first.push_back(raw.particles.size());
  return first;
}

// The particles [begin, end) of `raw` and their interfaces, moved down by `drop` (m), as a
// sample of their own (interface particle indices from `begin`); `index` receives each of its
// interfaces' index in `raw`.
PreparedSample layer_of(const PreparedSample& raw, std::size_t begin, std::size_t end, double drop,
                        std::vector<std::size_t>& index) {
  PreparedSample layer;
  index.clear();
  const solver::Vec2 down{0.0, -drop};
  for (std::size_t p = begin; p < end; ++p) {
    layer.particles.push_back(raw.particles[p]);
    if (drop != 0.0) {
      for (solver::Vec2& v : layer.particles.back().vertices) v = v + down;
    }
  }
  for (std::size_t k = 0; k < raw.interfaces.size(); ++k) {
    const PreparedSample::Interface& f = raw.interfaces[k];
    if (f.a < begin || f.a >= end) continue; // interfaces join particles of one grain
    index.push_back(k);
    PreparedSample::Interface g = f;
    g.a = static_cast<std::uint32_t>(f.a - begin);
    g.b = static_cast<std::uint32_t>(f.b - begin);
    if (drop != 0.0) {
      g.start = g.start + down;
      g.end = g.end + down;
    }
    layer.interfaces.push_back(g);
  }
  return layer;
}

// Adds layer `l` of `layers` to the world (the first as meshed, the others dropped onto what is
// deposited) and appends where its interfaces went to `glued`.
template <SceneWorld W>
void add_layer(W& world, const MeshedDeposit& meshed, const std::vector<std::size_t>& layers,
               std::size_t l, const GlueMaterial& glue, GluedBodies& glued) {
  const PreparedSample& raw = meshed.raw;
  if (layers.size() == 2) { // one layer: the sample as meshed
    glued = add_glued_particles(world, raw, glue);
    return;
  }
  const std::size_t begin = layers[l], end = layers[l + 1];
  double drop = 0.0;
  if (l > 0) {
    double top = 0.0, bottom = 1e300;
    for (std::uint32_t b = kFirstParticle; b < kFirstParticle + begin; ++b) {
      for (const solver::Vec2& v : world_vertices(world.polygon(b), world.transform(b))) {
        top = std::max(top, v.y);
      }
    }
    for (std::size_t p = begin; p < end; ++p) {
      for (const solver::Vec2& v : raw.particles[p].vertices) bottom = std::min(bottom, v.y);
    }
    drop = std::max(0.0, bottom - (top + meshed.layer_gap));
  }
  std::vector<std::size_t> index;
  const GluedBodies part = add_glued_particles(world, layer_of(raw, begin, end, drop, index), glue);
  if (l == 0) {
    glued.first = part.first;
    glued.interface_index.assign(raw.interfaces.size(), -1);
    glued.edge_local.resize(raw.interfaces.size());
  }
  glued.count += part.count;
  for (std::size_t k = 0; k < index.size(); ++k) {
    glued.interface_index[index[k]] = part.interface_index[k];
    glued.edge_local[index[k]] = part.edge_local[k];
  }
}

template <SceneWorld W>
DepositOutcome deposit_sample(const OedometerScene& s, const MeshedDeposit& meshed,
                              const SceneConfig& config, const StopSignal& stop, bool interactive,
                              nlohmann::json& timing, const std::filesystem::path& out_dir) {
  const PreparedSample& raw = meshed.raw;
  timing["mesh_s"] = meshed.mesh_s;

  const auto t1 = Clock::now();
  const DepositSettings settings = deposit_settings(s);
  W world = make_world<W>(settings.options);
  const double wall_height = meshed.top * 1.5 + s.wall_thickness;
  add_box(world, raw.box_width, wall_height, s.wall_thickness);
  const std::vector<std::size_t> layers = deposit_layers(s, meshed);
  GluedBodies glued;
  std::size_t layer = 0;
  add_layer(world, meshed, layers, layer, settings.glue, glued);
  const double dt = s.options.world.dt;
  const auto rest_steps = static_cast<std::int64_t>(std::ceil(s.rest_duration / dt - 1e-9));
  const auto max_steps = static_cast<std::int64_t>(std::ceil(s.max_deposit / dt - 1e-9));
  std::int64_t quiet = 0;
  ProgressLine progress(interactive, s.max_deposit, "deposit");
  RestState rest;
  std::int64_t steps = 0;
  std::int64_t exported = 0;
  DepositOutcome out;
  // Free fall from rest reaches g dt = 4.9 mm/s after one step of 5e-4 s, above the default
  // rest speed of 1 mm/s, so the grains cannot be taken as at rest before they have fallen.
  for (;;) {
    if (quiet >= rest_steps) {
      if (++layer + 1 >= layers.size()) break;
      add_layer(world, meshed, layers, layer, settings.glue, glued); // the next layer falls
      quiet = 0;
    }
    const std::size_t n = layers[layer + 1];
    if (steps >= max_steps) fail_not_at_rest(world, s, config, raw, n);
    if (stop.requested()) {
      out.stopped = true;
      break;
    }
    const auto step_report = world.step();
    ++steps;
    check_no_escape(world, s, raw, n, wall_height, steps);
    if (s.deposit_contact_problems_every > 0 && steps % s.deposit_contact_problems_every == 0 &&
        exported < s.contact_problems_max) {
      write_contact_problem(
          out_dir, "deposit_step_" + std::to_string(steps), world.last_local_problem(),
          "fracture oedometer, deposit step " + std::to_string(steps),
          "nlgs (deposit settings), quad " + std::to_string(step_report.solve.quad));
      ++exported;
    }
    rest = rest_state(world, raw, n, s.rest_speed);
    const std::size_t grains = static_cast<std::size_t>(raw.particles[n - 1].grain) + 1;
    // floor(rest_fraction x grains): 0 at the default, every particle below the rest speed
    const auto allowed = static_cast<std::size_t>(s.rest_fraction * static_cast<double>(grains));
    quiet = rest.moving_grains <= allowed ? quiet + 1 : 0;
    char extra[160];
    std::snprintf(extra, sizeof extra, "of at most %.3g s, largest speed %.3g m/s%s%s",
                  s.max_deposit, rest.largest_speed,
                  s.rest_fraction > 0.0
                      ? (", " + std::to_string(rest.moving_grains) + " grains moving").c_str()
                      : "",
                  layers.size() > 2 ? layer_text(layer, layers.size() - 1).c_str() : "");
    progress.update(world.time(), steps, extra);
  }
  progress.finish();

  out.sample = raw;
  if (glued.count == raw.particles.size()) record_settled(world, glued, steps, out.sample);
  out.largest_speed = rest.largest_speed;
  out.moving_grains = rest.moving_grains;
  timing["deposit_s"] = seconds_since(t1);
  timing["deposit_layers"] = layers.size() - 1;
  timing["deposit_profile"] = profile_json(world.total_profile());
  timing["deposit_profile_cpu"] = profile_cpu_json(world.total_profile());
  timing["deposit_nlgs_row_visits"] = world.total_profile().row_visits;
  return out;
}

template DepositOutcome deposit_sample<solver::World>(const OedometerScene&, const MeshedDeposit&,
                                                      const SceneConfig&, const StopSignal&, bool,
                                                      nlohmann::json&,
                                                      const std::filesystem::path&);
template DepositOutcome deposit_sample<solver::FragmentWorld>(const OedometerScene&,
                                                              const MeshedDeposit&,
                                                              const SceneConfig&, const StopSignal&,
                                                              bool, nlohmann::json&,
                                                              const std::filesystem::path&);

} // namespace fracture::pipeline::detail
