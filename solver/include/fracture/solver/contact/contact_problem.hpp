// The contact problem of one Moreau–Jean step, built the same way by both worlds: stages 2–5
// and 11 of step_profile.hpp (broad phase, narrow phase, rows, warm start, stored impulses).
//
// Particles are the convex polygons that touch; bodies are the unknowns (v, M^-1) of the
// contact problem. In World every particle is its own body; in FragmentWorld a body is a
// fragment, a rigid set of particles. That mapping (ParticleState::body), the arms measured
// from each body's predicted centroid, and the list of intact interfaces that enter as
// bilateral rows are the only things the two worlds do differently here.
//
// Rows: interface rows first (bilateral, U + C r = 0 with the jump at the predicted
// configuration as bias), then one Signorini–Coulomb row per contact point; contact_solver.hpp
// writes both laws out. Warm start: a contact row takes the impulse of the previous step's
// point with the same particle pair and feature (manifold.hpp), an interface row its
// interface's last impulse.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "fracture/solver/bodies/body.hpp"
#include "fracture/solver/bodies/broad_phase.hpp"
#include "fracture/solver/bodies/manifold.hpp"
#include "fracture/solver/contact/constraint_row.hpp"
#include "fracture/solver/contact/local_problem.hpp"
#include "fracture/solver/law/interface.hpp"
#include "fracture/solver/state_archive.hpp"

namespace fracture::solver {

/// What the contact stages read of a world's step options: the fields of WorldOptions
/// (world_options.hpp) of the same names, with their units and meanings there.
struct ContactSettings {
  double dt = 0.0;                       ///< time step h, s
  double theta = 0.0;                    ///< Moreau–Jean theta
  double friction = 0.0;                 ///< Coulomb mu of contacts without a broken interface
  double anticipation_distance = 0.0;    ///< contact points kept while gap < this, m
  double reference_face_tolerance = 0.0; ///< narrow phase tie-break, m (manifold.hpp)
  double overlap_correction = 0.0;       ///< fraction of a deep overlap removed per step
  double overlap_slop = 0.0;             ///< overlap left alone, m
  /// An open gap's bias is gap / (dt theta) (false) or gap / dt (true: GapClosure in
  /// world_options.hpp).
  bool gap_at_next_prediction = false;
};

/// One contact point of a step, as World::contacts() and FragmentWorld::contacts() report it.
struct ContactPoint {
  std::uint32_t body_a = 0, body_b = 0; ///< particles or walls
  Vec2 point;                           ///< world, predicted configuration, m
  Vec2 normal;                          ///< unit, from a to b
  double gap = 0.0;                     ///< at the predicted configuration, m (< 0: overlap)
  double normal_force = 0.0;            ///< N, compression > 0
  double tangential_force = 0.0;        ///< N
};

/// What the contact stages read of the particles, per particle (spans into the world's
/// arrays, valid for one call).
struct ParticleState {
  std::span<const Polygon> polygon;          ///< body-frame polygons
  std::span<const BodyKind> kind;            ///< dynamic, fixed or velocity-driven
  std::span<const Transform> predicted;      ///< placement at the predicted configuration q_m
  std::span<const std::uint32_t> body;       ///< body of the contact problem; empty: identity
  std::span<const Transform> body_predicted; ///< per body, q_m (arms start at its centroid)
  std::uint32_t body_of(std::uint32_t particle) const {
    return body.empty() ? particle : body[particle];
  }
};

/// Where a row acts: its two particles, the point, and for interface rows the interface.
struct RowSite {
  std::uint32_t particle_a = 0, particle_b = 0;
  Vec2 point;                  ///< world, predicted configuration, m
  std::int64_t interface = -1; ///< interface rows: the interface index; contact rows: -1
  double gap = 0.0;            ///< contact rows: gap at the predicted configuration, m
};

class ContactProblem {
public:
  /// Stage 2 — the particles' boxes at q_m widened by `margin` (m) and swept by
  /// `displacement` (m over the step) into the broad phase. `second` (m per particle; empty:
  /// none), a redetection's other motion: each box also covers itself moved by it.
  void update_broad_phase(BroadPhase& broad_phase, const ParticleState& particles,
                          std::span<const Vec2> displacement, double margin,
                          std::span<const Vec2> second = {});
  /// Stage 3 — manifolds of the candidate pairs whose particles lie in different bodies, are
  /// not both immobile, have overlapping tight boxes and are not held by an intact interface.
  /// Points are kept while their gap at q_m is below the pair's reach: the anticipation
  /// distance, or the particles' relative displacement over the step (`displacement`, m, per
  /// particle; empty: none) where that is larger, so that
  /// a pair closing faster than the anticipation distance per step is in the problem before it
  /// overlaps (docs/solver.md). With `second` (a redetection's other motion per particle;
  /// empty: none) the reach is the larger of the two relative displacements.
  void find_contacts(const BroadPhase& broad_phase, const ParticleState& particles,
                     std::span<const GluedInterface> interfaces, const InterfacePairs& glued,
                     const ContactSettings& settings, std::span<const Vec2> displacement,
                     std::span<const Vec2> second = {});
  /// Stage 4 — rows: one per interface of `interface_rows` (in that order), then one per
  /// contact point. A rigid interface closes the fraction `rigid_beta` of its jump per step, a
  /// compliant one all of it (its jump is its elastic opening). Contact friction: that of the
  /// broken interface between the two particles if any, else settings.friction.
  void build_rows(const ParticleState& particles, std::span<const std::uint32_t> interface_rows,
                  std::span<const GluedInterface> interfaces, const InterfacePairs& glued,
                  double rigid_beta, const ContactSettings& settings,
                  std::span<const InverseMass> inv_mass);
  /// Stage 5 — impulses from the previous step (or zero when `on` is false), applied to v.
  void warm_start(bool on, std::span<BodyVelocity> velocity, std::span<const InverseMass> inv_mass);
  /// Stage 11 — keeps the contact impulses for the next step's warm start.
  void store_impulses();
  /// A redetection's test: the points stage 3 found (pair, feature), in order, into `out`;
  /// whether the points found are those of `kept` (an earlier `point_keys`).
  void point_keys(std::vector<std::uint64_t>& out) const;
  bool same_points(const std::vector<std::uint64_t>& kept) const;

