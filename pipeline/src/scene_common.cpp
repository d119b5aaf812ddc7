#include "scene_common.hpp"

#include <algorithm>
#include <numeric>

namespace fracture::pipeline::detail {

nlohmann::json profile_json(const solver::Profile& p) {
  return {{"free_velocity_s", p.free_velocity},   {"broad_phase_s", p.broad_phase},
          {"narrow_phase_s", p.narrow_phase},     {"prepare_s", p.prepare},
          {"warm_start_s", p.warm_start},         {"iterate_s", p.iterate},
          {"integrate_s", p.integrate},           {"update_damage_s", p.update_damage},
          {"store_impulses_s", p.store_impulses}, {"total_s", p.total}};
}

nlohmann::json profile_json(const solver::FragmentProfile& p) {
  return {{"topology_s", p.topology},
          {"free_velocity_s", p.free_velocity},
          {"broad_phase_s", p.broad_phase},
          {"narrow_phase_s", p.narrow_phase},
          {"prepare_s", p.prepare},
          {"warm_start_s", p.warm_start},
          {"iterate_s", p.iterate},
          {"integrate_s", p.integrate},
          {"interface_forces_s", p.interface_forces},
          {"update_damage_s", p.update_damage},
          {"split_s", p.split},
          {"store_impulses_s", p.store_impulses},
          {"total_s", p.total}};
}

std::vector<std::int64_t> fragment_ids(std::size_t particles,
                                       std::span<const solver::GluedInterface> glue,
                                       std::uint32_t first_particle, std::size_t* count) {
  std::vector<std::uint32_t> parent(particles);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const solver::GluedInterface& g : glue) {
    if (!g.intact) continue;
    const std::uint32_t a = find(g.body_a - first_particle), b = find(g.body_b - first_particle);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<std::int64_t> id(particles, -1), compact(particles, -1);
  std::int64_t next = 0;
  for (std::uint32_t p = 0; p < particles; ++p) {
    const std::uint32_t root = find(p);
    if (compact[root] < 0) compact[root] = next++;
    id[p] = compact[root];
  }
  if (count) *count = static_cast<std::size_t>(next);
  return id;
}

} // namespace fracture::pipeline::detail
