#include "overlap_origins.hpp"

#include "series_state.hpp"

#include <array>
#include <iterator>
#include <stdexcept>

namespace fracture::pipeline::detail {

const char* origin_name(OverlapOrigin o) {
  switch (o) {
  case OverlapOrigin::landing:
    return "landing";
  case OverlapOrigin::deepening:
    return "deepening";
  case OverlapOrigin::appeared:
    return "appeared";
  case OverlapOrigin::broken_interface:
    return "broken_interface";
  }
  return "unknown";
}

OverlapOrigin classify_overlap(const double* before, double depth, bool broken_interface) {
  if (before != nullptr)
    return *before > -depth ? OverlapOrigin::landing : OverlapOrigin::deepening;
  return broken_interface ? OverlapOrigin::broken_interface : OverlapOrigin::appeared;
}

OverlapOrigins::OverlapOrigins(double depth, std::span<const solver::GluedInterface> interfaces)
    : depth_(depth), events_({{"time", "s"},
                              {"step", "1"},
                              {"particle_a", "1"},
                              {"particle_b", "1"},
                              {"origin", "1"},
                              {"in_problem_before", "1"},
                              {"gap_before", "m"},
                              {"gap", "m"},
                              {"capped_before", "1"},
                              {"spin_a", "rad/s"},
                              {"spin_b", "rad/s"}}) {
  if (!(depth > 0.0)) throw std::invalid_argument("overlap events: the depth must be > 0 m");
  for (std::size_t i = 0; i < interfaces.size(); ++i) {
    interface_[key(interfaces[i].body_a, interfaces[i].body_b)] = i;
  }
}

std::uint64_t OverlapOrigins::key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

void OverlapOrigins::gather(std::span<const solver::ContactPoint> contacts) {
  now_.clear();
  for (const solver::ContactPoint& c : contacts) {
    const auto [it, added] = now_.try_emplace(key(c.body_a, c.body_b), c.gap);
    if (!added) it->second = std::min(it->second, c.gap);
  }
}

void OverlapOrigins::end_episodes() {
  for (auto it = episode_.begin(); it != episode_.end();) {
    const auto n = now_.find(it->first);
    it = n == now_.end() || n->second >= 0.0 ? episode_.erase(it) : std::next(it);
  }
}

void OverlapOrigins::note_deepest(double time) {
  for (const auto& [k, gap] : now_) {
    // Ties to the lowest pair: the same record whatever the hash map's order.
    if (-gap < deepest_.overlap || (-gap == deepest_.overlap && k >= deepest_.pair)) continue;
    deepest_.overlap = -gap;
    deepest_.time = time;
    deepest_.pair = k;
    const auto e = episode_.find(k);
    deepest_.by_origin = e == episode_.end() ? std::array<double, 4>{} : e->second;
  }
}

namespace {
constexpr std::array kOrigins{OverlapOrigin::landing, OverlapOrigin::deepening,
                              OverlapOrigin::appeared, OverlapOrigin::broken_interface};
} // namespace

nlohmann::json OverlapOrigins::summary() const {
  nlohmann::json by = nlohmann::json::object();
  nlohmann::json split = nlohmann::json::object();
  double in_events = 0.0;
  for (OverlapOrigin o : kOrigins) {
    std::int64_t n = 0;
    double grown = 0.0, deepest = 0.0;
    for (std::size_t r = 0; r < events_.rows(); ++r) {
      if (static_cast<int>(events_.at(r, 4)) != static_cast<int>(o)) continue;
      ++n;
      const double before = events_.at(r, 5) != 0.0 ? std::max(-events_.at(r, 6), 0.0) : 0.0;
      grown += -events_.at(r, 7) - before;
      deepest = std::max(deepest, -events_.at(r, 7));
    }
    by[origin_name(o)] = {{"events", n}, {"grown_m", grown}, {"deepest_m", deepest}};
    const double part = deepest_.by_origin[static_cast<std::size_t>(o) - 1];
    split[origin_name(o)] = part;
    in_events += part;
  }
  // The rest: grown by less than d a step, or there at the first step; negative where the
  // overlap shrank between its events. The parts add up to the overlap.
  split["outside_events"] = deepest_.overlap - in_events;
  return {
      {"depth_m", depth_},
      {"file", "overlap_events.csv"},
      {"meaning",
       "events: overlaps that grew by more than depth_m in one step, by what the pair was at the "
       "step before (docs/ensembles.md, \"Where overlaps come from\"), the rows of the file; "
       "grown_m: their growth summed; deepest: the deepest overlap seen from the second step on, "
       "split into what its pair gained in events of each origin since it last stopped "
       "overlapping and the rest (grown by less than depth_m a step, or there at the first step; "
       "negative where it shrank between events)"},
      {"origins", by},
      {"deepest",
       {{"overlap_m", deepest_.overlap},
        {"time_s", deepest_.time},
        {"particle_a", deepest_.pair >> 32},
        {"particle_b", deepest_.pair & 0xffffffffu},
        {"split_m", split}}}};
}

void OverlapOrigins::save_state(solver::StateWriter& out) const {
  out.tag("overlap origins 1");
  out.boolean(have_before_);
  out.f64(before_time_);
  std::vector<std::pair<std::uint64_t, double>> pairs(before_.begin(), before_.end());
  std::sort(pairs.begin(), pairs.end());
  out.size(pairs.size());
  for (const auto& [k, gap] : pairs) {
    out.u64(k);
    out.f64(gap);
  }
  std::vector<std::pair<std::uint64_t, std::array<double, 4>>> episodes(episode_.begin(),
                                                                        episode_.end());
  std::sort(episodes.begin(), episodes.end());
  out.size(episodes.size());
  for (const auto& [k, parts] : episodes) {
    out.u64(k);
    for (double x : parts) out.f64(x);
  }
  out.f64(deepest_.overlap);
  out.f64(deepest_.time);
  out.u64(deepest_.pair);
  for (double x : deepest_.by_origin) out.f64(x);
  save_series(out, events_);
}

void OverlapOrigins::restore_state(solver::StateReader& in) {
  in.tag("overlap origins 1");
  have_before_ = in.boolean();
  before_time_ = in.f64();
  const std::size_t n = in.size(in.left() / 16, "overlap pair");
  before_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t k = in.u64();
    before_[k] = in.f64();
  }
  const std::size_t e = in.size(in.left() / 40, "overlap episode");
  episode_.clear();
  for (std::size_t i = 0; i < e; ++i) {
    std::array<double, 4>& parts = episode_[in.u64()];
    for (double& x : parts) x = in.f64();
  }
  deepest_.overlap = in.f64();
  deepest_.time = in.f64();
  deepest_.pair = in.u64();
  for (double& x : deepest_.by_origin) x = in.f64();
  output::CsvSeries restored(events_.columns());
  restore_series(in, restored);
  events_ = std::move(restored);
}

} // namespace fracture::pipeline::detail
