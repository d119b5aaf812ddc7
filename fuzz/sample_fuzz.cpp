// sample.json (pipeline/src/oedometer_sample.cpp): any bytes give a sample or a
// std::runtime_error naming the file.
#include "fracture/pipeline/oedometer.hpp"

#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto sample = fracture::pipeline::parse_prepared_sample(text, "fuzz/sample.json");
    for (const auto& i : sample.interfaces) {
      if (i.a >= sample.particles.size() || i.b >= sample.particles.size()) std::abort();
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
