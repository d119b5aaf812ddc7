// The oedometric crushing scene (paper §3.2, Fig. 2; issue 6): its parts that tests and other
// scenes may reuse. pipeline/src/oedometer_scene.cpp runs the scene from its stages
// (oedometer_config, _deposit, _loading, _frames, _checkpoint in pipeline/src/);
// docs/oedometer.md lists every key with its unit.
//
// A run goes through three stages, each timed into summary.json:
//   prepare  outlines (files, a glob, or generated) placed without overlap in the box
//            (place_grains), meshed (mesh_assembly), deposited under gravity with cohesion on by
//            the same solver until at rest; the settled state is written as sample.json;
//   load     a new world is built from sample.json (so a run that loads a saved sample and one
//            that deposits its own start from the same doubles): fixed floor and side walls, a
//            rigid top platen driven by T(t) = sigma(t) e W (ramp at loading.stress_rate, then
//            held at loading.hold_stress);
//   output   series.csv, summary.json, the VTK series, pictures.
// Checkpoints are by replay: the run writes checkpoint.json (steps done, state hash at that step,
// frame times) at every checkpoint interval and on a clean stop; `fracture run --resume DIR`
// rebuilds the loading world from DIR/sample.json, steps silently up to the checkpoint, checks
// the state hash there, then continues writing. Steps are deterministic, so the resumed run ends
// bit-identical to an uninterrupted one. The alternative, serialising the solvers' full state
// (fragments, warm-start impulses, factorisations), would skip the replay's cost; it is not done.
#pragma once

#include "fracture/output/assembly_frames.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "fracture/geometry/vec2.hpp"

namespace fracture::pipeline {

/// A deposited sample: what sample.json holds. World frame, metres; the box's inner floor is
/// y = 0 between the side walls x = 0 and x = box_width.
struct PreparedSample {
  /// A convex piece: a whole particle, or one piece of a non-convex one (docs/mesher.md).
  struct Particle {
    int grain = 0;
    std::vector<Vec2> vertices; ///< world, counter-clockwise, metres
    /// The particle it is a piece of, -1 when every particle is one piece (its own index). The
    /// pieces of one particle are consecutive and glued by glue that never breaks
    /// (glued_particles.hpp).
    std::int64_t particle_id = -1;
  };
  struct Interface {
    std::uint32_t a = 0, b = 0; ///< particle indices
    Vec2 start, end;            ///< shared edge end points, world, metres
    Vec2 normal;                ///< unit, from a to b
    double length = 0.0;        ///< m
    double damage = 0.0;        ///< d after the deposit
    bool broken = false;        ///< broke during the deposit (not glued when loading)
  };
  double box_width = 0.0;      ///< m
  double thickness = 1.0;      ///< m
  double settled_height = 0.0; ///< highest particle vertex after the deposit, m
  int grains = 0;
  double deposit_time = 0.0; ///< simulated s
  std::int64_t deposit_steps = 0;
  std::vector<Particle> particles;
  std::vector<Interface> interfaces;

  /// Whether some particle is several pieces (its particles carry particle ids).
  bool has_pieces() const { return !particles.empty() && particles[0].particle_id >= 0; }
  /// The particle that piece p belongs to (p itself when every particle is one piece).
  std::int64_t particle_of(std::size_t p) const {
    return particles[p].particle_id >= 0 ? particles[p].particle_id : static_cast<std::int64_t>(p);
  }
};

/// Writes / reads sample.json (doubles round-trip exactly). read throws std::runtime_error
/// naming the file for a missing or malformed one.
void write_prepared_sample(const std::filesystem::path& file, const PreparedSample& sample);
PreparedSample read_prepared_sample(const std::filesystem::path& file);
/// The parsing half of read_prepared_sample, from text; `origin` names the file in messages.
PreparedSample parse_prepared_sample(std::string_view text, const std::string& origin);

/// What checkpoint.json holds (oedometer_scene.cpp writes it at each checkpoint interval).
struct OedometerCheckpoint {
  std::int64_t steps = 0;
  std::uint64_t state_hash = 0;
  std::vector<double> frame_times;
  /// The VTK frame files those frames are made of (output::kFrameParts per frame: name in
  /// DIR/vtk, size, checksum), checked by a resume before it lists them again; empty in
  /// checkpoints written before format 4, whose frames are checked for completeness only.
  std::vector<output::FrameFile> frame_files;
  /// The saved state beside it (`state.bin`: the world's and the loading's state, restored by
  /// `--resume` in place of the replay); empty for a replay-only checkpoint. Its size (bytes)
  /// and FNV-1a 64 checksum, checked before it is read.
  std::string state_file;
  std::uint64_t state_size = 0, state_checksum = 0;
  /// The build that wrote it (pipeline/src/build_identity.hpp); empty in checkpoints written
  /// before the field existed.
  std::string build;
  /// What the run's processes had cost when it was written, the writing one included (wall and
  /// CPU seconds, process count; `cost_complete` false when an earlier one's was not
  /// recorded). `cost_recorded` false in checkpoints written before the field existed. Not
  /// under the checksum: no resume depends on it.
  bool cost_recorded = false, cost_complete = true;
  double cost_wall_s = 0.0, cost_cpu_s = 0.0;
  std::int64_t cost_processes = 0;
};

/// Reads DIR/checkpoint.json; throws ConfigError naming the file when missing or malformed.
OedometerCheckpoint read_oedometer_checkpoint(const std::filesystem::path& dir);

/// Files of a directory whose name matches `pattern`'s last component ('*' any run of
/// characters, '?' one character), sorted. The directory part has no wildcards.
std::vector<std::filesystem::path> glob_files(const std::filesystem::path& pattern);

} // namespace fracture::pipeline
