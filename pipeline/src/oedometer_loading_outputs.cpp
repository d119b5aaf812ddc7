// The oedometer loading's outputs (oedometer_loading.hpp): series rows, fractures.csv, frames,
// exported contact problems, fragments.csv and summary.json with its invariants.
#include "oedometer_loading.hpp"

#include "fracture/pipeline/contact_problem_file.hpp"

#include "fracture/output/atomic_file.hpp"

#include "build_identity.hpp"
#include "oedometer_frames.hpp"
#include "scene_common.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

namespace fracture::pipeline::detail {
namespace {

// The invariants' bounds (summary.json "invariants", docs/ensembles.md "Invariants").
inline constexpr double kOverlapBoundFraction = 0.02; ///< of the mean particle diameter
inline constexpr double kMassRelativeBound = 1e-12;
/// Energy made by the scheme, as a fraction of the platen load's work, plus the round-off of
/// a potential energy m g H summed over the particles.
inline constexpr double kEnergyGainWorkFraction = 1e-3;
inline constexpr double kEnergyGainRoundOff = 1e-12;

} // namespace

// Vertices beyond the side walls' inner faces or below the floor, m. Not the platen: it is
// narrower than the box by its clearance on each side, so a particle's corner may rise beside
// it legitimately; its contacts with the particles are in the overlap measure.
template <SceneWorld W> void OedometerLoading<W>::check_inside() {
  const double width = sample_.box_width;
  for (std::uint32_t b = glued_.first; b < glued_.first + glued_.count; ++b) {
    for (const solver::Vec2& v : world_vertices(world_.polygon(b), world_.transform(b))) {
      outside_max_ = std::max({outside_max_, -v.x, v.x - width, -v.y});
    }
  }
}

template <SceneWorld W> void OedometerLoading<W>::record() {
  const auto t0 = Clock::now();
  fragment_ids(glued_.count, world_.interfaces(), glued_.first, &fragments_);
  const double u = platen_displacement();
  series_.add_row({world_.time(), s_.loading.stress_at(world_.time()), u / sample_.settled_height,
                   broken_fraction(), u, static_cast<double>(fragments_),
                   static_cast<double>(last_contacts_), static_cast<double>(last_iterations_),
                   last_residual_, last_contact_residual_, static_cast<double>(unselected_steps_),
                   static_cast<double>(capped_steps_), world_.kinetic_energy(),
                   world_.velocity(platen_).y, overlap_now(), energy_balance()});
  // The balance may only fall (dissipation): a rise from its lowest value so far is energy the
  // scheme made, however much was dissipated before it.
  const double balance = energy_balance();
  energy_balance_min_ = std::min(energy_balance_min_, balance);
  energy_gain_max_ = std::max(energy_gain_max_, balance - energy_balance_min_);
  check_inside();
  output_time_ += seconds_since(t0);
}

template <SceneWorld W> void OedometerLoading<W>::note_fractures(std::int64_t done, bool jumped) {
  const auto interfaces = world_.interfaces();
  std::vector<std::size_t> fresh;
  for (std::size_t k = 0; k < interfaces.size(); ++k) {
    if (!interfaces[k].intact && !fracture_noted_[k]) fresh.push_back(k);
  }
  std::stable_sort(fresh.begin(), fresh.end(), [&](std::size_t a, std::size_t b) {
    return interfaces[a].broken_at_time < interfaces[b].broken_at_time;
  });
  std::size_t broken = broken_count() - fresh.size();
  for (const std::size_t k : fresh) {
    fracture_noted_[k] = 1;
    ++broken;
    const solver::GluedInterface& g = interfaces[k];
    fractures_.add_row({g.broken_at_time, static_cast<double>(done), static_cast<double>(k),
                        static_cast<double>(sample_.particle_of(g.body_a - glued_.first)),
                        static_cast<double>(sample_.particle_of(g.body_b - glued_.first)),
                        jumped ? 1.0 : 0.0,
                        static_cast<double>(broken) / static_cast<double>(initial_intact_)});
  }
}

template <SceneWorld W> void OedometerLoading<W>::write_frame() {
  const auto t0 = Clock::now();
  frames_.write(frame_of(world_, sample_, glued_, platen_, s_.material.m, fragments_));
  output_time_ += seconds_since(t0);
}

template <SceneWorld W> void OedometerLoading<W>::replay_frame() {
  const std::size_t index = replayed_frames_++;
  if (!frames_.to_rewrite().contains(index)) return;
  const auto t0 = Clock::now();
  frames_.rewrite(index, frame_of(world_, sample_, glued_, platen_, s_.material.m, fragments_));
  std::cerr << "fracture: frame " << index << " written again by the replay (its files were "
            << "damaged)\n";
  output_time_ += seconds_since(t0);
}

template <SceneWorld W> void OedometerLoading<W>::check_frames_replayed() const {
  if (frames_.to_rewrite().empty()) return;
  throw std::runtime_error("--resume: the replay passed " + std::to_string(replayed_frames_) +
                           " frames but not frame " +
                           std::to_string(*frames_.to_rewrite().begin()) +
                           ", whose files are damaged (the checkpoint's frame times do not "
                           "match the scene's output.frame_interval)");
}

// A contact overlap beyond this fraction of the mean particle diameter is worth a warning: the
// velocity-level law never pushes bodies apart, so an overlap found is kept, and the forces
// across it are those of a pair that has already interpenetrated.
inline constexpr double kOverlapWarningFraction = 0.1;

template <SceneWorld W> void OedometerLoading<W>::warn_of_overlap() {
  if (!(overlap_max_ > kOverlapWarningFraction * mean_particle_diameter_)) return;
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "the deepest contact overlap of the loading is %.3g m, %.0f %% of the mean "
                "particle diameter (%.3g m)",
                overlap_max_, 100.0 * overlap_max_ / mean_particle_diameter_,
                mean_particle_diameter_);
  std::string w = std::string(buf) +
                  ": the contact law did not keep the bodies apart (the velocity-level law keeps "
                  "an overlap once made). Seen causes: a body set in motion within a step faster "
                  "than the anticipation distance per step, pinned pairs turning into each other "
                  "with solver.hinges = \"joint\", an unconverged contact solver; series.csv "
                  "column max_overlap [m] says when (docs/oedometer.md)";
  std::cerr << "fracture: warning: " << w << '\n';
  warnings_.push_back(std::move(w));
}

