// What several scene kinds share (grain_crush_scene.cpp, oedometer_scene.cpp, pile_scene.cpp):
// reading and checking the solver keys of the crushing scenes, the stage profile as written into
// summary.json, and the fragments of a world as connected components of intact interfaces.
// Internal to pipeline/src; no public header includes it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "fracture/pipeline/scene_config.hpp"
#include "fracture/solver/fragment_world.hpp"
#include "fracture/solver/interface_law.hpp"
#include "fracture/solver/nscd.hpp"

namespace fracture::pipeline::detail {

// solver.method: "fragment" (the default) or "particle".
std::string read_solver_method(const SceneConfig& config);

// solver.damage_update (default "exact"), solver.fracture_policy ("defer") and solver.hinges
// ("joint") and solver.force_threads (2; threads of the fragment method's interface-force
// stage, same results for any count) into `options`; a bad value fails naming its key.
void read_solver_policies(const SceneConfig& config, solver::FragmentWorldOptions& options);

// Fails on solver.compliance when a glue compliance is asked of the fragment method (its
// interfaces are rigid by construction).
void check_compliance_method(const SceneConfig& config, double compliance,
                             const std::string& method);

// The checks after every key is read: no unused key, a valid law and solver options, a damage
// update that is stable at dt, and at most 1e8 steps over `duration` (named `duration_key` in
// the message).
void check_solver_setup(const SceneConfig& config, const law::Material& material,
                        const solver::FragmentWorldOptions& options, double duration,
                        std::string_view duration_key);

// Seconds per solver stage, as written into summary.json ("<stage>_s" keys, step_profile.hpp;
// the same keys for both solvers, 0 for a stage the solver does not need).
nlohmann::json profile_json(const solver::Profile& p);

// Connected components of the particles first_particle .. first_particle + particles - 1
// through intact interfaces (the same for both solvers), as compact ids in particle order;
// `count`, when given, receives the number of components.
std::vector<std::int64_t> fragment_ids(std::size_t particles,
                                       std::span<const solver::GluedInterface> glue,
                                       std::uint32_t first_particle, std::size_t* count);

} // namespace fracture::pipeline::detail
