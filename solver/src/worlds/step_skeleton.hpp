// The one Moreau–Jean step that both worlds run: the stages of step_profile.hpp in their order,
// each timed into the step's Profile. What the worlds share is written here once: the contact
// problem of stages 2–6 and 11 (ContactProblem, the contact solver), the damage update of
// stage 9, the clock. What differs is asked of the world's hooks (World::StepHooks in
// particle_world.cpp, FragmentWorld::StepHooks in fragment_world.cpp), each a stage or a part
// of one:
//   topology()                    stage 0: group particles into the bodies of the contact problem
//   free_velocity()               stage 1: v_free and the predicted configuration q_m
//   particles()                   the particles as stages 2-4 see them (ParticleState)
//   displacement(d)               stage 2: each particle's motion over the step, m
//   interface_rows()              stage 4: the intact interfaces that enter as bilateral rows,
//   rigid_beta()                  and the fraction of a rigid one's jump that a step closes
//   integrate()                   stage 7: q+ from v- and v+
//   displace(dq)                  stage 7, with an overlap projection: q+ += dq per body
//   interface_forces(report)      stage 8: each intact interface's force over the step
//   after_damage(broken, report)  stage 9, what the fractures change; true: restart the step
//   restart(report)               stage 10 of a restarted step (FragmentWorld's `resolve`)
//   split()                       stage 10: fragments whose interfaces broke fall apart
//   finish(report)                the world's own lines of the step report
// Internal to solver/src/worlds.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fracture/solver/contact/contact_problem.hpp"
#include "fracture/solver/law/interface.hpp"
#include "fracture/solver/worlds/step_core.hpp"
#include "fracture/solver/worlds/step_profile.hpp"
#include "fracture/solver/worlds/world_options.hpp"
#include "step_common.hpp"

