// Irregular rock-like grain outlines for tests and scenes (`fracture shapes generate`, the
// oedometer pipeline). Each outline is a convex polygon whose vertices lie on a circle of a
// random diameter in [diameter_min, diameter_max], at irregular angles: the gaps between
// successive vertices are drawn uniformly in [0.1, 1.9] (relative), rescaled to 2 pi, and
// redrawn if one exceeds 0.9 pi, so the circle stays the outline's smallest enclosing circle.
// Inscribed in a 5.5 cm circle such outlines have on average 14.9 cm^2 with 5 vertices,
// 17.0 cm^2 with 6 and 18.6 cm^2 with 7: vertices 5:6 give the paper's 16-17 cm^2 grains.
//
// Randomness: Random (std::mt19937_64 with our own conversions), so the draws are the same
// on every platform; coordinates then use std::cos / std::sin, exact to libm's last bit.
#pragma once

#include <cstdint>
#include <vector>

#include "fracture/mesher/outline.hpp"

namespace fracture::mesher {

/// The most outlines one call generates (`fracture shapes generate --count`).
inline constexpr int max_generated_outlines = 1'000'000;

struct OutlineGeneratorOptions {
  int count = 75;             ///< number of outlines
  double diameter_min = 0.05; ///< metres
  double diameter_max = 0.06; ///< metres
  int vertices_min = 5;       ///< >= 3
  int vertices_max = 6;       ///< >= vertices_min
  std::uint64_t seed = 1;
  /// Accepted outline areas, m^2: a grain (diameter, vertex count and angles) is redrawn until
  /// its area falls in [area_min, area_max]. 0 and 0 accept every area. The paper's grains
  /// (16-17 cm^2 in 5-6 cm circles, 60-70 particles of 5.5 mm each) need such a band: the
  /// diameter range alone spreads areas by +-18%.
  double area_min = 0.0;
  double area_max = 0.0;
  /// Circle centres: false puts every outline at the origin; true lays them on a square grid
  /// of pitch 1.1 * diameter_max, row by row, so they can be viewed side by side.
  bool grid_layout = true;
};

struct GeneratedOutline {
  Outline outline;       ///< validated, counter-clockwise
  Point centre;          ///< circle centre, metres
  double diameter = 0.0; ///< circle diameter, metres
};

/// Throws MesherError for inconsistent options (also: a count above max_generated_outlines,
/// more vertices than max_outline_vertices, diameters whose areas overflow or underflow), or
/// when 10000 draws in a row miss the area band (it is out of reach of the diameters and
/// vertex counts).
std::vector<GeneratedOutline> generate_outlines(const OutlineGeneratorOptions& options);

} // namespace fracture::mesher
