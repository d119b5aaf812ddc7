// Replay checkpoints of an oedometer run (checkpoint.json in the run directory): the loading
// steps done, the state hash at that step and the times of the VTK frames written so far.
// `fracture run --resume DIR` replays the steps silently and checks the hash (oedometer.hpp).
//
// read_checkpoint refuses a checkpoint that this scene cannot continue: a negative step count,
// or one beyond the scene's last step (a checkpoint of a longer run, or an edited file); the
// message names the file and the value.
// Internal to pipeline/src.
#pragma once

#include "fracture/pipeline/oedometer.hpp"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace fracture::pipeline::detail {

using Checkpoint = OedometerCheckpoint; ///< declared in oedometer.hpp (the fuzz target reads it)

void write_checkpoint(const std::filesystem::path& dir, const Checkpoint& checkpoint);

// Reads DIR/checkpoint.json; `total_steps`: the scene's loading steps. Throws ConfigError.
Checkpoint read_checkpoint(const std::filesystem::path& dir, std::int64_t total_steps);

} // namespace fracture::pipeline::detail
