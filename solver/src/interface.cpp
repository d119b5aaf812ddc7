#include "fracture/solver/interface.hpp"

namespace fracture::solver {

std::size_t update_interface_damage(std::span<GluedInterface> interfaces, double dt,
                                    law::DamageUpdate method, std::int64_t step,
                                    std::vector<std::uint32_t>& broken) {
  const std::size_t before = broken.size();
  // Pass 1: every intact interface with this step's force; nothing changes state yet.
  for (std::size_t k = 0; k < interfaces.size(); ++k) {
    GluedInterface& g = interfaces[k];
    if (!g.intact) continue;
    const law::DamageStep s = law::update_damage(
        g.material, g.area, interface_force(g.impulse_n, g.impulse_t, dt), g.damage, dt, method);
    g.damage = s.damage;
    if (s.fractured) {
      g.critical_damage = s.critical_damage;
      g.fracture_time = s.fracture_fraction * dt;
      broken.push_back(static_cast<std::uint32_t>(k));
    }
  }
  // Pass 2: all that fractured break together (see the header on simultaneous breakage).
  for (std::size_t i = before; i < broken.size(); ++i) {
    GluedInterface& g = interfaces[broken[i]];
    g.intact = false;
    g.damage = 1.0 / g.material.m;
    g.broken_at_step = step;
    g.impulse_n = g.impulse_t = 0.0;
  }
  return broken.size() - before;
}

} // namespace fracture::solver
