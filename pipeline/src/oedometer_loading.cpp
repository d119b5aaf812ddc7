// The oedometer loading's step loop (oedometer_loading.hpp): the world built from the sample,
// the steps and the event jumps, and the rules that stop a run. Its outputs are in
// oedometer_loading_outputs.cpp, its checkpoints in oedometer_loading_state.cpp.
#include "oedometer_loading.hpp"

#include "fracture/output/atomic_file.hpp"

#include "oedometer_box.hpp"
#include "oedometer_frames.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>

namespace fracture::pipeline::detail {

namespace {

output::CsvSeries loading_series() {
  return output::CsvSeries({{"time", "s"},
                            {"stress", "Pa"},
                            {"strain", "1"},
                            {"broken_fraction", "1"},
                            {"platen_displacement", "m"},
                            {"fragments", "1"},
                            {"contacts", "1"},
                            {"iterations", "1"},
                            {"residual", "1"},
                            {"contact_residual", "1"},
                            {"steps_without_selection", "1"},
                            {"capped_steps", "1"},
                            {"kinetic_energy", "J"},
                            {"platen_velocity", "m/s"},
                            {"max_overlap", "m"},
                            {"energy_balance", "J"}});
}

output::CsvSeries fracture_series() {
  return output::CsvSeries({{"time", "s"},
                            {"step", "1"},
                            {"interface", "1"},
                            {"particle_a", "1"},
                            {"particle_b", "1"},
                            {"jumped", "1"},
                            {"broken_fraction", "1"}});
}

// The frame writer of a run: a resumed run lists its frames again (a branch starts its own
// series) once their files have passed check_frame_files. A damaged frame is refused naming the
// file when the run resumes from its saved state (nothing was written yet); a replay writes it
// again from the replayed state at its step (replay_frame).
output::AssemblyFrameWriter frame_writer(const std::optional<Checkpoint>& c,
                                         const RunContext& context) {
  const std::filesystem::path dir = context.out_dir / "vtk";
  if (!c || !context.branch_from.empty()) return output::AssemblyFrameWriter(dir);
  const std::vector<output::FrameDamage> damage =
      output::check_frame_files(dir, c->frame_times.size(), c->frame_files);
  const bool replay = context.replay || c->state_file.empty();
  if (!damage.empty() && !replay) {
    std::string more;
    if (damage.size() > 1) more = " (and " + std::to_string(damage.size() - 1) + " more)";
    throw ConfigError("--resume: " + damage.front().file + " is " + damage.front().what + more +
                      ": a frame listed in checkpoint.json is not the one the run wrote; a "
                      "replay writes the damaged frames again: fracture run --resume " +
                      context.out_dir.string() + " --replay");
  }
  std::set<std::size_t> rewrite;
  for (const output::FrameDamage& d : damage) rewrite.insert(d.frame);
  return output::AssemblyFrameWriter(dir, c->frame_times, c->frame_files, std::move(rewrite));
}

// Steps from `done` to the next multiple of `every` (0: never).
std::int64_t steps_to_boundary(std::int64_t done, std::int64_t every) {
  return every > 0 ? every - done % every : std::numeric_limits<std::int64_t>::max();
}

} // namespace

template <SceneWorld W>
OedometerLoading<W>::OedometerLoading(const OedometerScene& scene, const PreparedSample& sample,
                                      const RunContext& context, const StopSignal& stop,
                                      std::optional<Checkpoint> resume_from)
    : s_(scene), sample_(sample), context_(context), stop_(stop),
      resume_from_(std::move(resume_from)), world_(make_world<W>(scene.options)),
      series_(loading_series()), fractures_(fracture_series()),
      frames_(frame_writer(resume_from_, context)) {
  if (resume_from_) earlier_ = earlier_processes(*resume_from_, !context_.branch_from.empty());
  const auto t_build = Clock::now();
  const solver::WorldOptions& wo = s_.options.world;
  const double e = wo.thickness, width = sample_.box_width, H = sample_.settled_height;
  const double platen_bottom = H + s_.platen_gap;
  const double wall_top = platen_bottom + s_.platen_thickness + 0.5 * H + s_.wall_thickness;
  add_box(world_, width, wall_top, s_.wall_thickness);
  glued_ = add_glued_particles(world_, sample_, {s_.density, s_.material, s_.compliance});
  platen_ = world_.add_body(
      box_body(s_.platen_clearance, platen_bottom, width - s_.platen_clearance,
               platen_bottom + s_.platen_thickness, solver::BodyKind::dynamic, s_.platen_density));
  platen_y0_ = world_.position(platen_).y;
  load_.emplace(s_.loading, e, width, world_.mass(platen_) * -wo.gravity.y);
  initial_intact_ = glued_.intact();
  for (const solver::GluedInterface& g : world_.interfaces()) {
    fracture_noted_.push_back(g.intact ? 0 : 1);
  }
  // Per particle (a non-convex one's pieces summed: they are consecutive).
  std::size_t particles = 0;
  for (std::size_t p = 0; p < sample_.particles.size(); ++p) {
    const double area = particle_area(sample_.particles[p]);
    mass_initial_ += area * e * s_.density;
    double particle = area;
    while (p + 1 < sample_.particles.size() &&
           sample_.particle_of(p + 1) == sample_.particle_of(p)) {
      const double more = particle_area(sample_.particles[++p]);
      mass_initial_ += more * e * s_.density;
      particle += more;
    }
    mean_particle_diameter_ += std::sqrt(4.0 * particle / std::numbers::pi);
    ++particles;
  }
  mean_particle_diameter_ /= static_cast<double>(std::max<std::size_t>(1, particles));
  if (s_.overlap_events) {
    origins_.emplace(kOverlapEventFraction * mean_particle_diameter_, world_.interfaces());
  }
  energy_initial_ = mechanical_energy(); // (a resumed run restores its own)
  build_time_ = seconds_since(t_build);
}

template <SceneWorld W> std::size_t OedometerLoading<W>::broken_count() const {
  std::size_t broken = 0;
  for (const solver::GluedInterface& g : world_.interfaces()) broken += g.intact ? 0 : 1;
  return broken;
}

template <SceneWorld W> double OedometerLoading<W>::broken_fraction() const {
  return static_cast<double>(broken_count()) / static_cast<double>(initial_intact_);
}

template <SceneWorld W> double OedometerLoading<W>::platen_displacement() const {
  return platen_y0_ - world_.position(platen_).y;
}

// The velocity-level Signorini condition does not push overlaps out, so NLGS residuals leave a
// drift that this column and summary.max_overlap_m measure (docs/oedometer.md).
template <SceneWorld W> double OedometerLoading<W>::overlap_now() {
  double worst = 0.0;
  for (const solver::ContactPoint& c : world_.contacts()) worst = std::max(worst, -c.gap);
  overlap_max_ = std::max(overlap_max_, worst);
  return worst;
}

template <SceneWorld W> double OedometerLoading<W>::mechanical_energy() const {
  const solver::Vec2 g = s_.options.world.gravity;
  double potential = 0.0;
  const auto add = [&](std::uint32_t b) {
    const solver::Vec2 x = world_.position(b);
    potential -= world_.mass(b) * (g.x * x.x + g.y * x.y);
  };
  for (std::uint32_t b = glued_.first; b < glued_.first + glued_.count; ++b) add(b);
  add(platen_);
  return world_.kinetic_energy() + potential;
}

template <SceneWorld W> double OedometerLoading<W>::energy_balance() const {
  return mechanical_energy() - energy_initial_ - load_work_;
}

template <SceneWorld W> LoadingOutcome OedometerLoading<W>::run() {
  const double dt = s_.options.world.dt;
  const Cadence every{
      s_.total_steps(), std::max<std::int64_t>(1, interval_steps(s_.output_interval, dt)),
      interval_steps(s_.frame_interval, dt), interval_steps(s_.checkpoint_interval, dt)};
  const std::int64_t replay_until = resume_from_ ? resume_from_->steps : 0;
  if (s_.event_jump) quiet_.emplace(s_.quiet);
  start_loading();
  ProgressLine progress(context_.interactive, s_.loading.duration, "loading");
  const auto t_loop = Clock::now();
  double replay_time = 0.0;
  bool stopped = false;
  std::int64_t n_step = restored_ ? replay_until : 0;
  for (; n_step < every.total; ++n_step) {
    n_step = jump_chain(n_step, every, replay_until);
    if (n_step >= every.total) break;
    const bool replaying = n_step < replay_until;
    if (!replaying && stop_requested(n_step, replay_until)) {
      stopped = true;
      break;
    }
    const StepReport report = step_once(n_step);
    const std::int64_t done = n_step + 1;
    if (report.broken_this_step > 0) note_fractures(done, /*jumped=*/false);
    if (done % every.series == 0 || done == every.total) record();
    if (replaying) {
      if ((every.frame > 0 && done % every.frame == 0) || done == every.total) replay_frame();
      if (done == replay_until) {
        replay_time = seconds_since(t_loop);
        if (world_.state_hash() != resume_from_->state_hash) {
          throw std::runtime_error("--resume: the replayed state at step " + std::to_string(done) +
                                   " differs from the checkpoint's (scene, sample or build "
                                   "changed)");
        }
        check_frames_replayed();
      }
      continue;
    }
    write_step_outputs(done, report.contact, every);
    char extra[64];
    std::snprintf(extra, sizeof extra, "broken_fraction = %.4f", broken_fraction());
    progress.update(world_.time(), done, extra);
  }
  progress.finish();
  const double loop_time = seconds_since(t_loop);
  if (stopped) write_checkpoint_files(n_step);
  return finish(n_step, stopped, loop_time, replay_time);
}

// Resume: from the saved state (the loop goes on at the checkpoint's step), or by replaying the
// steps up to it (--replay, or a checkpoint without a state); a new run writes its first row
// and frame.
template <SceneWorld W> void OedometerLoading<W>::start_loading() {
  const std::filesystem::path& dir = context_.out_dir;
  restored_ = resume_from_ && !resume_from_->state_file.empty() && !context_.replay;
  const std::filesystem::path& state_dir =
      context_.branch_from.empty() ? dir : context_.branch_from;
  if (restored_) {
    restore_state(read_checkpoint_state(state_dir, *resume_from_));
    check_state_build(state_dir);
    // A branch may change what the hash covers (the newton backoff's counters enter it only
    // when the backoff is on), so only a resume compares it; state.bin's checksum and its
    // definition and sample fingerprints have tied it to checkpoint.json and the scene.
    if (context_.branch_from.empty() && world_.state_hash() != resume_from_->state_hash) {
      throw ConfigError("--resume: " + (state_dir / "state.bin").string() +
                        ": the restored state's hash differs from checkpoint.json's (another "
                        "scene or sample); resume by replaying the steps instead: fracture run "
                        "--resume " +
                        dir.string() + " --replay");
    }
  } else {
    record();
    if (resume_from_) replay_frame(); // frame 0, the start of the loading
  }
  std::filesystem::create_directories(dir / "pictures");
  if (!resume_from_) {
    const output::AssemblyFrame first =
        frame_of(world_, sample_, glued_, platen_, s_.material.m, fragments_);
    frames_.write(first);
    write_picture(dir, "start", first, "start of loading");
  }
}

// Event jumps: whole steps of a quiet hold crossed at once, chained across output boundaries
// (whose rows, frames and checkpoints are written as if stepped) until a fracture ends the
// quiet; then stepping resumes. Returns the loop's step after them.
template <SceneWorld W>
std::int64_t OedometerLoading<W>::jump_chain(std::int64_t n_step, const Cadence& every,
                                             std::int64_t replay_until) {
  while (quiet_ready_ && n_step < every.total) {
    const std::int64_t k = jump(n_step, every.total, every.series, every.frame, every.checkpoint);
    if (k == 0) break;
    n_step += k;
    note_fractures(n_step, /*jumped=*/true);
    if (n_step % every.series == 0 || n_step == every.total) record();
    const bool frame_due = (every.frame > 0 && n_step % every.frame == 0) || n_step == every.total;
    if (n_step > replay_until) {
      if (frame_due) write_frame();
      if (every.checkpoint > 0 && n_step % every.checkpoint == 0 && n_step < every.total) {
        write_checkpoint_files(n_step);
      }
    } else if (frame_due) {
      replay_frame();
    }
  }
  return n_step;
}

// The stopping rules before a step: a stop signal, or output.stop_at_step (never inside the
// replay of a resumed run).
template <SceneWorld W>
bool OedometerLoading<W>::stop_requested(std::int64_t n_step, std::int64_t replay_until) const {
  return stop_.requested() || (s_.stop_at_step > replay_until && n_step >= s_.stop_at_step);
}

// One step under the platen load, and what the run keeps of it. The stopping rules during a
// step: a failed step (World/FragmentWorld throw on a non-finite state) or a body thrown out of
// the box stops the run with status 1, the series so far written first (atomically).
template <SceneWorld W>
typename OedometerLoading<W>::StepReport OedometerLoading<W>::step_once(std::int64_t n_step) {
  const double dt = s_.options.world.dt;
  load_->apply(world_, platen_);
  const double platen_y_before = world_.position(platen_).y;
  const double platen_force = load_->force_y(world_.time(), dt);
  const StepReport report = [&] {
    try {
      return world_.step(last_capped_ ? s_.substeps_after_capped : 1);
    } catch (const std::runtime_error&) {
      series_.write(context_.out_dir / "series.csv");
      throw;
    }
  }();
  check_escape(n_step + 1);
  load_work_ += platen_force * (world_.position(platen_).y - platen_y_before);
  overlap_now(); // every step: the deepest overlap is an invariant (summary "invariants")
  if (origins_) {
    origins_->observe(world_.contacts(), world_.interfaces(), world_.time(), n_step + 1,
                      last_capped_, [&](std::uint32_t b) { return world_.angular_velocity(b); });
  }
  last_iterations_ = report.solve.iterations;
  last_residual_ = report.solve.quad;
  last_contacts_ = report.contact_points;
  iterations_sum_ += report.solve.iterations;
  last_contact_residual_ = report.contact.residual;
  contact_residual_sum_ += report.contact.residual;
  contact_residual_max_ = std::max(contact_residual_max_, report.contact.residual);
  if (report.contact.fell_back) ++newton_fallbacks_;
  if (report.contact.newton_skipped) ++newton_skipped_;
  if (report.contact_points > 0 && !report.contact.selected) ++unselected_steps_;
  if (!report.solve.converged) ++capped_steps_;
  last_capped_ = !report.solve.converged;
  if (report.substeps > 1) ++substepped_steps_;
  if (report.redetections > 0) ++redetected_steps_;
  redetections_ += report.redetections;
  if (report.projection.ran) {
    ++projected_steps_;
    if (!report.projection.converged) ++projection_capped_;
    projection_sweeps_max_ =
        std::max<std::int64_t>(projection_sweeps_max_, report.projection.sweeps);
    overlap_unprojected_max_ = std::max(overlap_unprojected_max_, report.projection.deepest_before);
  }
  if constexpr (requires { report.crack_stalls; }) {
    crack_stalls_ += static_cast<std::int64_t>(report.crack_stalls);
  }
  newton_failed_seconds_ += report.contact.failed_attempt_seconds;
  chain_frozen_ = 0.0;
  if (quiet_) {
    // Quiet only with the whole step in the hold (the load constant) and nothing broken.
    const bool held = world_.time() - dt >= s_.loading.ramp_end_time();
    quiet_ready_ = quiet_->observe(world_.time(), max_speed(), world_.interfaces(), held) &&
                   report.broken_this_step == 0;
  }
  first_fracture_.observe(world_, report);
  return report;
}

// After a step past the replay: its frame, exported contact problem and checkpoint when due.
template <SceneWorld W>
void OedometerLoading<W>::write_step_outputs(std::int64_t done,
                                             const solver::ContactSolveReport& contact,
                                             const Cadence& every) {
  if ((every.frame > 0 && done % every.frame == 0) || done == every.total) write_frame();
  if (s_.contact_problems_every > 0 && done % s_.contact_problems_every == 0 &&
      contact_problems_written_ < s_.contact_problems_max) {
    export_contact_problem(done, contact);
  }
  if (every.checkpoint > 0 && done % every.checkpoint == 0 && done < every.total) {
    write_checkpoint_files(done);
  }
}

// The end of the loading (or a stop): the final files and summary.json's part.
template <SceneWorld W>
LoadingOutcome OedometerLoading<W>::finish(std::int64_t steps, bool stopped, double loop_time,
                                           double replay_time) {
  const std::filesystem::path& dir = context_.out_dir;
  const auto t_out = Clock::now();
  series_.write(dir / "series.csv");
  fractures_.write(dir / "fractures.csv");
  if (origins_) origins_->events().write(dir / "overlap_events.csv");
  write_fragments();
  const output::AssemblyFrame last =
      frame_of(world_, sample_, glued_, platen_, s_.material.m, fragments_);
  write_picture(dir, "end", last, stopped ? "stopped" : "end of loading");
  check_inside();
  warn_of_overlap();
  LoadingOutcome out;
  out.stopped = stopped;
  out.earlier = earlier_;
  out.summary = summary(steps, stopped, loop_time, replay_time, seconds_since(t_out));
  return out;
}

// A particle whose centre has left the box (walls, floor, the platen's lower face: it has gone
// through a wall by more than half its size), a platen more than one box width away, or a
// non-finite velocity means the step went wrong (measured: a newton run threw a particle 1 km
// away and went on to exit 0). Stop there with an error exit, naming the body, with the series
// so far written: "no particle outside the box" is an invariant, not a warning.
template <SceneWorld W> void OedometerLoading<W>::check_escape(std::int64_t step) {
  const double width = sample_.box_width;
  const double platen_bottom = world_.position(platen_).y - 0.5 * s_.platen_thickness;
  const BoxBounds inner{0.0, width, 0.0, platen_bottom};
  const BoxBounds outer{0.0, width, 0.0, platen_y0_ + 0.5 * s_.platen_thickness};
  std::optional<Escape> e = escaped_body(world_, glued_.first, glued_.count, inner, 0.0);
  std::string what;
  BoxBounds box = inner;
  double margin = 0.0;
  if (e) {
    what = "particle " + std::to_string(e->body - glued_.first) + " (body " +
           std::to_string(e->body) + ")";
  } else if ((e = escaped_body(world_, platen_, 1, outer, width))) {
    what = "the platen (body " + std::to_string(platen_) + ")";
    box = outer;
    margin = width;
  } else {
    return;
  }
  series_.write(context_.out_dir / "series.csv");
  fractures_.write(context_.out_dir / "fractures.csv");
  if (origins_) origins_->events().write(context_.out_dir / "overlap_events.csv");
  throw std::runtime_error(escape_message(*e, what, step, world_.time(), box, margin) +
                           "; the series and fractures so far are in " + context_.out_dir.string());
}

template <SceneWorld W> double OedometerLoading<W>::max_speed() const {
  double v = length(world_.velocity(platen_));
  for (std::uint32_t b = glued_.first; b < glued_.first + glued_.count; ++b) {
    v = std::max(v, length(world_.velocity(b)));
  }
  return v;
}

template <SceneWorld W>
std::int64_t OedometerLoading<W>::jump(std::int64_t done, std::int64_t total,
                                       std::int64_t series_every, std::int64_t frame_every,
                                       std::int64_t checkpoint_every) {
  const double dt = s_.options.world.dt;
  std::int64_t k =
      std::min({total - done, steps_to_boundary(done, series_every),
                steps_to_boundary(done, frame_every), steps_to_boundary(done, checkpoint_every)});
  const double wait = world_.next_fracture_in();
  if (std::isfinite(wait)) {
    // The jump ends on the step grid at or after the next fracture; the fracture itself is
    // placed at its own instant inside the jump (broken_at_time).
    k = std::min<std::int64_t>(
        k, std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(wait / dt))));
  }
  if (k < 2) {
    quiet_ready_ = false; // a single step is stepped
    return 0;
  }
  // The guard of the quiet test at the jump instant itself: never freeze a body faster than
  // quiet_speed (the detector saw the last step; chained jumps keep the velocities).
  const double speed = max_speed();
  if (!(speed < s_.quiet.speed)) {
    quiet_ready_ = false;
    quiet_->reset();
    return 0;
  }
  // And the slip bound: the chain of jumps since the last step freezes the fastest body by at
  // most quiet_max_slip, however loose quiet_speed is (a moving sample is then stepped).
  if (speed > 0.0) {
    const double room = std::max(0.0, s_.quiet.max_slip - chain_frozen_) / (speed * dt);
    if (room < static_cast<double>(k)) k = static_cast<std::int64_t>(std::floor(room));
  }
  if (k < 2) {
    quiet_ready_ = false;
    return 0;
  }
  max_speed_at_jump_ = std::max(max_speed_at_jump_, speed);
  frozen_displacement_ += speed * static_cast<double>(k) * dt;
  chain_frozen_ += speed * static_cast<double>(k) * dt;
  const double platen_y_before = world_.position(platen_).y;
  const double platen_force = load_->force_y(world_.time(), dt); // the hold's: constant
  const std::size_t broken = world_.advance_at_rest(static_cast<double>(k) * dt);
  load_work_ += platen_force * (world_.position(platen_).y - platen_y_before);
  ++jumps_;
  steps_jumped_ += k;
  if (broken > 0) {
    first_fracture_.observe_jump(world_);
    quiet_->reset(); // the sample may move now: step until it is quiet again
    quiet_ready_ = false;
  }
  return k;
}

template class OedometerLoading<solver::World>;
template class OedometerLoading<solver::FragmentWorld>;

} // namespace fracture::pipeline::detail