// One step's contact problem as RUN_DIR/contact_problems/step_<n>.hdf5 (FCLib, docs/output.md).
template <SceneWorld W>
void OedometerLoading<W>::export_contact_problem(std::int64_t step,
                                                 const solver::ContactSolveReport& contact) {
  const auto t0 = Clock::now();
  write_contact_problem(
      context_.out_dir, "step_" + std::to_string(step), world_.last_local_problem(),
      "fracture oedometer, loading step " + std::to_string(step),
      std::string(contact.fell_back                                   ? "nlgs (newton fell back)"
                  : contact.solver == solver::ContactSolverKind::nlgs ? "nlgs"
                                                                      : "newton") +
          ", natural-map residual " + std::to_string(contact.residual));
  ++contact_problems_written_;
  output_time_ += seconds_since(t0);
}

template <SceneWorld W>
nlohmann::json OedometerLoading<W>::summary(std::int64_t steps, bool stopped, double loop_time,
                                            double replay_time, double final_output_time) const {
  const double e = s_.options.world.thickness, width = sample_.box_width;
  double mass_final = 0.0;
  for (std::uint32_t b = glued_.first; b < glued_.first + glued_.count; ++b) {
    mass_final += world_.mass(b);
  }
  const double u = platen_displacement();
  nlohmann::json j;
  j["steps"] = steps;
  j["steps_total"] = s_.total_steps();
  j["completed"] = !stopped;
  j["resumed_from_step"] = resume_from_ ? resume_from_->steps : 0;
  // "state": state.bin restored; "replay": the steps replayed; null: not resumed.
  // "branch": started from another run's state (--branch); then branched_from names it.
  j["resumed_by"] = !resume_from_ ? nlohmann::json(nullptr)
                    : !context_.branch_from.empty()
                        ? nlohmann::json("branch")
                        : nlohmann::json(restored_ ? "state" : "replay");
  j["branched_from"] =
      context_.branch_from.empty()
          ? nlohmann::json(nullptr)
          : nlohmann::json{{"dir", context_.branch_from.string()}, {"step", resume_from_->steps}};
  j["build"] = {{"identity", build_identity()}, {"description", build_description()}};
  j["warnings"] = warnings_;
  j["interfaces_initial"] = initial_intact_;
  j["interfaces_broken_in_deposit"] = sample_.interfaces.size() - initial_intact_;
  j["first_fracture_time"] = first_fracture_.json();
  // Paper: t_F = F0f / |T_dot|, F0f of an interface of the mean area S: sigma_f S / (sigma_dot e
  // W).
  double mean_area = 0.0;
  for (const PreparedSample::Interface& f : sample_.interfaces) mean_area += f.length * e;
  mean_area /= static_cast<double>(std::max<std::size_t>(1, sample_.interfaces.size()));
  j["t_F"] =
      law::fracture_yield_force(s_.material, mean_area) / (s_.loading.stress_rate * e * width);
  j["mean_interface_area"] = mean_area;
  j["final"] = {{"time", world_.time()},
                {"strain", u / sample_.settled_height},
                {"broken_fraction", broken_fraction()},
                {"platen_displacement", u},
                {"stress", s_.loading.stress_at(world_.time())},
                {"fragments", fragments_},
                {"platen_angle", world_.angle(platen_)},
                {"state_hash", std::to_string(world_.state_hash())}};
  j["mass_initial_kg"] = mass_initial_;
  j["mass_final_kg"] = mass_final;
  j["max_outside_box_m"] = outside_max_;
  j["max_overlap_m"] = overlap_max_;
  if (origins_) j["overlap_origins"] = origins_->summary();
  j["mean_particle_diameter_m"] = mean_particle_diameter_;
  j["load_work_J"] = load_work_;
  j["invariants"] = invariants(mass_final);
  add_solver_summary(j, steps);
  j["vtk_frames"] = frames_.frames();
  j["profile"] = profile_json(world_.total_profile());
  j["profile_cpu"] = profile_cpu_json(world_.total_profile());
  j["nlgs_row_visits"] = world_.total_profile().row_visits;
  j["timing"] = {{"build_s", build_time_},
                 {"loading_s", loop_time},
                 {"replay_s", replay_time},
                 {"output_in_loop_s", output_time_},
                 {"final_output_s", final_output_time}};
  return j;
}

