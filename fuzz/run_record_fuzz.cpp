// run.json (pipeline/src/run_control.cpp): any bytes give a run record or a
// std::runtime_error naming the file.
#include "fracture/pipeline/run_control.hpp"

#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto record = fracture::pipeline::parse_run_record(text, "fuzz/run.json");
    if (record.scene.empty()) std::abort();
  } catch (const std::runtime_error&) {
  }
  return 0;
}
