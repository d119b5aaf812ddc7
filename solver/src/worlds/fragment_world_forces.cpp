// FragmentWorld's stage 8 (fragment_world.hpp): the wrench each particle needs of its
// interfaces, and each fragment's least-energy interface forces, fragments on the force pool.
#include "fracture/solver/worlds/fragment_world.hpp"

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "worker_pool.hpp"

namespace fracture::solver {

// The particle balances of the header's equations, minus the rows' impulses on each particle.
void FragmentWorld::required_wrenches(std::vector<Wrench>& required) {
  const WorldOptions& o = options_.world;
  const double h = o.dt;
  const double inv_h = 1.0 / h;
  const std::size_t n = body_count();
  required.assign(n, Wrench{});
  for (std::size_t f = 0; f < fragments_.size(); ++f) {
    const Fragment& fr = fragments_[f];
    if (!fr.forces) continue;
    const BodyVelocity& v1 = core_.velocity[f];
    const BodyVelocity& v0 = v_begin_[f];
    const double dw = v1.w - v0.w;
    const Rotation q0 = Rotation::from_angle(angle_begin_[f]);
    const Rotation q1 = Rotation::from_angle(fr.angle);
    for (std::uint32_t b : fr.bodies) {
      const Particle& p = particles_[b];
      // v_p at the start and end of the step, each with its own arm (header equations).
      const Vec2 end = Vec2{v1.vx, v1.vy} + v1.w * perp(rotate(q1, p.local_position));
      const Vec2 begin = Vec2{v0.vx, v0.vy} + v0.w * perp(rotate(q0, p.local_position));
      const Vec2 accel = inv_h * (end - begin);
      required[b].force = p.mass * accel - p.mass * o.gravity - p.force;
      required[b].moment = p.inertia * dw * inv_h - p.torque;
    }
  }
  const std::span<const ConstraintRow> rows = core_.problem.rows();
  const std::span<const RowSite> sites = core_.problem.sites();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ConstraintRow& r = rows[k];
    const RowSite& c = sites[k];
    const Vec2 on_b = inv_h * row_impulse(r);
    if (fragments_[r.body_b].forces) {
      required[c.particle_b].force = required[c.particle_b].force - on_b;
      required[c.particle_b].moment -= cross(c.point - predicted_particle_[c.particle_b].p, on_b);
    }
    if (fragments_[r.body_a].forces) {
      required[c.particle_a].force = required[c.particle_a].force + on_b;
      required[c.particle_a].moment += cross(c.point - predicted_particle_[c.particle_a].p, on_b);
    }
    if (c.interface >= 0) {
      GluedInterface& g = core_.interfaces[static_cast<std::size_t>(c.interface)];
      g.impulse_n = r.impulse_n;
      g.impulse_t = r.impulse_t;
      forces_[static_cast<std::size_t>(c.interface)] = interface_force(r.impulse_n, r.impulse_t, h);
    }
  }
}

void FragmentWorld::record_joint_impulses() {
  const double h = options_.world.dt;
  const std::span<const ConstraintRow> rows = core_.problem.rows();
  const std::span<const RowSite> sites = core_.problem.sites();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (sites[k].interface < 0) continue;
    GluedInterface& g = core_.interfaces[static_cast<std::size_t>(sites[k].interface)];
    g.impulse_n = rows[k].impulse_n;
    g.impulse_t = rows[k].impulse_t;
    forces_[static_cast<std::size_t>(sites[k].interface)] =
        interface_force(rows[k].impulse_n, rows[k].impulse_t, h);
  }
}

