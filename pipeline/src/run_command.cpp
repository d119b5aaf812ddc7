// `fracture run SCENE.toml [--set KEY=VALUE]... [--out DIR]`: reads the scene, picks the
// runner for its `kind`, and lets it write its results into DIR (default runs/<scene name>).
// The command is kept as DIR/run.json; `fracture run --resume DIR` repeats it on the same DIR
// for the kinds that checkpoint (oedometer).
#include "fracture/pipeline/commands.hpp"
#include "fracture/pipeline/scenes.hpp"

#include "fracture/output/atomic_file.hpp"
#include "fracture/output/json_file.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <fstream>

#include <iostream>
#include <map>
#include <memory>
#include <string>

#include <unistd.h>

namespace fracture::pipeline {
namespace {

using SceneRunner = void (*)(const SceneConfig&, const RunContext&);

// Every scene kind, by the value of its `kind` key.
const std::map<std::string, SceneRunner>& scene_kinds() {
  static const std::map<std::string, SceneRunner> kinds = {
      {"interface", run_interface_scene},
      {"pile", run_pile_scene},
      {"grain_crush", run_grain_crush_scene},
      {"oedometer", run_oedometer_scene},
  };
  return kinds;
}

struct RunOptions {
  std::string scene;
  std::vector<std::string> overrides;
  std::string out;
  std::string resume; ///< run directory to continue
};

// The command that started a run, kept in its directory so that --resume can repeat it.
const char* const kRunFile = "run.json";

void run(RunOptions options) {
  if (!options.resume.empty()) {
    if (!options.scene.empty() || !options.overrides.empty() || !options.out.empty()) {
      throw ConfigError("--resume DIR takes the scene and overrides from DIR/run.json; give no "
                        "scene, --set or --out with it");
    }
    const std::filesystem::path file = std::filesystem::path(options.resume) / kRunFile;
    std::ifstream in(file);
    if (!in) throw ConfigError("--resume: " + file.string() + " not found (not a run directory)");
    try {
      const nlohmann::json j = nlohmann::json::parse(in);
      options.scene = j.at("scene").get<std::string>();
      options.overrides = j.at("overrides").get<std::vector<std::string>>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError("--resume: " + file.string() + " is malformed: " + e.what());
    }
    options.out = options.resume;
  }
  if (options.scene.empty()) throw ConfigError("a scene file (or --resume DIR) is required");
  const SceneConfig config = SceneConfig::load(options.scene, options.overrides);
  const std::string kind = config.string("kind");
  const auto runner = scene_kinds().find(kind);
  if (runner == scene_kinds().end()) {
    std::string known;
    for (const auto& [name, _] : scene_kinds()) known += (known.empty() ? "" : ", ") + name;
    config.fail("kind", "unknown scene kind '" + kind + "': expected one of " + known);
  }
  RunContext context;
  context.out_dir = options.out.empty()
                        ? std::filesystem::path("runs") / std::filesystem::path(options.scene).stem()
                        : std::filesystem::path(options.out);
  context.interactive = ::isatty(STDERR_FILENO) != 0;
  context.resume = !options.resume.empty();
  if (context.resume && kind != "oedometer") {
    config.fail("kind", "scene kind '" + kind + "' cannot be resumed (only oedometer runs can)");
  }
  std::filesystem::create_directories(context.out_dir);
  if (!context.resume) {
    const nlohmann::json j = {
        {"scene", std::filesystem::absolute(options.scene).string()}, {"overrides", options.overrides}};
    output::write_json_atomically(context.out_dir / kRunFile, j);
  }
  runner->second(config, context);
  std::cout << "results in " << context.out_dir.string() << "/summary.json\n";
}

} // namespace

void add_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Run a scene file (TOML) and write its results");
  cmd->add_option("scene", options->scene, "Scene file (TOML)")->check(CLI::ExistingFile);
  cmd->add_option("--set", options->overrides,
                  "Override a scene key: KEY=VALUE, dotted key, VALUE read as TOML "
                  "(a bare word is a string); repeatable")
      ->take_all();
  cmd->add_option("--out", options->out, "Run directory (default runs/<scene name>)");
  cmd->add_option("--resume", options->resume,
                  "Continue the interrupted run in DIR (oedometer scenes) from its checkpoint")
      ->check(CLI::ExistingDirectory);
  cmd->callback([options] { run(*options); });
}

} // namespace fracture::pipeline
