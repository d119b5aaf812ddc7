// The stages of one Moreau–Jean step, the same list for both worlds, and the wall-clock
// profile indexed by them.
//
// World (particle level, particle_world.hpp) and FragmentWorld (fragment level, fragment_world.hpp)
// run the same numbered stages; a stage that a world does not need takes no time in it:
//   0 topology          group particles into the bodies of the contact problem (fragments;
//                       World: every particle is its own body, nothing to do)
//   1 free_velocity     v_free = v- + h M^-1 F and the predicted configuration q_m
//   2 broad_phase       candidate particle pairs on q_m (BroadPhase)
//   3 narrow_phase      contact manifolds of those pairs (collide_polygons)
//   4 prepare           constraint rows: interface rows, then contact points (ContactProblem)
//   5 warm_start        rows start from the previous step's impulses
//   6 iterate           the contact solver (NLGS) on the rows
//   7 integrate         q+ = q- + h ((1 - theta) v- + theta v+)
//   8 interface_forces  each intact interface's force over the step (World: its row's impulse;
//                       FragmentWorld: least complementary energy inside each fragment)
//   9 update_damage     the interface law with those forces; fractures at the step's end
//  10 split             fragments whose interfaces broke fall apart (World: nothing; a broken
//                       interface simply becomes a contact pair) and, with the `resolve`
//                       fracture policy, the restarts of the step
//  11 store_impulses    contact impulses kept for the next warm start
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace fracture::solver {

enum class Stage : std::uint8_t {
  topology,
  free_velocity,
  broad_phase,
  narrow_phase,
  prepare,
  warm_start,
  iterate,
  integrate,
  interface_forces,
  update_damage,
  split,
  store_impulses,
};
inline constexpr std::size_t kStageCount = 12;

/// The stage's name as it appears in summaries ("broad_phase").
std::string_view stage_name(Stage stage);

/// Wall-clock seconds per stage of one step, or of a whole run (operator+=), and the CPU
/// seconds of the process (every thread: the force stage's pool too) over the same stages.
/// state.bin keeps the wall clock only: after a restore, `cpu` covers the steps of this process.
struct Profile {
  std::array<double, kStageCount> seconds{}; ///< per stage, s (wall)
  double total = 0.0;                        ///< whole step, s (>= the sum of the stages)
  std::array<double, kStageCount> cpu{};     ///< per stage, s of process CPU time
  /// NLGS row updates of the contact solves (NlgsReport::row_visits; a restarted step's
  /// solves all counted): the work that `iterate` spends its time on.
  std::uint64_t row_visits = 0;

  double& operator[](Stage s) { return seconds[static_cast<std::size_t>(s)]; }
  double operator[](Stage s) const { return seconds[static_cast<std::size_t>(s)]; }
  Profile& operator+=(const Profile& o) {
    for (std::size_t k = 0; k < kStageCount; ++k) {
      seconds[k] += o.seconds[k];
      cpu[k] += o.cpu[k];
    }
    total += o.total;
    row_visits += o.row_visits;
    return *this;
  }
};

} // namespace fracture::solver