  std::span<ConstraintRow> rows() { return rows_; }
  std::span<const ConstraintRow> rows() const { return rows_; }
  std::span<const RowSite> sites() const { return sites_; }
  std::size_t interface_rows() const { return interface_rows_; }
  std::size_t contact_rows() const { return rows_.size() - interface_rows_; }
  /// Each row's impulse as the warm start left it (the contact solver's start), N s.
  std::span<const Vec2> warm_start_impulses() const { return warm_impulses_; }

  /// The contact rows as points with forces (impulse / dt, N).
  std::vector<ContactPoint> contact_points(double dt) const;
  /// Sum of the forces (N) that the rows apply to a particle (impulse / dt).
  Vec2 force_on(std::uint32_t particle, double dt) const;

  /// The local problem U = W r + q of the contact rows at velocities v (local_problem.hpp),
  /// with the warm start as the guess.
  LocalProblem local_problem(std::span<const BodyVelocity> v,
                             std::span<const InverseMass> inv_mass) const;

  /// Calls mix(pair key), mix(feature), mix(r_n), mix(r_t) for every stored warm-start point, in
  /// order: the part of the state the next step depends on that the bodies do not hold.
  template <class Mix> void visit_warm_start(Mix&& mix) const {
    for (const ContactKey& k : previous_) {
      mix(k.pair);
      mix(static_cast<std::uint64_t>(k.feature));
      mix(k.impulse_n);
      mix(k.impulse_t);
    }
  }

  /// The warm-start points (the only part of the problem that outlives a step), for the
  /// worlds' save_state / restore_state. restore refuses a list that is not sorted by pair.
  void save_warm_start(StateWriter& out) const;
  void restore_warm_start(StateReader& in);

private:
  struct ContactKey {
    std::uint64_t pair = 0;
    std::uint32_t feature = 0;
    double impulse_n = 0, impulse_t = 0;
  };
  std::vector<Aabb> boxes_; ///< tight boxes at q_m widened by the margin, per particle
  std::vector<Manifold> manifolds_;
  std::vector<BodyPair> pairs_; ///< particle pair of each manifold
  std::vector<ConstraintRow> rows_;
  std::vector<RowSite> sites_; ///< parallel to rows_
  std::size_t interface_rows_ = 0;
  std::vector<ContactKey> keys_, previous_; ///< parallel to the contact rows; last step's
  std::vector<Vec2> warm_impulses_;         ///< parallel to rows_
};

} // namespace fracture::solver
