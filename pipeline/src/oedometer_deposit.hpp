// The oedometer's deposit: outlines placed without overlap in the box (place_grains), meshed,
// and dropped under gravity, glue on, until every particle is at rest. The caller picks the
// world: the fragment world for an unbreakable deposit whatever the scene's method (its grains
// are rigid bodies), the scene's own for a breakable one (oedometer_scene.cpp).
//
// The deposit only prepares a packing, so it has its own NLGS settings (deposit.tolerance,
// deposit.max_iterations) and, unless deposit.breakable, unbreakable glue: grains dropped from
// the placement grid hit each other at up to ~1 m/s, and the impulsive contact forces of rigid
// impacts would break interfaces that the loading has not touched (441 of 12,855 in the paper
// sample at NLGS tolerance 1e-7). The side walls reach 1.5 times above the placed grains; there
// is no platen. Rest: every particle's |v| + |w| R (R: its largest vertex distance) below
// deposit.rest_speed (m/s) for deposit.rest_duration (s) in a row, or with
// deposit.rest_fraction = f > 0 every grain but at most floor(f x grains) of them (the grains
// deposited so far: a layer falls once the pile below is at rest by the same rule); not at rest
// within deposit.max_duration (s) is an error naming the fastest particle. With
// deposit.contact_problems_every = N > 0, every N-th deposit step's contact problem goes to
// OUT/contact_problems/deposit_step_<n>.hdf5 (FCLib with /fracture_rows), at most
// output.contact_problems_max files. With deposit.layer_height = H (m) the grid's rows are
// dropped in layers at most H tall, each once the one below is at rest, from the grid's gap
// above it: a sample taller than the paper's falls in layers from the paper's heights
// (docs/scaling.md).
// Particles keep their indices, so the sample's files are as with one layer.
// Internal to pipeline/src.
#pragma once

#include <nlohmann/json.hpp>

#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/run_control.hpp"
#include "fracture/pipeline/scene_config.hpp"

#include "oedometer_config.hpp"
#include "scene_world.hpp"

namespace fracture::pipeline::detail {

struct DepositOutcome {
  PreparedSample sample;         ///< the settled state (valid only when not stopped)
  bool stopped = false;          ///< a stop signal came before the sample came to rest
  double largest_speed = 0.0;    ///< m/s, the fastest particle's |v| + |w| R at the last step
  std::size_t moving_grains = 0; ///< grains with a particle at or above the rest speed then
};

// The grains placed in the box and meshed, before the deposit: what the mesher and the glue
// checks can refuse, done before the run directory is touched (oedometer_scene.cpp).
struct MeshedDeposit {
  PreparedSample raw;     ///< particles and interfaces as meshed, at their placed positions
  double top = 0.0;       ///< highest placed vertex, m
  int columns = 0;        ///< of the placement grid (0: as_given)
  double pitch = 0.0;     ///< of the placement grid, m
  double layer_gap = 0.0; ///< m between a layer's lowest vertex and the deposit below it
  double mesh_s = 0.0;
};

// Places and meshes the grains and checks the loading's glue and the sample's weight on them
// (check_sample_weight). Throws ConfigError (naming the key) for bad outlines, sizes or
// placement, or a density beyond the bounds.
MeshedDeposit mesh_deposit(const OedometerScene& s, const SceneConfig& config);

// Bounds on material.density, checked before anything runs (--check too), with the sample's
// mass M = density x particle areas x thickness, its top H (m) and the box width W:
//  - finite arithmetic: the weight's impulse per step M g dt (N s) and its potential energy
//    M g H (J) at most kMaxWeightScale = 1e100, so that their squares, which the contact
//    solver's norms and the energy balance form, stay far from overflow (density 1e160 made
//    the series NaN at its first row; 1e200 and 1e308 let the grains fall through the floor);
//  - when `deposit` (a deposit with unbreakable glue follows): the weight's mean stress on the
//    floor M g / (W e) at most kMaxDepositWeightStress = 1e27 Pa, a thousandth of the strength
//    (1e30 Pa) that makes the deposit's glue unbreakable: impacts of falling grains load the
//    glue far above the weight (on the small scene, density 1e26, 9.2e25 Pa: 2026 deposit
//    steps, as 1420-2029 at 2600 to 1e20 kg/m^3, nothing broken; 1e28, 9.2e27 Pa: 23 of the
//    2050 "unbreakable" interfaces broke and the deposit took 8520 steps; 1e30: not at rest
//    after 300 s of wall time; 1e40 to 1e140: refused at deposit.max_duration after a minute).
// Throws ConfigError naming material.density, the value and the bound.
inline constexpr double kMaxWeightScale = 1e100;        // N s, J
inline constexpr double kMaxDepositWeightStress = 1e27; // Pa
void check_sample_weight(const OedometerScene& s, const PreparedSample& sample, double top,
                         bool deposit, const SceneConfig& config);

// Deposits the meshed grains; adds "mesh_s" and "deposit_s" to `timing`. Throws ConfigError
// (naming the key) for a deposit that does not come to rest.
template <SceneWorld W>
DepositOutcome deposit_sample(const OedometerScene& s, const MeshedDeposit& meshed,
                              const SceneConfig& config, const StopSignal& stop, bool interactive,
                              nlohmann::json& timing, const std::filesystem::path& out_dir);

} // namespace fracture::pipeline::detail
