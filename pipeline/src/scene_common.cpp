#include "scene_common.hpp"

#include "fracture/solver/topology.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace fracture::pipeline::detail {

std::string read_solver_method(const SceneConfig& config) {
  std::string method = config.string_or("solver.method", "fragment");
  if (method != "fragment" && method != "particle") {
    config.fail("solver.method", "expected 'fragment' or 'particle', found '" + method + "'");
  }
  return method;
}

void read_solver_policies(const SceneConfig& config, solver::FragmentWorldOptions& options) {
  try {
    options.world.damage_update =
        law::parse_damage_update(config.string_or("solver.damage_update", "exact"));
  } catch (const std::invalid_argument& e) {
    config.fail("solver.damage_update", e.what());
  }
  try {
    options.fracture =
        solver::parse_fracture_policy(config.string_or("solver.fracture_policy", "defer"));
  } catch (const std::invalid_argument& e) {
    config.fail("solver.fracture_policy", e.what());
  }
  try {
    options.hinges = solver::parse_hinge_policy(config.string_or("solver.hinges", "joint"));
  } catch (const std::invalid_argument& e) {
    config.fail("solver.hinges", e.what());
  }
  // Threads of the fragment method's interface-force stage. The results are the same bits for
  // any count, so the default uses both cores of the reference machine.
  const std::int64_t threads = config.integer_or("solver.force_threads", 2);
  if (threads < 1 || threads > 256) {
    config.fail("solver.force_threads", "expected an integer in [1, 256], found " +
                                            std::to_string(threads));
  }
  options.force_threads = static_cast<int>(threads);
}

void check_compliance_method(const SceneConfig& config, double compliance,
                             const std::string& method) {
  if (compliance > 0.0 && method == "fragment") {
    config.fail("solver.compliance", "the fragment method has rigid interfaces by construction; "
                                     "glue compliance is a particle-method option");
  }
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
  if (duration / w.dt > 1e8) {
    config.fail("solver.dt", std::string(duration_key) + " / dt exceeds 1e8 steps");
  }
}

nlohmann::json profile_json(const solver::Profile& p) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t k = 0; k < solver::kStageCount; ++k) {
    const auto stage = static_cast<solver::Stage>(k);
    j[std::string(solver::stage_name(stage)) + "_s"] = p[stage];
  }
  j["total_s"] = p.total;
  return j;
}

std::vector<std::int64_t> fragment_ids(std::size_t particles,
                                       std::span<const solver::GluedInterface> glue,
                                       std::uint32_t first_particle, std::size_t* count) {
  solver::DisjointSets sets(particles);
  for (const solver::GluedInterface& g : glue) {
    if (g.intact) sets.unite(g.body_a - first_particle, g.body_b - first_particle);
  }
  std::vector<std::int64_t> id(particles, -1), compact(particles, -1);
  std::int64_t next = 0;
  for (std::uint32_t p = 0; p < particles; ++p) {
    const std::uint32_t root = sets.find(p);
    if (compact[root] < 0) compact[root] = next++;
    id[p] = compact[root];
  }
  if (count) *count = static_cast<std::size_t>(next);
  return id;
}

} // namespace fracture::pipeline::detail
