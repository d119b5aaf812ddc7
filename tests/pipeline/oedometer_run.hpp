// Runs an oedometer scene in-process into a folder and returns its summary.json: the call the
// oedometer test suites share. Header-only.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fracture/pipeline/scene_config.hpp"
#include "fracture/pipeline/scenes.hpp"

namespace fracture::pipeline::testing {

inline nlohmann::json run_oedometer(const std::filesystem::path& scene,
                                    const std::vector<std::string>& overrides,
                                    const std::filesystem::path& dir, bool resume = false,
                                    bool replay = false,
                                    const std::filesystem::path& branch_from = {}) {
  RunContext context;
  context.out_dir = dir;
  context.resume = resume;
  context.replay = replay;
  context.branch_from = branch_from;
  run_oedometer_scene(SceneConfig::load(scene, overrides), context);
  std::ifstream in(dir / "summary.json");
  return nlohmann::json::parse(in);
}

} // namespace fracture::pipeline::testing
