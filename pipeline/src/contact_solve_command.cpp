// `fracture contact-solve FILE --solver nlgs|newton [options] [--json]`: solves one exported
// contact problem (FCLib file with /fracture_rows, pipeline/contact_problem_file.hpp) again with
// the project's own solvers and reports the natural-map residual (solver/contact_residual.hpp,
// relative) against wall time (steady_clock, solver calls only; residual evaluations are not
// timed). Start: the step's own warm start (default) or cold (zero impulses, v = v_free).
//
// NLGS (solve_nlgs) runs in chunks of sweeps, the residual measured after each chunk (sweep
// counts 2, 4, 6, 10, 16, 24, 40, ... up to --max-iterations, even so that the symmetric order
// stays in phase), and stops at the first checkpoint whose residual is <= --tolerance: the
// points are (time, residual) pairs along one run. Its own Quad criterion is switched off.
// Newton (solve_newton_contact, NLGS fallback on) is timed as one call; its residual after each
// iteration is reported as `history` (record_history; not timed per iteration).
// `row_visits` (NLGS) counts the row updates, without the open rows that --skip-open-rows skips.
// `converged` is true only when the named solver met --tolerance by the residual reported (a
// finite one): not when Newton fell back to NLGS (`fell_back`), whatever Newton's own report
// (`newton_reported_converged`).
// --freeze-joints drops the interface rows after setting their impulses to the stored
// solution: the problem left is exactly the file's /fclib_local one (W, q, mu), the one other
// codes (Siconos) solve.
#include "fracture/pipeline/commands.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "fracture/output/fclib_file.hpp"
#include "fracture/pipeline/contact_problem_file.hpp"
#include "fracture/pipeline/terminal_text.hpp"
#include "fracture/solver/contact/contact_residual.hpp"
#include "fracture/solver/contact/newton_contact.hpp"

