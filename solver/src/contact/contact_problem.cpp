#include "fracture/solver/contact/contact_problem.hpp"

#include <algorithm>

namespace fracture::solver {
namespace {

// Bilateral row of an intact interface whose particles are placed at xa and xb (predicted):
// the jump delta_m enters the bias as beta delta_m / (h theta), the compliance as
// c / (S h^2 theta); the row starts from the interface's last impulse. `point` receives the
// midpoint of the two anchors, world.
ConstraintRow interface_row(const GluedInterface& g, const Transform& xa, const Transform& xb,
                            double beta, double h, double h_theta, Vec2& point) {
  const Vec2 pa = apply(xa, g.anchor_a);
  const Vec2 pb = apply(xb, g.anchor_b);
  point = 0.5 * (pa + pb);
  ConstraintRow row;
  row.kind = RowKind::interface;
  row.normal = rotate(xa.q, g.normal_a);
  const Vec2 jump = pb - pa;
  row.bias_n = beta * dot(jump, row.normal) / h_theta;
  row.bias_t = beta * dot(jump, perp(row.normal)) / h_theta;
  row.compliance = g.compliance / (g.area * h * h_theta);
  row.impulse_n = g.impulse_n;
  row.impulse_t = g.impulse_t;
  return row;
}

// Signorini–Coulomb row of point k of a manifold, friction mu. Bias gap / gap_time for an
// open gap (the point may close it by the end of the step, gap_time = h theta, or by the next
// step's prediction, gap_time = h: GapClosure); for an overlap deeper than the slop,
// overlap_correction (gap + slop) / (h theta) < 0 (the point must separate); else 0.
ConstraintRow contact_row(const Manifold& m, int k, double mu, double h_theta, double gap_time,
                          const ContactSettings& o) {
  ConstraintRow row;
  row.kind = RowKind::contact;
  row.normal = m.normal;
  row.friction = mu;
  const double gap = m.points[k].gap;
  row.bias_n = gap >= 0.0 ? gap / gap_time
                          : o.overlap_correction * std::min(gap + o.overlap_slop, 0.0) / h_theta;
  return row;
}

} // namespace

void ContactProblem::update_broad_phase(BroadPhase& broad_phase, const ParticleState& particles,
                                        std::span<const Vec2> displacement, double margin,
                                        std::span<const Vec2> second) {
  const std::size_t n = particles.polygon.size();
  boxes_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Aabb b = polygon_box(particles.polygon[i], particles.predicted[i]);
    b.lower = b.lower - Vec2{margin, margin};
    b.upper = b.upper + Vec2{margin, margin};
    if (!second.empty()) {
      const Vec2 d = second[i];
      b.lower = Vec2{b.lower.x + std::min(d.x, 0.0), b.lower.y + std::min(d.y, 0.0)};
      b.upper = Vec2{b.upper.x + std::max(d.x, 0.0), b.upper.y + std::max(d.y, 0.0)};
    }
    boxes_[i] = b;
  }
  broad_phase.update(boxes_, displacement);
}

