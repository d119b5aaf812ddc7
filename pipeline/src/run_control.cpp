#include "fracture/pipeline/run_control.hpp"

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>

namespace fracture::pipeline {
namespace {

std::atomic<int> g_signal{0};

extern "C" void on_stop_signal(int sig) {
  if (g_signal.exchange(sig) != 0) {
    // Second signal: give the user their kill back.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

} // namespace

StopSignal::StopSignal() {
  g_signal = 0;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

StopSignal::~StopSignal() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

bool StopSignal::requested() const { return g_signal.load() != 0; }
int StopSignal::signal_number() const { return g_signal.load(); }
void StopSignal::simulate(int signal_number) { g_signal = signal_number; }

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto total = static_cast<long long>(std::llround(seconds));
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%lld:%02lld:%02lld", total / 3600, (total / 60) % 60,
                total % 60);
  return buffer;
}

ProgressLine::ProgressLine(bool enabled, double end_time, double interval_s)
    : enabled_(enabled), end_time_(end_time), interval_(interval_s),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

void ProgressLine::update(double time, std::int64_t steps, const std::string& extra) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (start_steps_ < 0) {
    start_steps_ = steps;
    start_time_ = time;
    start_ = now;
  }
  if (printed_ && std::chrono::duration<double>(now - last_).count() < interval_) return;
  last_ = now;
  const double wall = std::chrono::duration<double>(now - start_).count();
  const double rate = wall > 0 ? static_cast<double>(steps - start_steps_) / wall : 0.0;
  const double sim_rate = wall > 0 ? (time - start_time_) / wall : 0.0;
  const double eta = sim_rate > 0 ? (end_time_ - time) / sim_rate : NAN;
  std::fprintf(stderr, "\r%6.1f %%  t = %.4g s  %.0f steps/s  ETA %s  %s   ",
               end_time_ > 0 ? 100.0 * time / end_time_ : 0.0, time, rate,
               format_duration(eta).c_str(), extra.c_str());
  std::fflush(stderr);
  printed_ = true;
}

void ProgressLine::finish() {
  if (printed_) std::fputc('\n', stderr);
  printed_ = false;
}

} // namespace fracture::pipeline
