// JSON form of the shared point type: fracture::Vec2 as [x, y], the form the files had when the
// points were std::array<double, 2>, so sample.json and the picture files read as before.
// Declared in namespace fracture so that nlohmann::json finds them by argument-dependent lookup.
#pragma once

#include <array>

#include <nlohmann/json.hpp>

#include "fracture/geometry/vec2.hpp"

namespace fracture {

inline void to_json(nlohmann::json& j, const Vec2& v) {
  j = nlohmann::json::array({v.x, v.y});
}
/// As get<std::array<double, 2>>(): the same errors for a value that is not a pair of numbers.
inline void from_json(const nlohmann::json& j, Vec2& v) {
  const auto a = j.get<std::array<double, 2>>();
  v = {a[0], a[1]};
}

} // namespace fracture