namespace fracture::pipeline {
namespace {

struct ContactSolveOptions {
  std::string file;
  std::string solver = "nlgs";
  double tolerance = 1e-8;
  int max_iterations = 0; // 0: 10000 sweeps (nlgs), 60 iterations (newton)
  double relaxation = 1.0;
  std::string order = "fixed";
  int partitions = solver::NlgsOptions{}.partitions; // partitioned order only
  int threads = solver::NlgsOptions{}.threads;       // partitioned order only
  std::string acceleration = "none";
  bool skip_open_rows = false;
  std::string start = "warm";
  int presweeps = 0;
  double initial_compliance = solver::NewtonContactOptions{}.initial_compliance;
  double compliance = solver::NewtonContactOptions{}.compliance;
  int diverge_iterations = solver::NewtonContactOptions{}.diverge_iterations;
  int selection_iterations = solver::NewtonContactOptions{}.selection_iterations;
  double selection_threshold = solver::NewtonContactOptions{}.selection_threshold;
  double selection_threshold_factor = solver::NewtonContactOptions{}.selection_threshold_factor;
  bool freeze_joints = false;
  bool json = false;
};

using Clock = std::chrono::steady_clock;
double seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

solver::RowOrder order_of(const std::string& name) {
  if (name == "fixed") return solver::RowOrder::fixed;
  if (name == "symmetric") return solver::RowOrder::symmetric;
  if (name == "shuffled") return solver::RowOrder::shuffled;
  if (name == "partitioned") return solver::RowOrder::partitioned;
  throw std::invalid_argument("--order: '" + name +
                              "' is not fixed, symmetric, shuffled or partitioned");
}

// The problem to solve, from the file, as the options say.
RowProblem load(const ContactSolveOptions& o) {
  const output::FclibLocal f = output::read_fclib_local(o.file);
  RowProblem p = row_problem(f, o.file);
  if (o.freeze_joints && p.interface_rows > 0) {
    // Joints at the stored answer, contacts at their start; then the joints leave the rows.
    std::vector<solver::ConstraintRow> undo(p.rows.begin(), p.rows.begin() + p.interface_rows);
    for (solver::ConstraintRow& r : undo) {
      r.impulse_n = -r.impulse_n;
      r.impulse_t = -r.impulse_t;
    }
    solver::apply_impulses(undo, p.v, p.inv);
    for (std::size_t k = 0; k < p.interface_rows; ++k) {
      p.rows[k].impulse_n = p.solution[k].x;
      p.rows[k].impulse_t = p.solution[k].y;
    }
    solver::apply_impulses(std::span(p.rows).first(p.interface_rows), p.v, p.inv);
    p.rows.erase(p.rows.begin(), p.rows.begin() + static_cast<std::ptrdiff_t>(p.interface_rows));
    p.solution.erase(p.solution.begin(),
                     p.solution.begin() + static_cast<std::ptrdiff_t>(p.interface_rows));
    p.interface_rows = 0;
  }
  if (o.start == "cold") {
    std::vector<solver::ConstraintRow> undo = p.rows;
    for (solver::ConstraintRow& r : undo) {
      r.impulse_n = -r.impulse_n;
      r.impulse_t = -r.impulse_t;
    }
    solver::apply_impulses(undo, p.v, p.inv);
    for (solver::ConstraintRow& r : p.rows) r.impulse_n = r.impulse_t = 0.0;
  } else if (o.start != "warm") {
    throw std::invalid_argument("--start: '" + o.start + "' is not warm or cold");
  }
  return p;
}

solver::Acceleration acceleration_of(const std::string& name) {
  try {
    return solver::parse_acceleration(name);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("--acceleration: " + std::string(e.what()));
  }
}

// What the answer leaves undone, in the units that matter to the run: the fastest approach of
// a contact (formal normal velocity U_n = u_n + bias below 0: the contact closes, and in a step
// of h it interpenetrates by about h theta that speed), how many contacts approach, and the
// rows whose natural-map residual is largest (is the residual a few rows', or everyone's?), and
// the contacts by where their impulse lies: open (r_n = 0), on the Coulomb cone's edge
// (|r_t| = mu r_n to 1e-12: sliding) or inside it (sticking).
nlohmann::json answer_summary(const RowProblem& p) {
  const solver::ContactResidual total = solver::contact_residual(p.rows, p.v);
  double fastest = 0.0;
  std::size_t approaching = 0;
  struct Row {
    std::size_t index;
    double e;
  };
  std::vector<Row> worst;
  double sum_e2 = 0.0;
  std::size_t open = 0, on_edge = 0, inside = 0; // contacts by where their impulse lies
  for (std::size_t k = 0; k < p.rows.size(); ++k) {
    const solver::ConstraintRow& row = p.rows[k];
    const solver::Vec2 u = solver::local_velocity(row, p.v);
    const solver::Vec2 e = solver::natural_map_residual(row, u);
    const double e2 = e.x * e.x + e.y * e.y;
    sum_e2 += e2;
    worst.push_back({k, std::sqrt(e2)});
    if (row.kind != solver::RowKind::contact) continue;
    if (row.impulse_n <= 0.0) {
      ++open;
    } else if (std::abs(row.impulse_t) >= (1.0 - 1e-12) * row.friction * row.impulse_n) {
      ++on_edge;
    } else {
      ++inside;
    }
    const double un = u.x + row.bias_n;
    if (un < 0.0) {
      ++approaching;
      fastest = std::max(fastest, -un);
    }
  }
  const std::size_t top = std::min<std::size_t>(5, worst.size());
  std::partial_sort(worst.begin(), worst.begin() + static_cast<std::ptrdiff_t>(top), worst.end(),
                    [](const Row& a, const Row& b) { return a.e > b.e; });
  nlohmann::json rows = nlohmann::json::array();
  double top_e2 = 0.0;
  for (std::size_t i = 0; i < top; ++i) {
    const solver::ConstraintRow& row = p.rows[worst[i].index];
    const solver::Vec2 u = solver::local_velocity(row, p.v);
    top_e2 += worst[i].e * worst[i].e;
    rows.push_back({{"row", worst[i].index},
                    {"kind", row.kind == solver::RowKind::contact ? "contact" : "interface"},
                    {"bodies", {row.body_a, row.body_b}},
                    {"residual", total.scale > 0.0 ? worst[i].e / total.scale : 0.0},
                    {"U_n_m_s", u.x + row.bias_n},
                    {"U_t_m_s", u.y + row.bias_t},
                    {"r_n_N_s", row.impulse_n},
                    {"r_t_N_s", row.impulse_t},
                    {"friction", row.friction}});
  }
  return {{"fastest_approach_m_s", fastest},
          {"approaching_contacts", approaching},
          {"contacts_open", open},
          {"contacts_on_cone_edge", on_edge},
          {"contacts_inside_cone", inside},
          {"worst_rows", rows},
          {"worst_rows_share", sum_e2 > 0.0 ? top_e2 / sum_e2 : 0.0}};
}

nlohmann::json run_nlgs(RowProblem& p, const ContactSolveOptions& o) {
  solver::NlgsOptions nlgs;
  nlgs.relaxation = o.relaxation;
  nlgs.order = order_of(o.order);
  nlgs.partitions = o.partitions;
  nlgs.threads = o.threads;
  nlgs.skip_open_rows = o.skip_open_rows;
  nlgs.acceleration = acceleration_of(o.acceleration);
  // NNCG carries a search direction from sweep to sweep, which a new call would restart: its
  // points are separate runs from the start, each timed from the start.
  const bool restart_each_mark = nlgs.acceleration == solver::Acceleration::nncg;
  const RowProblem start = p;
  nlgs.tolerance = std::numeric_limits<double>::min(); // only the natural map decides
  const int cap = o.max_iterations > 0 ? o.max_iterations : 10000;
  nlohmann::json points = nlohmann::json::array();
  double time = 0.0;
  int done = 0, chunk = 0;
  std::uint64_t row_visits = 0; // row updates, without the skipped open rows
  double residual = solver::contact_residual(p.rows, p.v).relative;
  points.push_back({{"iterations", 0}, {"time_s", 0.0}, {"residual", residual}});
  std::vector<int> marks;
  for (double m = 2.0; static_cast<int>(m) < cap; m *= 1.6) {
    const int even = 2 * static_cast<int>(std::ceil(m / 2.0));
    if (marks.empty() || even > marks.back()) marks.push_back(even);
  }
  marks.push_back(cap);
  for (const int mark : marks) {
    if (residual <= o.tolerance || mark <= done) continue;
    if (restart_each_mark) {
      p = start;
      done = 0;
      time = 0.0;
      row_visits = 0;
    }
    nlgs.max_iterations = mark - done;
    nlgs.check_every = nlgs.max_iterations; // one (cheap) Quad check per chunk
    nlgs.shuffle_seed = 1 + static_cast<std::uint64_t>(chunk++);
    solver::validate(nlgs);
    const auto t0 = Clock::now();
    row_visits += solver::solve_nlgs(p.rows, p.v, p.inv, nlgs).row_visits;
    time += seconds(Clock::now() - t0);
    done = mark;
    residual = solver::contact_residual(p.rows, p.v).relative;
    points.push_back({{"iterations", done}, {"time_s", time}, {"residual", residual}});
  }
  return {
      {"points", points},         {"residual", residual},
      {"time_s", time},           {"iterations", done},
      {"row_visits", row_visits}, {"converged", std::isfinite(residual) && residual <= o.tolerance},
      {"fell_back", false}};
}

nlohmann::json run_newton(RowProblem& p, const ContactSolveOptions& o) {
  solver::NewtonContactOptions newton;
  newton.tolerance = o.tolerance;
  if (o.max_iterations > 0) newton.max_iterations = o.max_iterations;
  newton.nlgs_presweeps = o.presweeps;
  newton.initial_compliance = o.initial_compliance;
  newton.compliance = o.compliance;
  newton.diverge_iterations = o.diverge_iterations;
  newton.selection_iterations = o.selection_iterations;
  newton.selection_threshold = o.selection_threshold;
  newton.selection_threshold_factor = o.selection_threshold_factor;
  newton.fallback.relaxation = o.relaxation;
  newton.fallback.order = order_of(o.order);
  newton.fallback.partitions = o.partitions;
  newton.fallback.threads = o.threads;
  newton.record_history = true;
  solver::validate(newton);
  const double start = solver::contact_residual(p.rows, p.v).relative;
  const auto t0 = Clock::now();
  const solver::NewtonContactReport rep = solver::solve_newton_contact(p.rows, p.v, p.inv, newton);
  const double time = seconds(Clock::now() - t0);
  const double residual = solver::contact_residual(p.rows, p.v).relative;
  nlohmann::json points = nlohmann::json::array();
  points.push_back({{"iterations", 0}, {"time_s", 0.0}, {"residual", start}});
  points.push_back({{"iterations", rep.iterations}, {"time_s", time}, {"residual", residual}});
  // Converged only when Newton itself met the tolerance, by the residual reported here: not
  // when it fell back to NLGS, and not with a non-finite residual.
  const bool converged =
      rep.converged && !rep.fell_back && std::isfinite(residual) && residual <= o.tolerance;
  return {{"points", points},
          {"residual", residual},
          {"time_s", time},
          {"iterations", rep.iterations},
          {"converged", converged},
          {"newton_reported_converged", rep.converged},
          {"fell_back", rep.fell_back},
          {"failure", rep.failure},
          {"selected", rep.selected},
          {"selection_failure", rep.selection_failure},
          {"selection_iterations", rep.selection_iterations},
          {"factorizations", rep.factorizations},
          {"fallback_sweeps", rep.nlgs.iterations},
          {"history", rep.residual_history}};
}

void run_contact_solve(const ContactSolveOptions& o) {
  if (o.solver != "nlgs" && o.solver != "newton") {
    throw std::invalid_argument("--solver: '" + o.solver + "' is not nlgs or newton");
  }
  if (!(o.tolerance > 0.0)) throw std::invalid_argument("--tolerance must be > 0");
  if (o.max_iterations < 0) throw std::invalid_argument("--max-iterations must be >= 0");
  if (!(o.relaxation > 0.0 && o.relaxation < 2.0))
    throw std::invalid_argument("--relaxation must be in (0, 2)");
  order_of(o.order);
  acceleration_of(o.acceleration);
  if (o.partitions < 1 || o.partitions > 256) {
    throw std::invalid_argument("--partitions must be in [1, 256], got " +
                                std::to_string(o.partitions));
  }
  if (o.threads < 1 || o.threads > 256) {
    throw std::invalid_argument("--threads must be in [1, 256], got " + std::to_string(o.threads));
  }
  RowProblem p = load(o);
  // The exporting solver's answer, judged by the same residual.
  const RowProblem exported = at_solution(p);
  nlohmann::json j;
  j["file"] = o.file;
  j["solver"] = o.solver;
  j["options"] = {{"tolerance", o.tolerance},
                  {"max_iterations", o.max_iterations},
                  {"relaxation", o.relaxation},
                  {"order", o.order},
                  {"partitions", o.partitions},
                  {"threads", o.threads},
                  {"acceleration", o.acceleration},
                  {"skip_open_rows", o.skip_open_rows},
                  {"start", o.start},
                  {"presweeps", o.presweeps},
                  {"initial_compliance", o.initial_compliance},
                  {"compliance", o.compliance},
                  {"diverge_iterations", o.diverge_iterations},
                  {"selection_iterations", o.selection_iterations},
                  {"selection_threshold", o.selection_threshold},
                  {"selection_threshold_factor", o.selection_threshold_factor},
                  {"freeze_joints", o.freeze_joints}};
  std::size_t bodies = 0;
  for (const solver::InverseMass& m : p.inv) bodies += m.mass != 0.0 || m.inertia != 0.0 ? 1 : 0;
  j["rows"] = p.rows.size();
  j["joint_rows"] = p.interface_rows;
  j["contacts"] = p.rows.size() - p.interface_rows;
  j["mobile_bodies"] = bodies;
  j["exported_residual"] = solver::contact_residual(exported.rows, exported.v).relative;
  j["start_residual"] = solver::contact_residual(p.rows, p.v).relative;
  j.update(o.solver == "nlgs" ? run_nlgs(p, o) : run_newton(p, o));
  j["answer"] = answer_summary(p);
  if (o.json) {
    std::cout << j.dump() << '\n';
  } else {
    std::cout << terminal_safe(o.file) << ": " << o.solver << ", " << j["rows"]
              << " rows, residual " << j["residual"] << " after " << j["iterations"]
              << " iterations in " << j["time_s"] << " s"
              << (j["fell_back"].get<bool>() ? " (fell back to NLGS)" : "")
              << (j["converged"].get<bool>() ? "" : " (not converged)") << '\n';
  }
}

} // namespace

void add_contact_solve_command(CLI::App& app) {
  auto options = std::make_shared<ContactSolveOptions>();
  CLI::App* cmd = app.add_subcommand("contact-solve",
                                     "Solve an exported contact problem (FCLib file) again, timed");
  cmd->add_option("file", options->file, "FCLib file with /fracture_rows (contact_problems/)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--solver", options->solver, "nlgs or newton")->capture_default_str();
  cmd->add_option("--tolerance", options->tolerance, "Target of the relative natural-map residual")
      ->capture_default_str();
  cmd->add_option("--max-iterations", options->max_iterations,
                  "Sweep cap (nlgs, default 10000) or iteration cap (newton, default 60)");
  cmd->add_option("--relaxation", options->relaxation, "NLGS relaxation (also the fallback's)")
      ->capture_default_str();
  cmd->add_option("--order", options->order,
                  "NLGS row order: fixed, symmetric, shuffled, partitioned")
      ->capture_default_str();
  cmd->add_option("--partitions", options->partitions,
                  "NLGS, partitioned order: body ranges swept side by side")
      ->capture_default_str();
  cmd->add_option("--threads", options->threads,
                  "NLGS, partitioned order: OpenMP threads (the same bits for any count)")
      ->capture_default_str();
  cmd->add_option("--acceleration", options->acceleration, "NLGS acceleration: none or nncg")
      ->capture_default_str();
  cmd->add_flag("--skip-open-rows", options->skip_open_rows,
                "NLGS: skip rows without impulse on the sweeps that do not check convergence");
  cmd->add_option("--start", options->start, "warm (the step's warm start) or cold (zero)")
      ->capture_default_str();
  cmd->add_option("--presweeps", options->presweeps, "Newton: NLGS sweeps before Newton")
      ->capture_default_str();
  cmd->add_option("--initial-compliance", options->initial_compliance,
                  "Newton: eps of the first iteration [1]")
      ->capture_default_str();
  cmd->add_option("--compliance", options->compliance, "Newton: final eps [1]")
      ->capture_default_str();
  cmd->add_option("--diverge-iterations", options->diverge_iterations,
                  "Newton: give up above the start's residual after this many iterations (0: off)")
      ->capture_default_str();
  cmd->add_option("--selection-iterations", options->selection_iterations,
                  "Newton: cap on the least-energy selection's dual Newton iterations")
      ->capture_default_str();
  cmd->add_option("--selection-threshold", options->selection_threshold,
                  "Newton: threshold that classifies rows open / sticking / sliding at the solved "
                  "velocities, relative to the impulse scale [1]")
      ->capture_default_str();
  cmd->add_option("--selection-threshold-factor", options->selection_threshold_factor,
                  "Newton: the threshold follows stage 1's residual by this factor, capped by "
                  "--selection-threshold (0: the threshold alone) [1]")
      ->capture_default_str();
  cmd->add_flag("--freeze-joints", options->freeze_joints,
                "Freeze the interface rows at the stored solution (the /fclib_local problem)");
  cmd->add_flag("--json", options->json, "Print one JSON object");
  cmd->callback([options] { run_contact_solve(*options); });
}

} // namespace fracture::pipeline
