// Poisson-disk sampling of a polygon (Bridson, "Fast Poisson disk sampling in arbitrary
// dimensions", SIGGRAPH sketches 2007): points at least `spacing` apart, grown from one random
// point by trying candidates in the annulus [spacing, 2 spacing] around active points until no
// active point can place another. A background grid of cell spacing/sqrt(2) holds at most one
// point per cell, so each test looks at 5x5 cells and the whole run is O(n).
//
// Candidates are drawn by rejection in a square (no sin/cos), so the samples depend only on
// the seed and IEEE arithmetic. The region must be connected (the mesher passes convex
// outlines): growth from a single point cannot jump gaps wider than 2 spacing.
#pragma once

#include <cstdint>
#include <vector>

#include "fracture/mesher/geometry.hpp"

namespace fracture::mesher {

/// Samples inside `polygon` (CCW, metres) at least `spacing` (metres) apart and at least
/// `boundary_margin` (metres) from its edges, in the order they were accepted. Deterministic
/// for a seed. Always at least one point (the centroid if the polygon is thinner than twice
/// the margin).
std::vector<Point> poisson_disk_samples(const std::vector<Point>& polygon, double spacing,
                                        std::uint64_t seed, double boundary_margin = 0.0,
                                        int candidates_per_point = 30);

} // namespace fracture::mesher
