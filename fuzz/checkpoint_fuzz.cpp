// checkpoint.json (pipeline/src/oedometer_scene.cpp): read through the file, as --resume reads
// it; any bytes give a checkpoint or a ConfigError naming the file.
#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/scene_config.hpp"

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() /
             ("fracture_checkpoint_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() /
                                      ("fracture_checkpoint_fuzz_" + std::to_string(::getpid())),
                                  ec);
    });
    return d;
  }();
  {
    std::ofstream out(dir / "checkpoint.json", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    (void)fracture::pipeline::read_oedometer_checkpoint(dir);
  } catch (const fracture::pipeline::ConfigError&) {
  }
  return 0;
}
