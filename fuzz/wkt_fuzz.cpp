// WKT outlines (mesher/src/outline.cpp): any bytes either parse into valid outlines or throw
// MesherError; never a crash, a hang, or an outline that breaks the documented invariants.
#include "fracture/mesher/outline.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    for (const auto& outline : fracture::mesher::parse_outlines(text, "fuzz.wkt")) {
      // What every user of an outline relies on: at least three vertices, counter-clockwise,
      // a finite positive area and inertia.
      const double area = fracture::mesher::signed_area(outline.vertices);
      if (outline.vertices.size() < 3 || !std::isfinite(area) || !(area > 0.0)) std::abort();
      const double inertia = fracture::mesher::polar_inertia_per_mass(outline.vertices);
      if (!std::isfinite(inertia) || !(inertia > 0.0)) std::abort();
    }
  } catch (const fracture::mesher::MesherError&) {
  }
  return 0;
}
