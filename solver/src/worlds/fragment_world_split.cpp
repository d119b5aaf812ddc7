// FragmentWorld's regrouping after fractures, fragment by fragment (fragment_world.hpp,
// FragmentWorldOptions::incremental_split): with HingePolicy::rigid a fracture can only cut the
// fragment that held the broken interface, so only those fragments are regrouped; the others
// keep their place in the list (fragments are numbered by their smallest body) and their state.
// The result is rebuild_fragments' whole regrouping, bit for bit
// (FragmentWorld.IncrementalSplitIsTheWholeRegroupingBitForBit), at the cost of the fragments
// cut instead of every body and interface: what a large sample pays on every step with a
// fracture (docs/scaling.md).
#include "fracture/solver/worlds/fragment_world.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "fracture/solver/worlds/topology.hpp"

namespace fracture::solver {

bool FragmentWorld::can_split_incrementally() const {
  return options_.incremental_split && split_ready_ && options_.hinges == HingePolicy::rigid;
}

// The fragments that held an interface broken since the last regrouping, ascending.
std::vector<std::uint32_t> FragmentWorld::cut_fragments() const {
  std::vector<std::uint32_t> cut;
  for (std::size_t i = regrouped_broken_; i < core_.broken.size(); ++i) {
    const GluedInterface& g = core_.interfaces[core_.broken[i]];
    const std::uint32_t f = fragment_of_[g.body_a];
    if (f == fragment_of_[g.body_b] && fragments_[f].bodies.size() > 1) cut.push_back(f);
  }
  std::sort(cut.begin(), cut.end());
  cut.erase(std::unique(cut.begin(), cut.end()), cut.end());
  return cut;
}

// The pieces of fragment `was` through its interfaces that still hold, numbered by their
// smallest body, each with its bodies and interfaces ascending and its force system (kept when
// nothing changed, as rigid_components keeps it); the bodies' world states go to `states`.
std::vector<FragmentWorld::Fragment> FragmentWorld::pieces_of(const Fragment& was,
                                                              BodyStates& states) {
  const std::vector<std::uint32_t>& bodies = was.bodies;
  for (std::uint32_t b : bodies) {
    states.pos[b] = position(b);
    states.ang[b] = angle(b);
    const Vec2 v = velocity(b);
    states.vel[b] = {v.x, v.y, angular_velocity(b)};
  }
  const auto local = [&](std::uint32_t b) {
    return static_cast<std::uint32_t>(std::lower_bound(bodies.begin(), bodies.end(), b) -
                                      bodies.begin());
  };
  DisjointSets sets(bodies.size());
  for (std::uint32_t k : was.interfaces) {
    const GluedInterface& g = core_.interfaces[k];
    if (g.intact) sets.unite(local(g.body_a), local(g.body_b));
  }
  std::vector<Fragment> pieces;
  std::vector<std::uint32_t> piece_of_root(bodies.size(), UINT32_MAX), piece_of(bodies.size());
  for (std::uint32_t i = 0; i < bodies.size(); ++i) {
    const std::uint32_t root = sets.find(i);
    if (piece_of_root[root] == UINT32_MAX) {
      piece_of_root[root] = static_cast<std::uint32_t>(pieces.size());
      pieces.emplace_back();
    }
    piece_of[i] = piece_of_root[root];
    pieces[piece_of[i]].bodies.push_back(bodies[i]);
  }
  for (std::uint32_t k : was.interfaces) {
    const GluedInterface& g = core_.interfaces[k];
    if (g.intact) pieces[piece_of[local(g.body_a)]].interfaces.push_back(k);
  }
  for (Fragment& f : pieces) {
    if (f.interfaces.empty()) continue;
    if (was.bodies == f.bodies && was.interfaces == f.interfaces && was.forces) {
      f.forces = was.forces;
      continue;
    }
    f.forces = make_force_solver(f.bodies, f.interfaces, states.pos, states.ang);
    ++factorizations_;
  }
  return pieces;
}

void FragmentWorld::split_fragments() {
  const std::vector<std::uint32_t> cut = cut_fragments();
  const std::size_t n = body_count();
  if (split_states_.pos.size() < n) {
    split_states_.pos.resize(n);
    split_states_.ang.resize(n);
    split_states_.vel.resize(n);
  }
  // 1. The new list: the fragments not cut, in order, and the pieces of the cut ones, merged
  // by smallest body; `previous` is each entry's index in the old list.
  std::vector<Fragment> next;
  std::vector<std::uint32_t> previous;
  std::vector<char> formed;
  next.reserve(fragments_.size() + cut.size());
  std::vector<Fragment> pieces;
  std::vector<std::uint32_t> piece_from;
  for (std::uint32_t f : cut) {
    for (Fragment& p : pieces_of(fragments_[f], split_states_)) {
      pieces.push_back(std::move(p));
      piece_from.push_back(f);
    }
  }
  std::vector<std::size_t> order(pieces.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return pieces[a].bodies.front() < pieces[b].bodies.front();
  });
  std::size_t next_piece = 0, next_cut = 0;
  std::uint32_t first_changed = UINT32_MAX;
  for (std::uint32_t f = 0; f <= fragments_.size(); ++f) {
    const std::uint32_t front = f < fragments_.size() ? fragments_[f].bodies.front() : UINT32_MAX;
    while (next_piece < order.size() && pieces[order[next_piece]].bodies.front() < front) {
      first_changed = std::min(first_changed, static_cast<std::uint32_t>(next.size()));
      next.push_back(std::move(pieces[order[next_piece]]));
      previous.push_back(piece_from[order[next_piece]]);
      formed.push_back(1);
      ++next_piece;
    }
    if (f == fragments_.size()) break;
    if (next_cut < cut.size() && cut[next_cut] == f) { // replaced by its pieces
      ++next_cut;
      continue;
    }
    if (next.size() != f) first_changed = std::min(first_changed, static_cast<std::uint32_t>(f));
    next.push_back(std::move(fragments_[f]));
    previous.push_back(f);
    formed.push_back(0);
  }
  adopt_split(std::move(next), previous, formed, first_changed, cut);
}

