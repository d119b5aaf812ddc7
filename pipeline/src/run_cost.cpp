#include "run_cost.hpp"

#include <chrono>

#include <sys/resource.h>

namespace fracture::pipeline {

double process_cpu_seconds() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
  auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

namespace detail {

RunCost this_process(const RunContext& context) {
  RunCost c;
  c.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - context.started).count();
  c.cpu_s = process_cpu_seconds() - context.cpu_at_start;
  c.processes = 1;
  return c;
}

RunCost earlier_processes(const OedometerCheckpoint& c, bool branch) {
  if (branch) return {};
  RunCost cost;
  cost.wall_s = c.cost_wall_s;
  cost.cpu_s = c.cost_cpu_s;
  cost.processes = c.cost_processes;
  cost.complete = c.cost_recorded && c.cost_complete;
  return cost;
}

void record_cost(OedometerCheckpoint& c, const RunCost& cost) {
  c.cost_recorded = true;
  c.cost_wall_s = cost.wall_s;
  c.cost_cpu_s = cost.cpu_s;
  c.cost_processes = cost.processes;
  c.cost_complete = cost.complete;
}

nlohmann::json cost_json(const RunCost& cost) {
  return {{"wall_s", cost.wall_s},
          {"cpu_s", cost.cpu_s},
          {"processes", cost.processes},
          {"complete", cost.complete}};
}

} // namespace detail
} // namespace fracture::pipeline
