#include "oedometer_checkpoint.hpp"

#include "fracture/output/atomic_file.hpp"
#include "fracture/pipeline/scene_config.hpp"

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
  const std::filesystem::path file = dir / "checkpoint.json";
  std::ifstream in(file);
  if (!in) throw ConfigError("--resume: " + file.string() + " not found");
  Checkpoint c;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    c.steps = j.at("steps").get<std::int64_t>();
    c.state_hash = std::stoull(j.at("state_hash").get<std::string>());
    c.frame_times = j.at("frame_times").get<std::vector<double>>();
  } catch (const std::exception& e) {
    throw ConfigError("--resume: " + file.string() + " is malformed: " + e.what());
  }
  if (c.steps < 0) {
    throw ConfigError("--resume: " + file.string() + ": steps = " + std::to_string(c.steps) +
                      " is negative");
  }
  if (c.steps > total_steps) {
    throw ConfigError("--resume: " + file.string() + ": steps = " + std::to_string(c.steps) +
                      " is beyond the scene's last step (" + std::to_string(total_steps) +
                      " loading steps)");
  }
  return c;
}

} // namespace fracture::pipeline::detail
