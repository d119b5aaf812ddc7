// Grain outlines: reading WKT files, validating and cleaning them (shapes/README.md gives the
// format). Reading never silently changes a shape: every fix (closing vertex, repeated or
// collinear vertices, clockwise order) is recorded in the outline's warnings, and everything
// that cannot be fixed harmlessly (too few vertices, zero area, self-intersection, holes,
// unreadable text) throws MesherError naming the file, the line and the grain.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "fracture/mesher/geometry.hpp"

namespace fracture::mesher {

/// The most vertices one outline may have (a WKT ring with more is refused): the
/// self-intersection test is quadratic, and real grains have tens to hundreds.
inline constexpr std::size_t max_outline_vertices = 10000;

/// Any input the mesher cannot use; what() is the full message, ready to print.
class MesherError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A grain outline: a simple polygon without holes.
struct Outline {
  std::vector<Point> vertices;       ///< counter-clockwise, no closing repeat, metres
  std::string source;                ///< where it came from, for messages: "f.wkt:3: grain #1"
  std::vector<std::string> warnings; ///< what reading changed (empty when nothing)
};

/// Reads every POLYGON (and every polygon of a MULTIPOLYGON) in a WKT file, in file order.
/// Throws MesherError if the file cannot be read or exceeds max_input_file_bytes
/// (input_file.hpp), holds no polygon, or any polygon is bad. A UTF-8 byte order mark at the
/// start is skipped.
std::vector<Outline> read_outlines(const std::filesystem::path& file);

/// Same from text; `origin` stands for the file name in messages.
std::vector<Outline> parse_outlines(std::string_view text, std::string_view origin);

/// Validates and cleans one ring (vertices in metres, closing repeat optional): removes
/// repeated and collinear (straight-through) vertices, makes the order counter-clockwise, and
/// refuses fewer than three distinct vertices, zero or tiny area, and self-intersections.
/// `source` prefixes every message and warning.
Outline clean_outline(std::vector<Point> ring, std::string source);

/// True when every corner turns left (a counter-clockwise convex polygon); otherwise sets
/// `reflex_vertex` to the first corner that does not.
bool is_convex(const std::vector<Point>& ccw_polygon, std::size_t* reflex_vertex = nullptr);

/// WKT text, one "POLYGON ((x y, ...))" line per outline (closed ring, 17 significant digits).
std::string to_wkt(const std::vector<Point>& polygon);

} // namespace fracture::mesher
