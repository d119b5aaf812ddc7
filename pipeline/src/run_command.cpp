// `fracture run SCENE.toml [--set KEY=VALUE]... [--out DIR]`: reads the scene, picks the
// runner for its `kind`, and lets it write its results into DIR (default runs/<scene name>).
#include "fracture/pipeline/commands.hpp"
#include "fracture/pipeline/scenes.hpp"

#include <CLI/CLI.hpp>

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
  };
  return kinds;
}

struct RunOptions {
  std::string scene;
  std::vector<std::string> overrides;
  std::string out;
};

void run(const RunOptions& options) {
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
  std::filesystem::create_directories(context.out_dir);
  runner->second(config, context);
  std::cout << "results in " << context.out_dir.string() << "/summary.json\n";
}

} // namespace

void add_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Run a scene file (TOML) and write its results");
  cmd->add_option("scene", options->scene, "Scene file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", options->overrides,
                  "Override a scene key: KEY=VALUE, dotted key, VALUE read as TOML "
                  "(a bare word is a string); repeatable")
      ->take_all();
  cmd->add_option("--out", options->out, "Run directory (default runs/<scene name>)");
  cmd->callback([options] { run(*options); });
}

} // namespace fracture::pipeline
