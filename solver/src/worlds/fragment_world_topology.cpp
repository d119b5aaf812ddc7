// FragmentWorld's stage 0 and the regrouping of stage 10 (fragment_world.hpp): which particles
// move as one rigid body, each fragment's frame, mass and velocity, its force systems.
#include "fracture/solver/worlds/fragment_world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "fracture/solver/worlds/topology.hpp"

namespace fracture::solver {

// Mass, centroid, inertia and frame of a fragment from the world state of its bodies; the
// velocity is the rigid motion with the bodies' momentum and angular momentum (for bodies cut
// from one rigid fragment this is that fragment's velocity field, V + w x (X_new - X_old)).
void FragmentWorld::form_fragment(Fragment& f, const std::vector<Vec2>& world_pos,
                                  const std::vector<double>& world_angle,
                                  const std::vector<BodyVelocity>& world_vel, double frame_angle) {
  const auto index = static_cast<std::uint32_t>(&f - fragments_.data());
  const std::uint32_t first = f.bodies.front();
  f.kind = kind_[first];
  if (f.bodies.size() == 1) {
    // A single body keeps its own frame: no round-off from the mass-weighted means.
    Particle& p = particles_[first];
    f.position = world_pos[first];
    f.angle = world_angle[first];
    f.mass = p.mass;
    f.inertia = p.inertia;
    p.local_position = {};
    p.local_angle = 0.0;
    fragment_of_[first] = index;
    core_.velocity[index] = world_vel[first];
    core_.inv_mass[index] =
        f.kind == BodyKind::dynamic ? InverseMass{1.0 / p.mass, 1.0 / p.inertia} : InverseMass{};
    return;
  }
  double mass = 0.0;
  Vec2 moment;
  for (std::uint32_t b : f.bodies) {
    mass += particles_[b].mass;
    moment = moment + particles_[b].mass * world_pos[b];
  }
  const Vec2 centre = (1.0 / mass) * moment;
  const Rotation q = Rotation::from_angle(frame_angle);
  double inertia = 0.0;
  Vec2 momentum;
  double angular_momentum = 0.0;
  for (std::uint32_t b : f.bodies) {
    Particle& p = particles_[b];
    const Vec2 r = world_pos[b] - centre;
    inertia += p.inertia + p.mass * dot(r, r);
    const Vec2 v{world_vel[b].vx, world_vel[b].vy};
    momentum = momentum + p.mass * v;
    angular_momentum += p.inertia * world_vel[b].w + p.mass * cross(r, v);
    p.local_position = inverse_rotate(q, r);
    p.local_angle = world_angle[b] - frame_angle;
    fragment_of_[b] = index;
  }
  f.position = centre;
  f.angle = frame_angle;
  f.mass = mass;
  f.inertia = inertia;
  core_.velocity[index] = {momentum.x / mass, momentum.y / mass, angular_momentum / inertia};
  core_.inv_mass[index] = {1.0 / mass, 1.0 / inertia};
}

// Force system of a set of bodies and interfaces, in the world frame at the current state
// (the frame of a newly formed fragment, whose frame angle is then 0).
std::shared_ptr<const FragmentForceSolver> FragmentWorld::make_force_solver(
    const std::vector<std::uint32_t>& bodies, const std::vector<std::uint32_t>& glue,
    const std::vector<Vec2>& pos, const std::vector<double>& ang) const {
  std::vector<Vec2> centroids;
  centroids.reserve(bodies.size());
  for (std::uint32_t b : bodies) centroids.push_back(pos[b]);
  std::vector<FragmentInterface> fi;
  fi.reserve(glue.size());
  const auto local = [&](std::uint32_t b) {
    return static_cast<std::uint32_t>(std::lower_bound(bodies.begin(), bodies.end(), b) -
                                      bodies.begin());
  };
  for (std::uint32_t k : glue) {
    const GluedInterface& g = core_.interfaces[k];
    const Rotation qa = Rotation::from_angle(ang[g.body_a]);
    fi.push_back({local(g.body_a), local(g.body_b), pos[g.body_a] + rotate(qa, g.anchor_a),
                  rotate(qa, g.normal_a), g.area});
  }
  return std::make_shared<const FragmentForceSolver>(centroids, fi);
}

// The same in a formed fragment's own frame, from its bodies' local positions and angles.
std::shared_ptr<const FragmentForceSolver>
FragmentWorld::local_force_solver(const Fragment& f, const std::vector<std::uint32_t>& glue,
                                  const std::vector<std::uint32_t>& extra) const {
  std::vector<Vec2> centroids;
  centroids.reserve(f.bodies.size());
  for (std::uint32_t b : f.bodies) centroids.push_back(particles_[b].local_position);
  std::vector<FragmentInterface> fi;
  fi.reserve(glue.size());
  const auto local = [&](std::uint32_t b) {
    return static_cast<std::uint32_t>(std::lower_bound(f.bodies.begin(), f.bodies.end(), b) -
                                      f.bodies.begin());
  };
  const auto describe = [&](std::uint32_t k) {
    const GluedInterface& g = core_.interfaces[k];
    const Particle& pa = particles_[g.body_a];
    const Rotation qa = Rotation::from_angle(pa.local_angle);
    return FragmentInterface{
        local(g.body_a),        local(g.body_b), pa.local_position + rotate(qa, g.anchor_a),
        rotate(qa, g.normal_a), g.area,          g.material.mu};
  };
  for (std::uint32_t k : glue) fi.push_back(describe(k));
  std::vector<FragmentInterface> fe;
  fe.reserve(extra.size());
  for (std::uint32_t k : extra) fe.push_back(describe(k));
  return std::make_shared<const FragmentForceSolver>(centroids, fi, fe);
}

// Groups bodies into fragments through the interfaces that hold rigidly: all intact interfaces
// between dynamic bodies (HingePolicy::rigid), or (joint) those minus the bridges, and minus
// every breakable interface of a component that is still a mechanism (its bodies then become
// fragments joined by joint rows, i.e. that part is solved at particle level; bodies glued by
// unbreakable interfaces, the pieces of one particle, stay one fragment). A fragment whose
// bodies and interfaces are unchanged keeps its frame, state and factorisation.
void FragmentWorld::rebuild_fragments() {
  if (can_split_incrementally()) {
    split_fragments();
    return;
  }
  const std::size_t n = body_count();
  // 1. World state of every body from the current fragments.
  BodyStates bodies{std::vector<Vec2>(n), std::vector<double>(n), std::vector<BodyVelocity>(n)};
  for (std::uint32_t b = 0; b < n; ++b) {
    bodies.pos[b] = position(b);
    bodies.ang[b] = angle(b);
    const Vec2 v = velocity(b);
    bodies.vel[b] = {v.x, v.y, angular_velocity(b)};
  }
  // 2. Interfaces that may hold rigidly.
  std::vector<char> rigid(core_.interfaces.size(), 0);
  for (std::size_t k = 0; k < core_.interfaces.size(); ++k) {
    const GluedInterface& g = core_.interfaces[k];
    rigid[k] =
        g.intact && kind_[g.body_a] == BodyKind::dynamic && kind_[g.body_b] == BodyKind::dynamic
            ? 1
            : 0;
  }
  if (options_.hinges == HingePolicy::joint) {
    for (std::uint32_t k : find_bridges(n, core_.interfaces, rigid)) rigid[k] = 0;
  }
  // 3. Components, their interfaces, and (joint) the removal of mechanisms, until stable.
  std::vector<Fragment> next = rigid_components(rigid, bodies);
  // 4. Keep unchanged fragments, form the others.
  adopt_fragments(std::move(next), bodies);
  // 5. Closed cracks, and the intact interfaces between fragments: joint rows.
  find_cracks_and_joints(rigid);
  topology_dirty_ = false;
  regrouped_broken_ = core_.broken.size();
  split_ready_ = true;
}

// The components through the interfaces `rigid` holds, each with its interfaces and force
// system; with HingePolicy::joint a component that is a mechanism is dissolved (its interfaces
// leave `rigid`) and the components are found again.
std::vector<FragmentWorld::Fragment> FragmentWorld::rigid_components(std::vector<char>& rigid,
                                                                     const BodyStates& bodies) {
  const std::size_t n = body_count();
  const bool joint = options_.hinges == HingePolicy::joint;
  const std::vector<Vec2>& pos = bodies.pos;
  const std::vector<double>& ang = bodies.ang;
  std::vector<Fragment> next;
  std::vector<std::uint32_t> component_of(n, 0);
  for (;;) {
    DisjointSets sets(n);
    for (std::uint32_t k = 0; k < core_.interfaces.size(); ++k) {
      if (rigid[k]) sets.unite(core_.interfaces[k].body_a, core_.interfaces[k].body_b);
    }
    std::vector<std::uint32_t> root_index(n, UINT32_MAX);
    next.clear();
    for (std::uint32_t b = 0; b < n; ++b) {
      const std::uint32_t root = sets.find(b);
      if (root_index[root] == UINT32_MAX) {
        root_index[root] = static_cast<std::uint32_t>(next.size());
        next.emplace_back();
      }
      component_of[b] = root_index[root];
      next[root_index[root]].bodies.push_back(b); // ascending
    }
    for (std::uint32_t k = 0; k < core_.interfaces.size(); ++k) {
      if (rigid[k]) next[component_of[core_.interfaces[k].body_a]].interfaces.push_back(k);
    }
    bool dissolved = false;
    for (Fragment& f : next) {
      if (f.interfaces.empty()) continue;
      const Fragment& was = fragments_[fragment_of_[f.bodies.front()]];
      if (was.bodies == f.bodies && was.interfaces == f.interfaces && was.forces) {
        f.forces = was.forces; // unchanged: its factorisation stays valid in its frame
        continue;
      }
      f.forces = make_force_solver(f.bodies, f.interfaces, pos, ang);
      ++factorizations_;
      if (joint && f.forces->mechanism_modes() > 0) {
        // Unbreakable glue stays: the pieces of one particle remain one rigid body.
        for (std::uint32_t k : f.interfaces) {
          if (!core_.interfaces[k].unbreakable && rigid[k]) {
            rigid[k] = 0;
            dissolved = true;
          }
        }
      }
    }
    if (!dissolved) break;
  }
  return next;
}

// Fragment fi has the bodies and force system of `was`: it keeps was's frame, mass and kind,
// and the velocity and inverse mass it had under was's index.
void FragmentWorld::keep_frame_and_state(std::uint32_t fi, const Fragment& was,
                                         const BodyVelocity& velocity,
                                         const InverseMass& inv_mass) {
  Fragment& f = fragments_[fi];
  f.position = was.position;
  f.angle = was.angle;
  f.mass = was.mass;
  f.inertia = was.inertia;
  f.kind = was.kind;
  core_.velocity[fi] = velocity;
  core_.inv_mass[fi] = inv_mass;
}

// A new fragment formed from its bodies' states (frame angle 0 for several bodies: their force
// system is built in the world frame); a glued one records where its bodies were formed.
void FragmentWorld::form_from_bodies(Fragment& f, const BodyStates& bodies) {
  form_fragment(f, bodies.pos, bodies.ang, bodies.vel,
                f.bodies.size() == 1 ? bodies.ang[f.bodies.front()] : 0.0);
  if (f.forces) {
    for (std::uint32_t b : f.bodies) {
      formed_position_[b] = bodies.pos[b];
      formed_angle_[b] = bodies.ang[b];
    }
  }
}

// The fragments `next` become the world's: an unchanged one keeps its frame and state, the
// others are formed.
void FragmentWorld::adopt_fragments(std::vector<Fragment> next, const BodyStates& bodies) {
  std::vector<Fragment> old = std::move(fragments_);
  const std::vector<BodyVelocity> old_velocity = core_.velocity;
  const std::vector<InverseMass> old_inv = core_.inv_mass;
  fragments_ = std::move(next);
  core_.velocity.assign(fragments_.size(), BodyVelocity{});
  core_.inv_mass.assign(fragments_.size(), InverseMass{});
  for (std::uint32_t fi = 0; fi < fragments_.size(); ++fi) {
    Fragment& f = fragments_[fi];
    const std::uint32_t previous = fragment_of_[f.bodies.front()];
    Fragment& was = old[previous];
    if (was.bodies == f.bodies && (f.bodies.size() == 1 || f.forces == was.forces)) {
      f.cracked = std::move(was.cracked);
      f.cracked_for = std::move(was.cracked_for);
      keep_frame_and_state(fi, was, old_velocity[previous], old_inv[previous]);
    } else {
      form_from_bodies(f, bodies);
    }
  }
  for (std::uint32_t fi = 0; fi < fragments_.size(); ++fi) {
    for (std::uint32_t b : fragments_[fi].bodies) fragment_of_[b] = fi;
  }
}

// Closed cracks (broken interfaces inside one fragment), and the joint rows: the intact
// interfaces between fragments, bilateral rows of the contact problem.
void FragmentWorld::find_cracks_and_joints(const std::vector<char>& rigid) {
  for (std::uint32_t k = 0; k < core_.interfaces.size(); ++k) {
    const GluedInterface& g = core_.interfaces[k];
    if (g.intact || fragment_of_[g.body_a] != fragment_of_[g.body_b]) continue;
    Fragment& f = fragments_[fragment_of_[g.body_a]];
    if (f.bodies.size() > 1) f.cracks.push_back(k);
  }
  for (Fragment& f : fragments_) {
    if (f.cracks.empty()) {
      f.cracked.reset();
      f.cracked_for.clear();
    }
  }
  joint_interfaces_.clear();
  for (std::uint32_t k = 0; k < core_.interfaces.size(); ++k) {
    if (core_.interfaces[k].intact && !rigid[k]) joint_interfaces_.push_back(k);
  }
}

} // namespace fracture::solver
