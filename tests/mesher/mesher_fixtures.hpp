// Shared helpers for the mesher tests: the shipped example grain, and brute-force geometry
// (convex clipping, point-to-polygon distance) written independently of mesher/src so the
// tests are a second way of computing what the mesher computes.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "fracture/mesher/geometry.hpp"
#include "fracture/mesher/outline.hpp"

namespace fracture::mesher::testing {

inline std::string shapes_dir() {
  return FRACTURE_SHAPES_DIR;
}

/// shapes/grain_55mm.wkt: an irregular hexagon inscribed in a 5.5 cm circle, 16.0 cm^2.
inline Outline example_grain() {
  return read_outlines(shapes_dir() + "/grain_55mm.wkt").at(0);
}

/// A hand-written outline (literal coordinates, no trigonometry anywhere).
inline Outline literal_outline() {
  return parse_outlines("POLYGON ((0 0, 0.031 -0.004, 0.047 0.012, 0.041 0.033, 0.012 0.041, "
                        "-0.006 0.022, 0 0))",
                        "literal")
      .at(0);
}

/// Part of `subject` inside the convex CCW polygon `clip` (Sutherland-Hodgman, edge by edge).
inline std::vector<Point> intersect_convex(std::vector<Point> subject,
                                           const std::vector<Point>& clip) {
  for (std::size_t e = 0; e < clip.size() && !subject.empty(); ++e) {
    const Point a = clip[e], b = clip[(e + 1) % clip.size()];
    const auto side = [&](Point p) {
      return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    };
    std::vector<Point> out;
    for (std::size_t k = 0; k < subject.size(); ++k) {
      const Point p = subject[k], q = subject[(k + 1) % subject.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0) out.push_back(p);
      if ((sp >= 0) != (sq >= 0)) {
        const double t = sp / (sp - sq);
        out.push_back({p.x + t * (q.x - p.x), p.y + t * (q.y - p.y)});
      }
    }
    subject = std::move(out);
  }
  return subject;
}

/// Signed distance from p to the line of edge (a, b), positive on the left.
inline double left_distance(Point a, Point b, Point p) {
  return ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)) / std::hypot(b.x - a.x, b.y - a.y);
}

inline double distance(Point a, Point b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

} // namespace fracture::mesher::testing