void FragmentWorld::interface_force_stage(FragmentStepReport& report) {
  if (options_.skip_glue_forces) {
    record_joint_impulses();
    return;
  }
  // Wrench each particle must receive from its interfaces, world frame (header equations).
  thread_local std::vector<Wrench> required;
  required_wrenches(required);
  // Per fragment, in its frame (rotated by the predicted angle: the arms above are at q_m).
  // Fragments are independent: each writes only its own interfaces and caches, so they run on
  // `force_threads` threads (a pool whose waiting threads sleep) with results identical for any
  // thread count (the reductions, per thread then combined, are a max and a count).
  if (!force_pool_ || force_pool_->threads() != options_.force_threads) {
    force_pool_ = std::make_unique<detail::WorkerPool>(options_.force_threads);
  }
  struct Partial {
    double residual = 0.0, imbalance = 0.0;
    std::size_t new_factors = 0;
    std::size_t crack_stalls = 0;
  };
  std::vector<Partial> partial(static_cast<std::size_t>(force_pool_->threads()));
  // `required` is thread_local: a worker naming it would get its own (empty) copy.
  const std::vector<Wrench>& wrenches = required;
  force_pool_->run(fragments_.size(), [&](std::size_t f, int thread) {
    Partial& mine = partial[static_cast<std::size_t>(thread)];
    fragment_forces(f, wrenches, mine.residual, mine.imbalance, mine.new_factors,
                    mine.crack_stalls);
  });
  double residual = report.force_residual, imbalance = report.force_imbalance;
  std::size_t new_factors = 0;
  for (const Partial& p : partial) {
    residual = std::max(residual, p.residual);
    imbalance = std::max(imbalance, p.imbalance);
    new_factors += p.new_factors;
    report.crack_stalls += p.crack_stalls;
  }
  report.force_residual = residual;
  report.force_imbalance = imbalance;
  factorizations_ += new_factors;
}

void FragmentWorld::fragment_forces(std::size_t f, const std::vector<Wrench>& required,
                                    double& residual, double& imbalance, std::size_t& new_factors,
                                    std::size_t& crack_stalls) {
  const double h = options_.world.dt;
  thread_local std::vector<Wrench> local;
  {
    const Fragment& fr = fragments_[f];
    if (!fr.forces) return;
    const Rotation q = predicted_fragment_[f].q;
    local.resize(fr.bodies.size());
    for (std::size_t i = 0; i < fr.bodies.size(); ++i) {
      const Wrench& w = required[fr.bodies[i]];
      local[i] = {inverse_rotate(q, w.force), w.moment};
    }
    FragmentForceSolver::Result res;
    if (fr.cracks.empty()) {
      res = fr.forces->solve(local);
    } else {
      // The cracks' forces (header): in their Coulomb cones with the least energy, or the
      // opening rule; every set is solved from the one factorisation of `cracked` (Woodbury
      // on the cracks).
      Fragment& mf = fragments_[f];
      if (!mf.cracked || mf.cracked_for != mf.cracks) {
        mf.cracked = local_force_solver(mf, mf.interfaces, mf.cracks);
        mf.cracked_for = mf.cracks;
        ++new_factors;
      }
      thread_local std::vector<std::uint8_t> closed;
      if (options_.cracks == CrackForces::coulomb) {
        res = mf.cracked->solve_coulomb_cracks(local, closed, &mf.crack_sets);
        if (res.crack_stalled) ++crack_stalls;
      } else {
        res = mf.cracked->solve_opening_cracks(local, closed, &mf.crack_sets);
      }
    }
    residual = std::max(residual, res.residual);
    imbalance = std::max(imbalance, res.imbalance);
    for (std::size_t i = 0; i < fr.interfaces.size(); ++i) {
      // FragmentForceSolver: N n + T t acts on a; World's impulse acts on b: r = -(N, T) h.
      const law::Force& F = res.forces[i];
      GluedInterface& g = core_.interfaces[fr.interfaces[i]];
      g.impulse_n = -F.normal * h;
      g.impulse_t = -F.tangential * h;
      forces_[fr.interfaces[i]] = interface_force(g.impulse_n, g.impulse_t, h);
    }
  }
}

} // namespace fracture::solver