// What the contact solver and the event jumps did over the loading, and the fractures.
template <SceneWorld W>
void OedometerLoading<W>::add_solver_summary(nlohmann::json& j, std::int64_t steps) const {
  j["iterations_mean"] = steps > 0 ? iterations_sum_ / static_cast<double>(steps) : 0.0;
  j["contact_residual"] = {
      {"mean", steps > 0 ? contact_residual_sum_ / static_cast<double>(steps) : 0.0},
      {"max", contact_residual_max_}};
  j["contact_solver"] = {
      {"solver",
       s_.options.world.contact_solver == solver::ContactSolverKind::nlgs ? "nlgs" : "newton"},
      {"newton_fallback_steps", newton_fallbacks_},
      {"newton_skipped_steps", newton_skipped_},
      {"newton_failed_attempts_s", newton_failed_seconds_},
      {"steps_without_selection", unselected_steps_},
      {"capped_steps", capped_steps_}};
  j["substeps_after_capped"] = {{"substeps", s_.substeps_after_capped},
                                {"substepped_steps", substepped_steps_}};
  j["redetections"] = {{"passes", s_.options.world.redetections},
                       {"redetected_steps", redetected_steps_},
                       {"redetections", redetections_}};
  j["overlap_projection"] = {{"fraction", s_.options.world.overlap_projection},
                             {"projected_steps", projected_steps_},
                             {"capped_steps", projection_capped_},
                             {"sweeps_max", projection_sweeps_max_},
                             {"deepest_unprojected_m", overlap_unprojected_max_}};
  j["contact_problems_written"] = contact_problems_written_;
  // Fragment method: solves whose cracks' Coulomb active set stopped without proving the least
  // energy (docs/fragment-solver.md, "Closed cracks"); 0 for the particle method.
  j["crack_stalled_solves"] = crack_stalls_;
  j["event_jump"] = {{"enabled", s_.event_jump},
                     {"jumps", jumps_},
                     {"steps_saved", steps_jumped_},
                     {"time_jumped_s", static_cast<double>(steps_jumped_) * s_.options.world.dt},
                     {"max_speed_at_jump", max_speed_at_jump_},
                     {"frozen_displacement_bound_m", frozen_displacement_}};
  nlohmann::json first = nlohmann::json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(10, fractures_.rows()); ++i) {
    first.push_back(fractures_.at(i, 0));
  }
  j["fractures"] = {{"count", fractures_.rows()}, {"first_times", first}};
  if (const auto factorizations = force_factorizations(world_)) {
    j["force_factorizations"] = *factorizations; // fragments formed + closed-crack sets
  }
}

