// What the processes of one run cost: this process's part measured from its RunContext's start
// (RunContext::started, RunContext::cpu_at_start), and a resumed run's earlier processes from
// the checkpoint it resumed (checkpoint.json "cost"). summary.json "cost_all_processes".
// Internal to pipeline/src.
#pragma once

#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/scenes.hpp"

#include <cstdint>

#include <nlohmann/json.hpp>

namespace fracture::pipeline::detail {

struct RunCost {
  double wall_s = 0.0, cpu_s = 0.0; ///< s
  std::int64_t processes = 0;
  /// False when an earlier process's cost was not recorded (its checkpoint was written before
  /// the field existed): the sums are then lower bounds.
  bool complete = true;

  RunCost operator+(const RunCost& o) const {
    return {wall_s + o.wall_s, cpu_s + o.cpu_s, processes + o.processes, complete && o.complete};
  }
};

/// This process's part of the run so far: wall and CPU seconds since the context was made.
RunCost this_process(const RunContext& context);

/// The earlier processes' cost a checkpoint carries, as the run that resumes it counts them: a
/// branch (--branch) is a new run and starts from nothing.
RunCost earlier_processes(const OedometerCheckpoint& c, bool branch);

/// Copies `cost` into the checkpoint's cost fields (written by write_checkpoint).
void record_cost(OedometerCheckpoint& c, const RunCost& cost);

/// {"wall_s", "cpu_s", "processes", "complete"}.
nlohmann::json cost_json(const RunCost& cost);

} // namespace fracture::pipeline::detail
