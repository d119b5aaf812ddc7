// The oedometer's bodies, by index: 0 floor, 1 left wall, 2 right wall (all fixed), then the
// particles from kFirstParticle on, then (loading only) the platen. The box's inner floor is
// y = 0 between the side walls x = 0 and x = W; walls are box.wall_thickness thick.
// Internal to pipeline/src.
#pragma once

#include <cstdint>

#include "platen_loading.hpp"
#include "scene_world.hpp"

namespace fracture::pipeline::detail {

inline constexpr std::uint32_t kFloor = 0, kLeftWall = 1, kRightWall = 2, kFirstParticle = 3;

// Floor and side walls (bodies 0, 1, 2) of inner width `width`, walls up to `height` (m).
template <SceneWorld W> void add_box(W& world, double width, double height, double wall_thickness) {
  const double t = wall_thickness;
  world.add_body(box_body(-t, -t, width + t, 0.0, solver::BodyKind::fixed, 1.0));
  world.add_body(box_body(-t, 0.0, 0.0, height, solver::BodyKind::fixed, 1.0));
  world.add_body(box_body(width, 0.0, width + t, height, solver::BodyKind::fixed, 1.0));
}

} // namespace fracture::pipeline::detail