namespace fracture::solver::detail {

// Stage 7's overlap projection (WorldOptions::overlap_projection): contacts still deeper than
// the slop at q+ are pushed apart by moving the bodies, v+ untouched (overlap_projection.hpp).
template <class Hooks>
void project_step_overlaps(Hooks& world, StepCore& core, const WorldOptions& o,
                           OverlapProjectionReport& report) {
  const OverlapProjectionSettings settings{
      .fraction = o.overlap_projection, .slop = o.overlap_slop, .dt = o.dt, .theta = o.theta};
  report = project_overlaps(core.problem.rows(), core.problem.sites(), core.velocity, core.inv_mass,
                            settings, core.projection);
  if (report.ran) world.displace(core.projection.moved);
}

// After a solve (WorldOptions::redetections): has a particle's solved motion h v+ (`solved`,
// just filled by the world's displacement hook) left the motions its box was swept by, stage
// 2's `first` and a previous redetection's `second`, by more than a tenth of the anticipation
// distance? Such a particle's `second` becomes its solved motion; the others keep theirs.
// Returns whether any did. Below that tenth a pair missed by stage 3 closes by at most a fifth
// of the distance beyond its reach (each of its two particles a tenth).
inline bool outran_reach(std::span<const Vec2> first, std::span<const Vec2> solved,
                         std::vector<Vec2>& second, double anticipation_distance) {
  const double tolerance = 0.1 * anticipation_distance;
  bool any = false;
  for (std::size_t b = 0; b < solved.size(); ++b) {
    if (length(solved[b] - first[b]) > tolerance && length(solved[b] - second[b]) > tolerance) {
      second[b] = solved[b];
      any = true;
    }
  }
  return any;
}

// Stages 2-6 of a step: detection, rows, warm start and solve, run once, or
// (WorldOptions::redetections) again from v_free with the solved motion of the particles that
// outran their reach as a second reach.
template <class Hooks, class Report>
void detect_and_solve(Hooks& world, StepCore& core, const WorldOptions& o,
                      const ContactSettings& contact, Report& report, StageClock& clock) {
  Profile& prof = report.profile;
  const ParticleState particles = world.particles();
  world.displacement(core.displacement);
  std::span<const Vec2> second; // empty: stage 2's motion alone
  if (o.redetections > 0) {
    core.free_velocity = core.velocity;
    core.solved_motion = core.displacement;
  }
  for (int detection = 0;; ++detection) {
    // Stage 2 — broad phase over particles on q_m, boxes swept by their motion over the step.
    core.problem.update_broad_phase(core.broad_phase, particles, core.displacement,
                                    o.anticipation_distance, second);
    clock.lap(prof, Stage::broad_phase);

    // Stage 3 — narrow phase: manifolds of the candidate pairs of particles in different bodies,
    // not both immobile, not joined by an intact interface (those are rows of stage 4).
    core.problem.find_contacts(core.broad_phase, particles, core.interfaces, core.interface_by_pair,
                               contact, core.displacement, second);
    clock.lap(prof, Stage::narrow_phase);
    // A redetection that found the points of the solve before it keeps that solve (the
    // same rows, the same answer): its rows and velocities are still there.
    if (detection > 0 && core.problem.same_points(core.redetect_keys)) {
      core.velocity = core.solved_velocity;
      break;
    }

    // Stage 4 — prepare: bilateral rows of the world's intact interfaces, then contact points
    // (arms from the bodies' predicted centroids, W, bias).
    const std::span<const std::uint32_t> interface_rows = world.interface_rows();
    core.problem.build_rows(particles, interface_rows, core.interfaces, core.interface_by_pair,
                            world.rigid_beta(), contact, core.inv_mass);
    clock.lap(prof, Stage::prepare);

    // Stage 5 — warm start from the previous step's impulses.
    core.problem.warm_start(o.warm_start, core.velocity, core.inv_mass);
    clock.lap(prof, Stage::warm_start);

    // Stage 6 — iterate: the contact solver (NLGS, or Newton) on the Signorini–Coulomb and
    // bilateral rows.
    report.solve = solve_contact_problem(core.problem.rows(), core.velocity, core.inv_mass, o,
                                         core.newton_backoff, core.selection_start,
                                         core.newton_pattern, report.contact);
    prof.row_visits += report.solve.row_visits;
    if (detection > 0) ++report.redetections;
    clock.lap(prof, Stage::iterate);

    // Stage 6b — redetection: a particle set in motion within the step past its reach sends
    // stages 2-6 round again from v_free, so that what it now moves towards is in the problem.
    if (detection >= o.redetections) break;
    world.displacement(core.redetect_scratch);
    if (!outran_reach(core.displacement, core.redetect_scratch, core.solved_motion,
                      o.anticipation_distance)) {
      break;
    }
    core.problem.point_keys(core.redetect_keys);
    core.solved_velocity = core.velocity;
    core.velocity = core.free_velocity;
    second = core.solved_motion;
    clock.lap(prof, Stage::iterate);
  }
}

// One step of a world whose shared part is `core`, with its options `o`, into `report`
// (StepReport or FragmentStepReport: step, solve, contact, contact_points, interface_rows,
// broken_this_step, profile).
template <class Hooks, class Report>
void run_step(Hooks& world, StepCore& core, const WorldOptions& o, Report& report) {
  report.step = core.step;
  Profile& prof = report.profile;
  const Clock::time_point begin = Clock::now();
  StageClock clock;
  const ContactSettings contact = contact_settings(o);

  // Stage 0 — topology: the bodies of the contact problem.
  world.topology();
  clock.lap(prof, Stage::topology);

  // Stages 1-9 run once, or (a restarted step) again from the step's start.
  for (;;) {
    // Stage 1 — free velocity v_free = v- + h M^-1 F and the predicted configuration
    // q_m = q- + h (1 - theta) v- on which contacts are detected.
    world.free_velocity();
    clock.lap(prof, Stage::free_velocity);

    // Stages 2-6 — the contact problem of the step, and its solve.
    detect_and_solve(world, core, o, contact, report, clock);

    // Stage 7 — integrate q+ = q- + h ((1 - theta) v- + theta v+); stop on a non-finite state.
    world.integrate();
    if (o.overlap_projection > 0.0) project_step_overlaps(world, core, o, report.projection);
    clock.lap(prof, Stage::integrate);

    // Stage 8 — interface forces over the step.
    world.interface_forces(report);
    clock.lap(prof, Stage::interface_forces);

    // Stage 9 — update damage with this step's interface forces; fractures at the step's end.
    const std::size_t broken = update_interface_damage(core.interfaces, o.dt, o.damage_update,
                                                       core.step, core.time, core.broken);
    report.broken_this_step += broken;
    const bool restart = world.after_damage(broken, report);
    clock.lap(prof, Stage::update_damage);
    if (!restart) break;

    // Stage 10 (a restarted step) — back to the step's start without the interfaces that broke.
    world.restart(report);
    clock.lap(prof, Stage::split);
  }

  // Stage 10 — split what the fractures divided.
  world.split();
  clock.lap(prof, Stage::split);

  // Stage 11 — store contact impulses for the next warm start.
  core.problem.store_impulses();
  clock.lap(prof, Stage::store_impulses);

  core.solve_dt = o.dt;
  report.contact_points = core.problem.contact_rows();
  report.interface_rows = core.problem.interface_rows();
  world.finish(report);
  prof.total = std::chrono::duration<double>(Clock::now() - begin).count();
  core.total_profile += prof;
  core.time += o.dt;
  ++core.step;
}

// A substep's report into the step's: counts and costs add up, the worst residuals are kept,
// and what describes the state at the end (contacts, fragments) is the last substep's. The
// solve report is the last capped substep's (the last one's if none capped), with the sweeps
// and row updates of all.
template <class Report> void merge_substep(Report& total, const Report& r, int index) {
  if (index == 0) {
    total = r;
    return;
  }
  const int iterations = total.solve.iterations + r.solve.iterations;
  const std::uint64_t row_visits = total.solve.row_visits + r.solve.row_visits;
  if (!r.solve.converged || total.solve.converged) total.solve = r.solve;
  total.solve.iterations = iterations;
  total.solve.row_visits = row_visits;
  ContactSolveReport contact = r.contact;
  contact.residual = std::max(contact.residual, total.contact.residual);
  contact.fell_back = contact.fell_back || total.contact.fell_back;
  contact.newton_skipped = contact.newton_skipped || total.contact.newton_skipped;
  contact.selected = contact.selected && total.contact.selected;
  contact.failed_attempt_seconds += total.contact.failed_attempt_seconds;
  contact.newton_iterations += total.contact.newton_iterations;
  contact.factorizations += total.contact.factorizations;
  total.contact = contact;
  total.contact_points = r.contact_points;
  total.interface_rows = r.interface_rows;
  total.broken_this_step += r.broken_this_step;
  total.redetections += r.redetections;
  const double deepest = std::max(total.projection.deepest_before, r.projection.deepest_before);
  const bool ran = total.projection.ran || r.projection.ran;
  const bool projected = total.projection.converged && r.projection.converged;
  total.projection = r.projection;
  total.projection.deepest_before = deepest;
  total.projection.ran = ran;
  total.projection.converged = projected;
  total.profile += r.profile;
  if constexpr (requires { r.crack_stalls; }) {
    total.fragments = r.fragments;
    total.passes += r.passes;
    total.force_residual = std::max(total.force_residual, r.force_residual);
    total.force_imbalance = std::max(total.force_imbalance, r.force_imbalance);
    total.crack_stalls += r.crack_stalls;
  }
}

// One step of h = `dt` done as `substeps` steps of h / substeps by `one_step` (which reads
// `dt`, the world's option, set to h / substeps meanwhile): the same code as a step of that
// length, so a substep is exactly a step of a world whose dt is h / substeps. The clock ends
// where one step of h would put it (t + h, the step count + 1), so outputs keep their cadence.
template <class Report, class OneStep>
Report run_substeps(StepCore& core, double& dt, int substeps, OneStep&& one_step) {
  const double h = dt;
  const double t0 = core.time;
  const std::int64_t n0 = core.step;
  Report total;
  dt = h / substeps;
  try {
    for (int i = 0; i < substeps; ++i) {
      core.step = n0;
      merge_substep(total, one_step(), i);
    }
  } catch (...) {
    dt = h;
    throw;
  }
  dt = h;
  core.step = n0 + 1;
  core.time = t0 + h;
  total.step = n0;
  total.substeps = substeps;
  return total;
}

} // namespace fracture::solver::detail