// The invariants: physical checks that do not depend on chaos, so that every run at every
// setting must hold them (docs/ensembles.md, "Invariants"). A completed run that breaks one
// still exits 0 with its results (its numbers are what the setting gives); the ensemble
// command and the comparison refuse it. A particle outside the box is not here: it stops the
// run with an error (check_escape).
template <SceneWorld W> nlohmann::json OedometerLoading<W>::invariants(double mass_final) const {
  nlohmann::json checks = nlohmann::json::object();
  bool held = true;
  const auto check = [&](const char* name, double value, double bound, const char* unit,
                         const char* meaning) {
    const bool ok = value <= bound; // false for NaN
    held = held && ok;
    checks[name] = {
        {"value", value}, {"bound", bound}, {"unit", unit}, {"held", ok}, {"meaning", meaning}};
  };
  const double size_bound = kOverlapBoundFraction * mean_particle_diameter_;
  check("overlap", overlap_max_, size_bound, "m",
        "deepest contact overlap of any step <= 2 % of the mean particle diameter");
  check("outside_box", outside_max_, size_bound, "m",
        "farthest particle vertex beyond a side wall or the floor at any series row <= 2 % of "
        "the mean particle diameter");
  check("mass", std::abs(mass_final - mass_initial_) / mass_initial_, kMassRelativeBound, "1",
        "particles' total mass at the end against the sample's polygons, relative");
  // m g H: the scale of the potential energy's round-off
  const double weight_height =
      mass_initial_ * length(s_.options.world.gravity) * sample_.settled_height;
  check("energy_gain", energy_gain_max_,
        kEnergyGainWorkFraction * std::abs(load_work_) + kEnergyGainRoundOff * weight_height, "J",
        "largest rise of the energy balance (kinetic + gravity potential energy - initial - "
        "work of the platen load) above its lowest value so far, at the series rows, <= 1e-3 "
        "of the load's work: the scheme may only dissipate");
  return {{"held", held}, {"checks", checks}};
}

template <SceneWorld W> void OedometerLoading<W>::write_fragments() const {
  const std::vector<std::int64_t> id =
      fragment_ids(glued_.count, world_.interfaces(), glued_.first, nullptr);
  fragment_table(id, sample_, s_.density * s_.options.world.thickness)
      .write(context_.out_dir / "fragments.csv");
}

// The members defined here, for both worlds (the class itself is instantiated in
// oedometer_loading.cpp).
#define FRACTURE_LOADING_OUTPUTS(world)                                                            \
  template void OedometerLoading<world>::check_inside();                                           \
  template void OedometerLoading<world>::record();                                                 \
  template void OedometerLoading<world>::note_fractures(std::int64_t, bool);                       \
  template void OedometerLoading<world>::write_frame();                                            \
  template void OedometerLoading<world>::replay_frame();                                           \
  template void OedometerLoading<world>::check_frames_replayed() const;                            \
  template void OedometerLoading<world>::warn_of_overlap();                                        \
  template void OedometerLoading<world>::export_contact_problem(                                   \
      std::int64_t, const solver::ContactSolveReport&);                                            \
  template nlohmann::json OedometerLoading<world>::summary(std::int64_t, bool, double, double,     \
                                                           double) const;                          \
  template void OedometerLoading<world>::add_solver_summary(nlohmann::json&, std::int64_t) const;  \
  template nlohmann::json OedometerLoading<world>::invariants(double) const;                       \
  template void OedometerLoading<world>::write_fragments() const;
FRACTURE_LOADING_OUTPUTS(solver::World)
FRACTURE_LOADING_OUTPUTS(solver::FragmentWorld)
#undef FRACTURE_LOADING_OUTPUTS

} // namespace fracture::pipeline::detail
