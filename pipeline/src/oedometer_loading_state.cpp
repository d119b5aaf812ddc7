// The oedometer loading's checkpoints (oedometer_loading.hpp): checkpoint.json, and state.bin,
// the world's saved state followed by the loading's own.
#include "oedometer_loading.hpp"

#include "build_identity.hpp"
#include "series_state.hpp"

#include <cstdint>
#include <iostream>
#include <string>

namespace fracture::pipeline::detail {

template <SceneWorld W>
void OedometerLoading<W>::check_state_build(const std::filesystem::path& state_dir) {
  const std::string& here = build_identity();
  const std::string& there = resume_from_->build;
  if (there == here && here != "unknown") return;
  const bool branch = !context_.branch_from.empty();
  const std::string written =
      there.empty() ? "names no build (written before checkpoints recorded one)"
                    : "was written by another build (" + there + "; this one is " + here + ")";
  std::string w = std::string(branch ? "--branch: " : "--resume: ") +
                  (state_dir / "checkpoint.json").string() + " " + written +
                  ": the run continues from its saved state, and its steps from step " +
                  std::to_string(resume_from_->steps) + " on are this build's";
  if (!branch) {
    w += "; to check the whole run against this build, replay it: fracture run --resume " +
         context_.out_dir.string() + " --replay";
  }
  std::cerr << "fracture: warning: " << w << '\n';
  warnings_.push_back(std::move(w));
}

template <SceneWorld W> void OedometerLoading<W>::write_checkpoint_files(std::int64_t steps) {
  const std::filesystem::path& dir = context_.out_dir;
  series_.write(dir / "series.csv");
  fractures_.write(dir / "fractures.csv");
  if (origins_) origins_->events().write(dir / "overlap_events.csv");
  Checkpoint c;
  c.steps = steps;
  c.state_hash = world_.state_hash();
  c.frame_times = frames_.times();
  c.frame_files = frames_.files();
  record_cost(c, earlier_ + this_process(context_));
  write_checkpoint(dir, std::move(c), save_state());
}

namespace {

// checksum() of every value of the sample (geometry, the deposit's damage and fractures): a
// sample.json edited after the checkpoint is refused on restore.
std::uint64_t sample_fingerprint(const PreparedSample& sample) {
  solver::StateWriter w;
  for (double x :
       {sample.box_width, sample.thickness, sample.settled_height, sample.deposit_time}) {
    w.f64(x);
  }
  w.i64(sample.grains);
  w.i64(sample.deposit_steps);
  for (const PreparedSample::Particle& p : sample.particles) {
    w.i64(p.grain);
    for (const solver::Vec2& v : p.vertices) w.vec2(v);
  }
  for (const PreparedSample::Interface& f : sample.interfaces) {
    w.u64(f.a);
    w.u64(f.b);
    for (const solver::Vec2& v : {f.start, f.end, f.normal}) w.vec2(v);
    w.f64(f.length);
    w.f64(f.damage);
    w.boolean(f.broken);
  }
  if (sample.has_pieces()) { // (a sample of convex grains has the fingerprint it always had)
    for (const PreparedSample::Particle& p : sample.particles) w.i64(p.particle_id);
  }
  return checksum(w.bytes());
}

} // namespace

// The loading's part of state.bin follows the world's, in this order; a field added here is
// read back in the same place (a state.bin of another build is refused by its section tags or
// its size only when they differ: `--replay` checks the whole run).
template <SceneWorld W> std::string OedometerLoading<W>::save_state() const {
  solver::StateWriter out;
  world_.save_state(out);
  out.tag("oedometer loading 4");
  out.u64(sample_fingerprint(sample_));
  out.size(fragments_);
  out.f64(outside_max_);
  out.f64(overlap_max_);
  out.f64(energy_initial_);
  out.f64(load_work_);
  out.f64(energy_gain_max_);
  out.f64(energy_balance_min_);
  out.i64(last_iterations_);
  out.f64(last_residual_);
  out.f64(iterations_sum_);
  out.f64(last_contact_residual_);
  out.f64(contact_residual_sum_);
  out.f64(contact_residual_max_);
  out.i64(newton_fallbacks_);
  out.i64(newton_skipped_);
  out.f64(newton_failed_seconds_);
  out.i64(unselected_steps_);
  out.i64(capped_steps_);
  out.i64(crack_stalls_);
  out.i64(projected_steps_);
  out.i64(projection_capped_);
  out.i64(projection_sweeps_max_);
  out.f64(overlap_unprojected_max_);
  out.boolean(last_capped_);
  out.i64(substepped_steps_);
  out.i64(contact_problems_written_);
  out.i64(jumps_);
  out.i64(steps_jumped_);
  out.f64(frozen_displacement_);
  out.f64(max_speed_at_jump_);
  out.f64(chain_frozen_);
  out.boolean(quiet_ready_);
  out.size(last_contacts_);
  out.f64(output_time_);
  out.boolean(first_fracture_.time().has_value());
  out.f64(first_fracture_.time().value_or(0.0));
  out.size(fracture_noted_.size());
  for (char c : fracture_noted_) out.boolean(c != 0);
  out.boolean(quiet_.has_value());
  if (quiet_) quiet_->save_state(out);
  save_series(out, series_);
  save_series(out, fractures_);
  // Last and optional: a state without it (an older build's, or a run without the events)
  // restores with the events starting empty.
  if (origins_) origins_->save_state(out);
  return out.bytes();
}

template <SceneWorld W> void OedometerLoading<W>::restore_state(std::string_view bytes) {
  const std::filesystem::path file =
      (context_.branch_from.empty() ? context_.out_dir : context_.branch_from) / "state.bin";
  try {
    solver::StateReader in(bytes);
    world_.restore_state(in);
    in.tag("oedometer loading 4");
    if (in.u64() != sample_fingerprint(sample_)) {
      throw solver::StateError("the run's sample.json differs from the checkpoint's sample "
                               "(edited after the checkpoint?)");
    }
    fragments_ = in.size(world_.body_count(), "fragment");
    outside_max_ = in.f64();
    overlap_max_ = in.f64();
    energy_initial_ = in.f64();
    load_work_ = in.f64();
    energy_gain_max_ = in.f64();
    energy_balance_min_ = in.f64();
    last_iterations_ = in.i64();
    last_residual_ = in.f64();
    iterations_sum_ = in.f64();
    last_contact_residual_ = in.f64();
    contact_residual_sum_ = in.f64();
    contact_residual_max_ = in.f64();
    newton_fallbacks_ = in.i64();
    newton_skipped_ = in.i64();
    newton_failed_seconds_ = in.f64();
    unselected_steps_ = in.i64();
    capped_steps_ = in.i64();
    crack_stalls_ = in.i64();
    projected_steps_ = in.i64();
    projection_capped_ = in.i64();
    projection_sweeps_max_ = in.i64();
    overlap_unprojected_max_ = in.f64();
    last_capped_ = in.boolean();
    substepped_steps_ = in.i64();
    contact_problems_written_ = in.i64();
    jumps_ = in.i64();
    steps_jumped_ = in.i64();
    frozen_displacement_ = in.f64();
    max_speed_at_jump_ = in.f64();
    chain_frozen_ = in.f64();
    quiet_ready_ = in.boolean();
    last_contacts_ = in.size(SIZE_MAX, "contact");
    output_time_ = in.f64();
    const bool broke = in.boolean();
    const double first = in.f64();
    first_fracture_ = FirstFracture{};
    if (broke) first_fracture_.set(first);
    in.expect_size(fracture_noted_.size(), "interface");
    for (char& c : fracture_noted_) c = in.boolean() ? 1 : 0;
    // The quiet window, when both runs have one (a branch may switch solver.event_jump: a new
    // window then starts empty, and one the branch does not use is read past).
    if (in.boolean()) {
      solver::QuietDetector saved(s_.quiet);
      saved.restore_state(in);
      if (quiet_) *quiet_ = std::move(saved);
    }
    if (!quiet_) quiet_ready_ = false;
    restore_series(in, series_);
    restore_series(in, fractures_);
    if (!in.done() && origins_) {
      origins_->restore_state(in);
    } else if (!in.done()) {
      // A run with the events branched or resumed without them: read past their section.
      OverlapOrigins(1.0, {}).restore_state(in);
    }
    if (!in.done()) {
      throw solver::StateError("state: " + std::to_string(in.left()) + " bytes after the end");
    }
  } catch (const std::runtime_error& e) { // StateError, or a restored series value refused
    std::string what = e.what();
    if (what.find("expected section '" + std::string(W::kStateTag) + "'") != std::string::npos) {
      what += " (" + state_format_hint(W::kStateTag) + ")";
    }
    if (!context_.branch_from.empty()) {
      throw ConfigError("--branch: " + file.string() + ": " + what +
                        "; a branch needs a saved state this build can read");
    }
    throw ConfigError("--resume: " + file.string() + ": " + what +
                      "; resume by replaying the steps instead: fracture run --resume " +
                      context_.out_dir.string() + " --replay");
  }
}

// The members defined here, for both worlds (the class itself is instantiated in
// oedometer_loading.cpp).
#define FRACTURE_LOADING_STATE(world)                                                              \
  template void OedometerLoading<world>::check_state_build(const std::filesystem::path&);          \
  template void OedometerLoading<world>::write_checkpoint_files(std::int64_t);                     \
  template std::string OedometerLoading<world>::save_state() const;                                \
  template void OedometerLoading<world>::restore_state(std::string_view);
FRACTURE_LOADING_STATE(solver::World)
FRACTURE_LOADING_STATE(solver::FragmentWorld)
#undef FRACTURE_LOADING_STATE

} // namespace fracture::pipeline::detail