void ContactProblem::find_contacts(const BroadPhase& broad_phase, const ParticleState& particles,
                                   std::span<const GluedInterface> interfaces,
                                   const InterfacePairs& glued, const ContactSettings& settings,
                                   std::span<const Vec2> displacement,
                                   std::span<const Vec2> second) {
  keys_.clear();
  manifolds_.clear();
  pairs_.clear();
  ManifoldOptions mo;
  mo.anticipation_distance = settings.anticipation_distance;
  mo.reference_face_tolerance = settings.reference_face_tolerance;
  for (const BodyPair& p : broad_phase.pairs()) {
    if (particles.body_of(p.first) == particles.body_of(p.second)) continue;
    if (particles.kind[p.first] != BodyKind::dynamic &&
        particles.kind[p.second] != BodyKind::dynamic) {
      continue;
    }
    // The pair's reach: the anticipation distance, or what the two particles move towards
    // each other over the step if more (a pair found only once it overlaps stays overlapped:
    // the velocity-level law does not push it out).
    double reach =
        displacement.empty() ? 0.0 : length(displacement[p.first] - displacement[p.second]);
    if (!second.empty()) reach = std::max(reach, length(second[p.first] - second[p.second]));
    const double extra = std::max(0.0, reach - settings.anticipation_distance);
    mo.anticipation_distance = settings.anticipation_distance + extra;
    // Tight boxes first: the fat ones overlap far more often than the polygons. Each box is
    // widened by the anticipation distance; one of them by the extra reach too.
    Aabb first = boxes_[p.first];
    if (extra > 0.0) {
      first.lower = first.lower - Vec2{extra, extra};
      first.upper = first.upper + Vec2{extra, extra};
    }
    if (!overlaps(first, boxes_[p.second])) continue;
    const std::int64_t g = glued.find(p.first, p.second);
    if (g >= 0 && interfaces[static_cast<std::size_t>(g)].intact) continue;
    const Manifold m =
        collide_polygons(particles.polygon[p.first], particles.predicted[p.first],
                         particles.polygon[p.second], particles.predicted[p.second], mo);
    if (m.count == 0) continue;
    manifolds_.push_back(m);
    pairs_.push_back(p);
    for (int k = 0; k < m.count; ++k) {
      keys_.push_back({body_pair_key(p.first, p.second), m.points[k].feature, 0.0, 0.0});
    }
  }
}

void ContactProblem::build_rows(const ParticleState& particles,
                                std::span<const std::uint32_t> interface_rows,
                                std::span<const GluedInterface> interfaces,
                                const InterfacePairs& glued, double rigid_beta,
                                const ContactSettings& settings,
                                std::span<const InverseMass> inv_mass) {
  const double h = settings.dt;
  const double h_theta = h * settings.theta;
  const double gap_time = settings.gap_at_next_prediction ? h : h_theta;
  rows_.clear();
  sites_.clear();
  for (std::uint32_t k : interface_rows) {
    const GluedInterface& g = interfaces[k];
    const double beta = g.compliance > 0.0 ? 1.0 : rigid_beta;
    Vec2 point;
    ConstraintRow row = interface_row(g, particles.predicted[g.body_a],
                                      particles.predicted[g.body_b], beta, h, h_theta, point);
    row.body_a = particles.body_of(g.body_a);
    row.body_b = particles.body_of(g.body_b);
    prepare_row(row, point - particles.body_predicted[row.body_a].p,
                point - particles.body_predicted[row.body_b].p, inv_mass);
    rows_.push_back(row);
    sites_.push_back({g.body_a, g.body_b, point, k, 0.0});
  }
  interface_rows_ = rows_.size();
  for (std::size_t i = 0; i < manifolds_.size(); ++i) {
    const Manifold& m = manifolds_[i];
    const std::uint32_t a = pairs_[i].first;
    const std::uint32_t b = pairs_[i].second;
    const std::int64_t g = glued.find(a, b);
    const double mu =
        g >= 0 ? interfaces[static_cast<std::size_t>(g)].material.mu : settings.friction;
    for (int k = 0; k < m.count; ++k) {
      ConstraintRow row = contact_row(m, k, mu, h_theta, gap_time, settings);
      row.body_a = particles.body_of(a);
      row.body_b = particles.body_of(b);
      prepare_row(row, m.points[k].point - particles.body_predicted[row.body_a].p,
                  m.points[k].point - particles.body_predicted[row.body_b].p, inv_mass);
      rows_.push_back(row);
      sites_.push_back({a, b, m.points[k].point, -1, m.points[k].gap});
    }
  }
}

