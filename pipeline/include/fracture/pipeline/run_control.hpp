// Long runs: a clean stop on Ctrl-C / SIGTERM, and a progress line on an interactive stderr.
//
// StopSignal installs SIGINT and SIGTERM handlers for its lifetime; the handler only sets a flag
// (async-signal-safe), which the scene's time loop polls between steps. The loop then writes its
// outputs (each atomically) and a checkpoint, so an interrupted run leaves only valid files and
// can be resumed. A second signal while stopping restores the default action (kill).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace fracture::pipeline {

class StopSignal {
public:
  StopSignal();
  ~StopSignal();
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

  /// True once SIGINT or SIGTERM was received.
  bool requested() const;
  /// The signal number received, 0 if none.
  int signal_number() const;
  /// Tests: behave as if a signal had arrived.
  static void simulate(int signal_number);
};

/// Prints "\r 42.0 %  t = 1.234 s  1234 steps/s  ETA 0:01:23  nu = 0.0123" at most every
/// `interval` seconds, to stderr, only when `enabled` (an interactive terminal).
class ProgressLine {
public:
  ProgressLine(bool enabled, double end_time, double interval_s = 0.5);
  /// `time`: simulated time, s; `steps`: steps done; `extra`: appended text (e.g. "nu = 0.01").
  void update(double time, std::int64_t steps, const std::string& extra = {});
  /// Ends the line (newline) if anything was printed.
  void finish();

private:
  bool enabled_;
  double end_time_;
  double interval_;
  bool printed_ = false;
  std::chrono::steady_clock::time_point start_, last_;
  std::int64_t start_steps_ = -1;
  double start_time_ = 0.0;
};

/// "1:02:03" from seconds.
std::string format_duration(double seconds);

} // namespace fracture::pipeline
