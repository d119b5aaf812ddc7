// `fracture`: from grain outlines to crushed samples. Each subcommand lives in its own file;
// errors reach here as exceptions and leave with a one-line message and exit code 1.
#include "fracture/pipeline/commands.hpp"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"fracture: rigid particles glued by damaging interfaces (NSCD)"};
  app.require_subcommand(1);
  fracture::pipeline::add_run_command(app);
  fracture::pipeline::add_mesh_command(app);
  fracture::pipeline::add_shapes_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "fracture: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