// As adopt_fragments and find_cracks_and_joints, for the list split_fragments made: a fragment
// not cut keeps its state, its cracks and its place's velocity; a piece is formed from its
// bodies' states; the crack caches are dropped (rebuild_fragments forms every fragment anew,
// without them); the broken interfaces leave the joint rows.
void FragmentWorld::adopt_split(std::vector<Fragment> next,
                                const std::vector<std::uint32_t>& previous,
                                const std::vector<char>& formed, std::uint32_t first_changed,
                                const std::vector<std::uint32_t>& cut) {
  std::vector<Fragment> old = std::move(fragments_);
  const std::vector<BodyVelocity> old_velocity = core_.velocity;
  const std::vector<InverseMass> old_inv = core_.inv_mass;
  fragments_ = std::move(next);
  core_.velocity.assign(fragments_.size(), BodyVelocity{});
  core_.inv_mass.assign(fragments_.size(), InverseMass{});
  for (std::uint32_t fi = 0; fi < fragments_.size(); ++fi) {
    Fragment& f = fragments_[fi];
    f.crack_sets = {};
    if (!formed[fi]) {
      core_.velocity[fi] = old_velocity[previous[fi]];
      core_.inv_mass[fi] = old_inv[previous[fi]];
      continue;
    }
    const Fragment& was = old[previous[fi]];
    if (was.bodies == f.bodies && (f.bodies.size() == 1 || f.forces == was.forces)) {
      // (not reached: a cut fragment loses an interface)
      keep_frame_and_state(fi, was, old_velocity[previous[fi]], old_inv[previous[fi]]);
      continue;
    }
    form_from_bodies(f, split_states_);
  }
  const auto count = static_cast<std::uint32_t>(fragments_.size());
  for (std::uint32_t fi = std::min(first_changed, count); fi < count; ++fi) {
    for (std::uint32_t b : fragments_[fi].bodies) fragment_of_[b] = fi;
  }
  // Cracks of the pieces: the cut fragments' cracks and the newly broken interfaces, ascending,
  // that have both bodies in one piece of more than one body.
  std::vector<std::uint32_t> candidates;
  for (std::uint32_t f : cut)
    candidates.insert(candidates.end(), old[f].cracks.begin(), old[f].cracks.end());
  for (std::size_t i = regrouped_broken_; i < core_.broken.size(); ++i)
    candidates.push_back(core_.broken[i]);
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  for (std::uint32_t k : candidates) {
    const GluedInterface& g = core_.interfaces[k];
    const std::uint32_t f = fragment_of_[g.body_a];
    if (g.intact || f != fragment_of_[g.body_b] || !formed[f]) continue;
    if (fragments_[f].bodies.size() > 1) fragments_[f].cracks.push_back(k);
  }
  std::erase_if(joint_interfaces_, [&](std::uint32_t k) { return !core_.interfaces[k].intact; });
  regrouped_broken_ = core_.broken.size();
  topology_dirty_ = false;
}

} // namespace fracture::solver
