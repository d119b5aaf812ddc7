// Where a run's contact overlaps come from (output.overlap_events). Every step, each particle
// pair whose overlap at the predicted configuration (the deepest of its points) grew by more
// than d since the step before is an event, classified by what the pair was then:
//   landing           in the problem, overlapping by at most d: the pair closed and went on into
//                     the surface. The end-of-step gap rule's overshoot is this: the bias
//                     gap / (h theta) closes the gap by the step's end and leaves the approach
//                     velocity, which the next prediction q + h (1 - theta) v carries into the
//                     surface (docs/solver.md);
//   deepening         in the problem, overlapping by more than d: the overlap grew while the row
//                     was there (a solve not converged, or its linearisation);
//   appeared          not in the problem, not glued: beyond the reach of the step before, or
//                     both particles in one fragment then;
//   broken_interface  not in the problem, its interface broken since (a glued pair is not a
//                     contact pair): an interface broken at an overlap its joint row had let
//                     grow, or a pair already deep when its interface broke. A pair whose
//                     interface broke earlier and that comes back overlapping has appeared.
// d is 1 % of the mean particle diameter, half the overlap invariant's bound. Growth by less
// than d a step is not an event: the run's deepest overlap is split into what its pair gained in
// events of each origin since it last stopped overlapping, and the rest (grown slowly, there at
// the first step, or, negative, shrunk between events). The first step after a start or a branch
// has no step before and is not classified; a resume restores the step before from state.bin, so a
// resumed run records what the run without the stop records. Read-only: the steps are the same to
// the bit with or without.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fracture/output/csv_series.hpp"
#include "fracture/solver/contact/contact_problem.hpp"
#include "fracture/solver/law/interface.hpp"
#include "fracture/solver/state_archive.hpp"

namespace fracture::pipeline::detail {

/// d as a fraction of the mean particle diameter: half the overlap invariant's bound.
inline constexpr double kOverlapEventFraction = 0.01;

enum class OverlapOrigin : int { landing = 1, deepening = 2, appeared = 3, broken_interface = 4 };

/// "landing", "deepening", "appeared", "broken_interface".
const char* origin_name(OverlapOrigin o);

/// The origin of an overlap of a pair whose gap at the step before was `before` (nullptr: the
/// pair was not in that step's problem), with a broken interface between its particles or not.
OverlapOrigin classify_overlap(const double* before, double depth, bool broken_interface);

class OverlapOrigins {
public:
  /// `depth`: d above, m (> 0). `interfaces`: the world's, to tell which pairs have one.
  OverlapOrigins(double depth, std::span<const solver::GluedInterface> interfaces);

  /// After a step: its contact points (gaps at its predicted configuration), the world's
  /// interfaces now, the step's end time (s) and number (from the loading's start), whether the
  /// step before stopped at its sweep cap, and a particle's rotation rate (rad/s).
  template <class Spin>
  void observe(std::span<const solver::ContactPoint> contacts,
               std::span<const solver::GluedInterface> interfaces, double time, std::int64_t step,
               bool capped_before, Spin&& spin);

  /// overlap_events.csv: one row per event (columns in the .cpp; `origin` codes as OverlapOrigin).
  const output::CsvSeries& events() const { return events_; }
  /// summary.json "overlap_origins": per origin the events, their growth summed (m) and the
  /// deepest overlap among them (m); the deepest overlap seen and its split by origin; d.
  nlohmann::json summary() const;

  void save_state(solver::StateWriter& out) const;
  void restore_state(solver::StateReader& in);

private:
  static std::uint64_t key(std::uint32_t a, std::uint32_t b);
  /// Gathers the step's pairs (deepest gap each) into now_.
  void gather(std::span<const solver::ContactPoint> contacts);

  double depth_;
  bool have_before_ = false;
  double before_time_ = 0.0;                                 ///< s, the step before's end
  std::unordered_map<std::uint64_t, double> before_, now_;   ///< pair -> deepest gap, m
  std::unordered_map<std::uint64_t, std::size_t> interface_; ///< pair -> interface index
  /// Per overlapping pair with events: their growth by origin (code - 1) since the pair last
  /// stopped overlapping, m.
  std::unordered_map<std::uint64_t, std::array<double, 4>> episode_;
  struct Deepest {
    double overlap = 0.0, time = 0.0; ///< m, s
    std::uint64_t pair = 0;
    std::array<double, 4> by_origin{}; ///< m, the pair's episode then
  } deepest_;
  void end_episodes(); ///< drops the episodes of pairs no longer overlapping (now_)
  void note_deepest(double time);
  std::vector<std::pair<std::uint64_t, double>> sorted_; ///< scratch (state, row order)
  output::CsvSeries events_;
};

template <class Spin>
void OverlapOrigins::observe(std::span<const solver::ContactPoint> contacts,
                             std::span<const solver::GluedInterface> interfaces, double time,
                             std::int64_t step, bool capped_before, Spin&& spin) {
  gather(contacts);
  if (have_before_) {
    // Rows in pair order: the same file whatever the hash map's order.
    sorted_.assign(now_.begin(), now_.end());
    std::sort(sorted_.begin(), sorted_.end());
    for (const auto& [k, gap] : sorted_) {
      if (gap >= 0.0) continue;
      const auto b = before_.find(k);
      const double* before = b == before_.end() ? nullptr : &b->second;
      const double growth = -gap - (before != nullptr ? std::max(-*before, 0.0) : 0.0);
      if (growth <= depth_) continue;
      const auto g = interface_.find(k);
      // Broken since the problem of the step before was built: within its step, or the one
      // before it (the step's length taken as the time since the step before).
      const bool broken =
          g != interface_.end() && !interfaces[g->second].intact &&
          interfaces[g->second].broken_at_time > before_time_ - 1.5 * (time - before_time_);
      const OverlapOrigin o = classify_overlap(before, depth_, broken);
      episode_[k][static_cast<std::size_t>(o) - 1] += growth;
      const auto pa = static_cast<std::uint32_t>(k >> 32);
      const auto pb = static_cast<std::uint32_t>(k & 0xffffffffu);
      events_.add_row({time, static_cast<double>(step), static_cast<double>(pa),
                       static_cast<double>(pb), static_cast<double>(static_cast<int>(o)),
                       before != nullptr ? 1.0 : 0.0, before != nullptr ? *before : 0.0, gap,
                       capped_before ? 1.0 : 0.0, spin(pa), spin(pb)});
    }
    end_episodes();
    note_deepest(time);
  }
  before_.swap(now_);
  before_time_ = time;
  have_before_ = true;
}

} // namespace fracture::pipeline::detail
