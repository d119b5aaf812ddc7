#include "oedometer_checkpoint.hpp"

#include "fracture/mesher/input_file.hpp"
#include "fracture/output/atomic_file.hpp"
#include "fracture/output/json_file.hpp"
#include "fracture/pipeline/scene_config.hpp"

#include <cstdint>

#include <nlohmann/json.hpp>

#include <fstream>

namespace fracture::pipeline::detail {

void write_checkpoint(const std::filesystem::path& dir, const Checkpoint& c) {
  nlohmann::json j;
  j["format"] = "fracture oedometer checkpoint 1 (replay)";
  j["steps"] = c.steps;
  j["state_hash"] = std::to_string(c.state_hash);
  j["frame_times"] = c.frame_times;
  output::write_file_atomically(dir / "checkpoint.json", j.dump(1) + "\n");
}

Checkpoint read_checkpoint(const std::filesystem::path& dir, std::int64_t total_steps) {
  Checkpoint c = read_oedometer_checkpoint(dir);
  if (c.steps > total_steps) {
    throw ConfigError(
        "--resume: " + (dir / "checkpoint.json").string() + ": steps = " + std::to_string(c.steps) +
        " is beyond the scene's last step (" + std::to_string(total_steps) + " loading steps)");
  }
  return c;
}

} // namespace fracture::pipeline::detail

namespace fracture::pipeline {

OedometerCheckpoint read_oedometer_checkpoint(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "checkpoint.json";
  if (!std::filesystem::exists(file))
    throw ConfigError("--resume: " + file.string() + " not found");
  OedometerCheckpoint c;
  std::int64_t steps = 0;
  try {
    // Size-capped like every input file (mesher/input_file.hpp).
    const nlohmann::json j = nlohmann::json::parse(mesher::read_input_file(file, "checkpoint"));
    // Any integer, so that a negative count gets its own message below (get<> of 1e20 is UB).
    steps = output::json_integer(j.at("steps"), "steps", INT64_MIN, INT64_MAX);
    c.state_hash = std::stoull(j.at("state_hash").get<std::string>());
    c.frame_times = j.at("frame_times").get<std::vector<double>>();
  } catch (const std::exception& e) {
    throw ConfigError("--resume: " + file.string() + " is malformed: " + e.what());
  }
  if (steps < 0) {
    throw ConfigError("--resume: " + file.string() + ": steps = " + std::to_string(steps) +
                      " is negative");
  }
  c.steps = steps;
  return c;
}

} // namespace fracture::pipeline