void ContactProblem::warm_start(bool on, std::span<BodyVelocity> velocity,
                                std::span<const InverseMass> inv_mass) {
  if (!on) {
    for (ConstraintRow& r : rows_) r.impulse_n = r.impulse_t = 0.0;
    warm_impulses_.assign(rows_.size(), Vec2{});
    return;
  }
  // Both key lists are sorted by pair (the broad phase reports sorted pairs): a merge-walk.
  std::size_t j = 0;
  for (std::size_t k = 0; k < keys_.size(); ++k) {
    const ContactKey& key = keys_[k];
    while (j < previous_.size() && previous_[j].pair < key.pair) ++j;
    ConstraintRow& row = rows_[interface_rows_ + k];
    for (std::size_t i = j; i < previous_.size() && previous_[i].pair == key.pair; ++i) {
      if (previous_[i].feature == key.feature) {
        row.impulse_n = previous_[i].impulse_n;
        row.impulse_t = previous_[i].impulse_t;
        break;
      }
    }
  }
  apply_impulses(rows_, velocity, inv_mass);
  warm_impulses_.resize(rows_.size());
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    warm_impulses_[k] = {rows_[k].impulse_n, rows_[k].impulse_t};
  }
}

void ContactProblem::point_keys(std::vector<std::uint64_t>& out) const {
  out.clear();
  for (const ContactKey& k : keys_) {
    out.push_back(k.pair);
    out.push_back(k.feature);
  }
}

bool ContactProblem::same_points(const std::vector<std::uint64_t>& kept) const {
  if (kept.size() != 2 * keys_.size()) return false;
  for (std::size_t k = 0; k < keys_.size(); ++k) {
    if (kept[2 * k] != keys_[k].pair || kept[2 * k + 1] != keys_[k].feature) return false;
  }
  return true;
}

void ContactProblem::store_impulses() {
  for (std::size_t k = 0; k < keys_.size(); ++k) {
    keys_[k].impulse_n = rows_[interface_rows_ + k].impulse_n;
    keys_[k].impulse_t = rows_[interface_rows_ + k].impulse_t;
  }
  previous_.swap(keys_);
}

void ContactProblem::save_warm_start(StateWriter& out) const {
  out.tag("warm start");
  out.size(previous_.size());
  for (const ContactKey& k : previous_) {
    out.u64(k.pair);
    out.u64(k.feature);
    out.f64(k.impulse_n);
    out.f64(k.impulse_t);
  }
}

void ContactProblem::restore_warm_start(StateReader& in) {
  in.tag("warm start");
  const std::size_t n = in.size(in.left() / 32, "warm-start point");
  std::vector<ContactKey> points(n);
  for (std::size_t i = 0; i < n; ++i) {
    ContactKey& k = points[i];
    k.pair = in.u64();
    const std::uint64_t feature = in.u64();
    if (feature > UINT32_MAX) throw StateError("state: warm-start feature out of range");
    k.feature = static_cast<std::uint32_t>(feature);
    k.impulse_n = in.f64();
    k.impulse_t = in.f64();
    if (i > 0 && k.pair < points[i - 1].pair) {
      throw StateError("state: warm-start points not sorted by body pair");
    }
  }
  previous_ = std::move(points);
}

LocalProblem ContactProblem::local_problem(std::span<const BodyVelocity> v,
                                           std::span<const InverseMass> inv_mass) const {
  LocalProblem p = solver::local_problem(rows_, interface_rows_, v, inv_mass);
  if (!p.rows.empty()) p.row_start = warm_impulses_;
  for (std::size_t k = interface_rows_; k < warm_impulses_.size(); ++k) {
    p.guess.push_back(warm_impulses_[k].x);
    p.guess.push_back(warm_impulses_[k].y);
  }
  return p;
}

std::vector<ContactPoint> ContactProblem::contact_points(double dt) const {
  std::vector<ContactPoint> out;
  out.reserve(contact_rows());
  const double inv_h = 1.0 / dt;
  for (std::size_t k = interface_rows_; k < rows_.size(); ++k) {
    const RowSite& s = sites_[k];
    out.push_back({s.particle_a, s.particle_b, s.point, rows_[k].normal, s.gap,
                   rows_[k].impulse_n * inv_h, rows_[k].impulse_t * inv_h});
  }
  return out;
}

Vec2 ContactProblem::force_on(std::uint32_t particle, double dt) const {
  Vec2 f;
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    const Vec2 p = row_impulse(rows_[k]);
    if (sites_[k].particle_b == particle) f = f + p;
    if (sites_[k].particle_a == particle) f = f - p;
  }
  return (1.0 / dt) * f;
}

} // namespace fracture::solver
