// `fracture ensemble SCENE.toml --realisations N [--first-seed S] [--vary sample|perturbation]
// [--jobs J] [--set KEY=VALUE]... --out DIR [--force] [--member K]`: N runs of one oedometer
// setting, so that a chaotic sample is judged by distributions, not by one trajectory.
//
// Why members are child processes: each member is an ordinary `fracture run` into its own run
// directory (DIR/member_000, ...), so it locks, checkpoints, resumes and writes exactly as a run
// does, and a member can be opened, resumed or compared on its own. The same command run again
// skips completed members and resumes the others from their checkpoints; a workflow can run one
// member per job (`--member K`, the Snakemake fan-out) into the same DIR.
//
//   --vary sample        member k: grains.mesh_seed = box.placement_seed = S + k (its own mesh
//                        and placement): the sample-to-sample spread an experiment would see.
//   --vary perturbation  one sample (seeds S, deposited once into DIR/sample, or the scene's
//                        sample.load), member k's loading.stress_rate x (1 + 1e-9 k): the chaos
//                        of one sample alone.
//
// DIR/ensemble.json records the scene (path and FNV-1a digest of its settings), the overrides, the
// variation, the seeds and each member's state, exit, wall and CPU time and whether it held the
// invariants of its summary.json. Different settings into a DIR that holds an ensemble are
// refused; --force clears what an earlier ensemble wrote there (and refuses a DIR holding
// anything else). Exit status: 0 every member completed inside the invariants, 4 every member
// completed but one broke an invariant (the members are kept: their numbers are what the
// setting gives), 1 a member failed, 3 stopped by a signal (the members were stopped at a
// checkpoint; the same command resumes them), 5 a member stopped at its output.stop_at_step
// (3 if a member alone was stopped by a signal).
#include "fracture/pipeline/commands.hpp"
#include "fracture/pipeline/exit_status.hpp"
#include "fracture/pipeline/run_control.hpp"
#include "fracture/pipeline/scene_config.hpp"

#include "fracture/mesher/input_file.hpp"
#include "fracture/output/json_file.hpp"

#include "child_process.hpp"
#include "ensemble_member.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace fracture::pipeline {
namespace {

namespace fs = std::filesystem;
using detail::FileLock;
using detail::key_of;
using detail::Member;
using detail::read_json;
using detail::self_exe;
using detail::settings_digest;
using detail::shortest;
using detail::toml_string;
using Clock = std::chrono::steady_clock;

constexpr const char* kFormat = "fracture ensemble 1";
constexpr const char* kRecord = "ensemble.json";
/// Relative perturbation of member k's stress rate per member index (--vary perturbation).
constexpr double kPerturbationStep = 1e-9;
/// s: after a stop signal, how long the members get to stop on their own (a signal sent to the
/// whole job, as Slurm's scancel does, reaches them directly) before the ensemble forwards one
/// SIGTERM to each (a second signal would kill a member instead of stopping it at a checkpoint).
constexpr double kStopGrace = 3.0;

struct EnsembleOptions {
  std::string scene;
  std::int64_t realisations = 0;
  std::int64_t first_seed = 1;
  std::string vary = "sample";
  std::int64_t jobs = 0; ///< 0: one per core
  std::vector<std::string> overrides;
  std::string out;
  bool force = false;
  std::int64_t member = -1; ///< >= 0: run this member only
};

class Ensemble {
public:
  Ensemble(EnsembleOptions o) : o_(std::move(o)), dir_(o_.out), exe_(self_exe()) {
    check_options();
    scene_ = fs::absolute(o_.scene).lexically_normal().string();
    const SceneConfig config = SceneConfig::load(scene_, o_.overrides);
    digest_ = settings_digest(SceneConfig::load(scene_));
    if (config.string("kind") != "oedometer") {
      config.fail("kind", "fracture ensemble runs oedometer scenes (their members checkpoint "
                          "and resume); this scene is '" +
                              config.string("kind") + "'");
    }
    refuse_ensemble_keys();
    dt_ = config.number_or("solver.dt", 5e-4, "s");
    stress_rate_ = config.number("loading.stress_rate", "Pa/s");
    user_sample_ = config.has("sample.load");
    if (o_.vary == "sample" && user_sample_) {
      config.fail("sample.load", "--vary sample gives every member its own sample (seeds " +
                                     std::to_string(o_.first_seed) +
                                     ", ...): a loaded sample is one sample (use --vary "
                                     "perturbation)");
    }
    for (std::int64_t k = 0; k < o_.realisations; ++k) members_.push_back(make_member(k));
  }

  int run() {
    check_scene();
    prepare_directory();
    FileLock hold(dir_ / "ensemble.lock", /*exclusive=*/o_.member < 0, /*wait=*/false);
    fs::create_directories(dir_ / "logs");
    std::vector<std::int64_t> todo;
    for (Member& m : members_) {
      if (o_.member >= 0 && m.index != o_.member) continue;
      detail::observe_member(dir_, m);
      if (m.state != "completed") todo.push_back(m.index);
    }
    update_record({});
    StopSignal stop;
    bool stopped = false;
    if (!todo.empty() && needs_sample()) stopped = !make_sample(stop);
    if (!stopped) stopped = run_members(todo, stop);
    update_record(o_.member >= 0 ? std::vector<std::int64_t>{o_.member} : all_indices());
    return report(stopped, stop.signal_number());
  }

private:
  void check_options() const {
    if (o_.realisations < 1 || o_.realisations > 100000) {
      throw ConfigError("--realisations: expected a count in [1, 100000], got " +
                        std::to_string(o_.realisations));
    }
    if (o_.first_seed < 0 || o_.first_seed > (std::int64_t{1} << 53) - o_.realisations) {
      throw ConfigError("--first-seed: expected a seed in [0, 2^53 - N], got " +
                        std::to_string(o_.first_seed));
    }
    if (o_.vary != "sample" && o_.vary != "perturbation") {
      throw ConfigError("--vary: expected 'sample' or 'perturbation', got '" + o_.vary + "'");
    }
    if (o_.jobs < 0 || o_.jobs > 1024) {
      throw ConfigError("--jobs: expected a count in [1, 1024], got " + std::to_string(o_.jobs));
    }
    if (o_.member >= o_.realisations) {
      throw ConfigError("--member " + std::to_string(o_.member) + ": the ensemble has members 0.." +
                        std::to_string(o_.realisations - 1));
    }
    if (o_.out.empty()) throw ConfigError("--out DIR is required");
  }

  // The keys the ensemble sets itself may not come from --set.
  void refuse_ensemble_keys() const {
    const std::set<std::string> own =
        o_.vary == "sample" ? std::set<std::string>{"grains.mesh_seed", "box.placement_seed"}
                            : std::set<std::string>{"grains.mesh_seed", "box.placement_seed",
                                                    "loading.stress_rate"};
    for (const std::string& o : o_.overrides) {
      if (own.count(key_of(o))) {
        throw ConfigError("--set " + o + ": --vary " + o_.vary + " sets " + key_of(o) +
                          " for each member; give the scene's value in the scene file" +
                          (key_of(o) == "loading.stress_rate" ? "" : " or use --first-seed"));
      }
    }
  }

  bool needs_sample() const { return o_.vary == "perturbation" && !user_sample_; }
  fs::path sample_dir() const { return dir_ / "sample"; }

  std::vector<std::string> sample_overrides() const {
    std::vector<std::string> s = o_.overrides;
    s.push_back("grains.mesh_seed=" + std::to_string(o_.first_seed));
    s.push_back("box.placement_seed=" + std::to_string(o_.first_seed));
    // One step of loading keeps the deposited sample (sample.json) and little else.
    s.push_back("loading.duration=" + shortest(dt_));
    s.push_back("output.pictures=false");
    s.push_back("output.frame_interval=0");
    return s;
  }

  Member make_member(std::int64_t k) const {
    Member m;
    m.index = k;
    char name[32];
    std::snprintf(name, sizeof name, "member_%03lld", static_cast<long long>(k));
    m.dir = name;
    m.overrides = o_.overrides;
    if (o_.vary == "sample") {
      m.seed = static_cast<std::uint64_t>(o_.first_seed + k);
      m.overrides.push_back("grains.mesh_seed=" + std::to_string(m.seed));
      m.overrides.push_back("box.placement_seed=" + std::to_string(m.seed));
    } else {
      m.seed = static_cast<std::uint64_t>(o_.first_seed);
      m.perturbation = kPerturbationStep * static_cast<double>(k);
      if (!user_sample_) {
        m.overrides.push_back("sample.load=" +
                              toml_string(fs::absolute(sample_dir() / "sample.json").string()));
      }
      m.overrides.push_back("loading.stress_rate=" +
                            shortest(stress_rate_ * (1.0 + m.perturbation)));
    }
    return m;
  }

  // Every key of a member as `fracture run --check` reads it, before anything is written (the
  // perturbation members' sample does not exist yet: the sample run's keys are checked).
  void check_scene() const {
    const std::vector<std::string>& overrides =
        needs_sample() ? sample_overrides() : members_.front().overrides;
    std::vector<std::string> argv = {exe_, "run", "--check", scene_};
    for (const std::string& s : overrides) argv.insert(argv.end(), {"--set", s});
    const fs::path log = fs::temp_directory_path() /
                         ("fracture-ensemble-check-" + std::to_string(::getpid()) + ".log");
    const detail::ProcessResult r = detail::run_process(argv, log);
    std::string text;
    try {
      text = mesher::read_input_file(log, "check log");
    } catch (const std::exception&) {
    }
    std::error_code ec;
    fs::remove(log, ec);
    if (!r.ok()) {
      while (!text.empty() && text.back() == '\n') text.pop_back();
      throw ConfigError("the members' scene does not pass `fracture run --check` (" + r.describe() +
                        "): " + text);
    }
  }

  nlohmann::json settings() const {
    return {{"format", kFormat},         {"scene", scene_}, {"scene_digest", digest_},
            {"overrides", o_.overrides}, {"vary", o_.vary}, {"first_seed", o_.first_seed}};
  }

  // An earlier ensemble in DIR: the same settings go on; others are refused (or cleared with
  // --force). A DIR holding anything that is not an ensemble's is refused.
  void prepare_directory() const {
    if (!fs::exists(dir_)) {
      fs::create_directories(dir_);
      return;
    }
    if (!fs::is_directory(dir_))
      throw ConfigError("--out " + dir_.string() + " is not a directory");
    const std::optional<nlohmann::json> previous = read_json(dir_ / kRecord);
    std::vector<fs::path> foreign;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      // (ensemble.json's lock and the temporaries of its atomic writes included: member jobs
      // of a workflow write it side by side.)
      const bool ours = name.rfind(kRecord, 0) == 0 || name == "ensemble.lock" || name == "logs" ||
                        name == "sample" || name == "sample.lock" || name.rfind("member_", 0) == 0;
      // (A workflow makes the member directories of its jobs before any job writes
      // ensemble.json: entries named as the ensemble names its own are never foreign.)
      if (!ours) foreign.push_back(e.path());
    }
    if (!previous) {
      if (foreign.empty()) return;
      throw ConfigError("--out " + dir_.string() + " is not empty (" +
                        foreign.front().filename().string() +
                        ", ...) and holds no ensemble (no ensemble.json); choose an empty or "
                        "new directory");
    }
    if (!foreign.empty()) {
      throw ConfigError("--out " + dir_.string() + " holds files no ensemble wrote (" +
                        foreign.front().filename().string() + "); move them away first");
    }
    const nlohmann::json wanted = settings();
    std::string differs;
    for (const auto& [key, value] : wanted.items()) {
      if (!previous->contains(key) || (*previous)[key] != value) {
        differs += (differs.empty() ? "" : ", ") + key;
      }
    }
    if (differs.empty()) return;
    if (!o_.force) {
      throw ConfigError("--out " + dir_.string() + " holds an ensemble of other settings (" +
                        differs +
                        " differ); give --force to clear it, or choose another directory");
    }
    if (o_.member >= 0) {
      throw ConfigError("--force clears the whole ensemble: not with --member");
    }
    FileLock hold(dir_ / "ensemble.lock", /*exclusive=*/true, /*wait=*/false);
    for (const auto& e : fs::directory_iterator(dir_)) {
      if (e.path().filename() != "ensemble.lock") fs::remove_all(e.path());
    }
    std::cerr << "fracture: ensemble: --force: cleared the earlier ensemble in " << dir_.string()
              << '\n';
  }

  std::vector<std::string> member_argv(const Member& m) const {
    const fs::path d = dir_ / m.dir;
    if (fs::exists(d / "checkpoint.json")) return {exe_, "run", "--resume", d.string()};
    std::vector<std::string> argv = {exe_, "run", scene_, "--out", d.string()};
    // A directory an attempt left without a checkpoint (a failure, a stop in the deposit)
    // holds that attempt's run.json: start it over.
    if (fs::exists(d / run_record_file)) argv.push_back("--force");
    for (const std::string& s : m.overrides) argv.insert(argv.end(), {"--set", s});
    return argv;
  }

  // The perturbation members' one sample (DIR/sample), made once under its own lock so that
  // member jobs of a workflow starting together wait for the first to make it.
  bool make_sample(const StopSignal& stop) {
    FileLock hold(dir_ / "sample.lock", /*exclusive=*/true, /*wait=*/true);
    const fs::path d = sample_dir();
    const std::optional<nlohmann::json> summary = detail::read_json_quietly(d / "summary.json");
    if (summary && summary->value("completed", false)) return true;
    std::vector<std::string> argv = {exe_, "run", scene_, "--out", d.string()};
    if (fs::exists(d / run_record_file)) argv.push_back("--force");
    for (const std::string& s : sample_overrides()) argv.insert(argv.end(), {"--set", s});
    std::cerr << "fracture: ensemble: depositing the members' sample (seeds " << o_.first_seed
              << ") into " << d.string() << '\n';
    const detail::StartedProcess p = detail::start_process(argv, dir_ / "logs" / "sample.log");
    if (p.pid <= 0) throw std::runtime_error("ensemble: cannot start " + exe_ + ": " + p.error);
    const std::optional<detail::FinishedProcess> done = wait_one(p.pid, stop);
    if (done && done->result.ok()) return true;
    if (stop.requested()) return false;
    throw std::runtime_error("ensemble: the members' sample run failed (" +
                             (done ? done->result.describe() : std::string("?")) + "); see " +
                             (dir_ / "logs" / "sample.log").string());
  }

  // Waits for one child, forwarding a stop (after the grace) when one arrives.
  std::optional<detail::FinishedProcess> wait_one(int pid, const StopSignal& stop) {
    std::optional<Clock::time_point> stop_seen;
    bool forwarded = false;
    for (;;) {
      if (auto done = detail::poll_process(pid)) return done;
      forward_stop(stop, stop_seen, forwarded, {pid});
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }

  void forward_stop(const StopSignal& stop, std::optional<Clock::time_point>& stop_seen,
                    bool& forwarded, const std::vector<int>& pids) const {
    if (!stop.requested() || forwarded) return;
    if (!stop_seen) stop_seen = Clock::now();
    if (std::chrono::duration<double>(Clock::now() - *stop_seen).count() < kStopGrace) return;
    for (const int pid : pids) ::kill(pid, SIGTERM);
    forwarded = true;
  }

  // Runs the members of `todo`, --jobs at a time; true when a stop signal ended it early.
  bool run_members(const std::vector<std::int64_t>& todo, const StopSignal& stop) {
    const std::size_t jobs = std::max<std::size_t>(
        1, o_.jobs > 0 ? static_cast<std::size_t>(o_.jobs)
                       : static_cast<std::size_t>(std::thread::hardware_concurrency()));
    struct Running {
      std::int64_t member;
      int pid;
      Clock::time_point start;
    };
    std::vector<Running> running;
    std::size_t next = 0;
    std::optional<Clock::time_point> stop_seen;
    bool forwarded = false;
    while (next < todo.size() || !running.empty()) {
      while (!stop.requested() && next < todo.size() && running.size() < jobs) {
        Member& m = members_[todo[next++]];
        const detail::StartedProcess p =
            detail::start_process(member_argv(m), dir_ / "logs" / (m.dir + ".log"));
        if (p.pid <= 0) throw std::runtime_error("ensemble: cannot start " + exe_ + ": " + p.error);
        m.state = "running";
        running.push_back({m.index, p.pid, Clock::now()});
        std::cerr << "fracture: ensemble: member " << m.index << " (seed " << m.seed
                  << ") started\n";
        update_record({m.index});
      }
      if (stop.requested()) next = todo.size();
      bool changed = false;
      for (auto it = running.begin(); it != running.end();) {
        const std::optional<detail::FinishedProcess> done = detail::poll_process(it->pid);
        if (!done) {
          ++it;
          continue;
        }
        finish(members_[it->member], *done,
               std::chrono::duration<double>(Clock::now() - it->start).count());
        update_record({it->member});
        it = running.erase(it);
        changed = true;
      }
      std::vector<int> pids;
      for (const Running& r : running) pids.push_back(r.pid);
      forward_stop(stop, stop_seen, forwarded, pids);
      if (!changed) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return stop.requested();
  }

  void finish(Member& m, const detail::FinishedProcess& done, double wall) {
    m.exit = done.result.describe();
    m.wall_s += wall;
    m.cpu_s += done.cpu_seconds;
    detail::observe_member(dir_, m);
    if (m.state != "completed") {
      // Stopped (a signal, or output.stop_at_step) with a checkpoint to resume from; killed by
      // a signal after one; anything else failed.
      const int code = done.result.started ? done.result.exit_code : -1;
      const bool resumable = fs::exists(dir_ / m.dir / "checkpoint.json");
      m.state = code == exit_stopped || code == exit_scheduled_stop ||
                        (resumable && done.result.signal != 0)
                    ? "stopped"
                    : "failed";
    }
    std::cerr << "fracture: ensemble: member " << m.index << ' ' << m.state << " (" << m.exit
              << ", " << shortest_seconds(wall) << " s)";
    if (m.state == "completed") {
      std::cerr << (m.invariants_held.value_or(false)
                        ? ", invariants held"
                        : ", invariants broken: " + join(m.invariants_broken));
    } else if (m.state == "failed") {
      std::cerr << ": see " << (dir_ / "logs" / (m.dir + ".log")).string();
    }
    std::cerr << '\n';
  }

  static std::string shortest_seconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", s);
    return buf;
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  }

  std::vector<std::int64_t> all_indices() const {
    std::vector<std::int64_t> v;
    for (const Member& m : members_) v.push_back(m.index);
    return v;
  }

  // ensemble.json, read-modified-written under its own lock: the entries of `mine` are this
  // process's; the others are kept as the file has them (member jobs of a workflow write their
  // own entries concurrently). Times accumulate over attempts.
  void update_record(const std::vector<std::int64_t>& mine) {
    FileLock hold(dir_ / "ensemble.json.lock", /*exclusive=*/true, /*wait=*/true);
    const std::optional<nlohmann::json> previous = detail::read_json_quietly(dir_ / kRecord);
    std::vector<nlohmann::json> entries(members_.size());
    std::int64_t previous_n = 0;
    if (previous && previous->contains("members")) {
      for (const nlohmann::json& e : (*previous)["members"]) {
        const std::int64_t k = e.value("index", std::int64_t{-1});
        previous_n = std::max(previous_n, k + 1);
        if (k < 0 || k >= static_cast<std::int64_t>(members_.size())) continue;
        entries[k] = e;
        Member& m = members_[k];
        if (std::find(mine.begin(), mine.end(), k) == mine.end()) continue;
        // Carry the times of earlier attempts (a resumed member's cost is the sum).
        if (!accumulated_.count(k)) {
          accumulated_.insert(k);
          m.wall_s += e.value("wall_s", 0.0);
          m.cpu_s += e.value("cpu_s", 0.0);
        }
      }
    }
    for (const Member& m : members_) {
      const bool own = std::find(mine.begin(), mine.end(), m.index) != mine.end();
      if (own || entries[m.index].is_null()) entries[m.index] = detail::member_json(m);
    }
    nlohmann::json j = settings();
    j["realisations"] = std::max<std::int64_t>(o_.realisations, previous_n);
    j["jobs"] = o_.jobs;
    j["members"] = entries;
    std::int64_t completed = 0, held = 0;
    for (const nlohmann::json& e : entries) {
      if (e.value("state", "") == "completed") ++completed;
      if (e.value("invariants_held", nlohmann::json(false)) == true) ++held;
    }
    j["completed"] = completed;
    j["invariants_held"] = held;
    output::write_json_atomically(dir_ / kRecord, j);
  }

  int report(bool stopped, int signal_number) const {
    std::int64_t completed = 0, failed = 0, broken = 0, held = 0, signalled = 0;
    for (const Member& m : members_) {
      if (o_.member >= 0 && m.index != o_.member) continue;
      completed += m.state == "completed";
      failed += m.state == "failed";
      broken += m.state == "completed" && !m.invariants_held.value_or(false);
      held += m.state == "stopped";
      signalled += m.state == "stopped" && m.exit != "exit " + std::to_string(exit_scheduled_stop);
    }
    const std::int64_t asked = o_.member >= 0 ? 1 : o_.realisations;
    std::cout << "ensemble: " << completed << " of " << asked << " members completed";
    if (broken > 0) std::cout << ", " << broken << " outside the invariants";
    std::cout << "; " << (dir_ / kRecord).string() << '\n';
    if (stopped) {
      throw RunStopped("ensemble stopped by signal " + std::to_string(signal_number) + " (" +
                       std::to_string(completed) + " of " + std::to_string(asked) +
                       " members completed; the others keep their checkpoints): run the same "
                       "command again to go on");
    }
    if (failed > 0) {
      std::string names;
      for (const Member& m : members_) {
        if (m.state == "failed") names += (names.empty() ? "" : ", ") + m.dir + " (" + m.exit + ")";
      }
      throw std::runtime_error("ensemble: " + std::to_string(failed) + " member(s) failed: " +
                               names + "; their logs are in " + (dir_ / "logs").string());
    }
    if (held > 0) {
      // Members stopped at a checkpoint while the ensemble was not signalled: by their own
      // output.stop_at_step (exit 5), or by a signal sent to the member alone (exit 3).
      const std::string message =
          "ensemble: " + std::to_string(held) + " of " + std::to_string(asked) +
          " members stopped before their end and keep their checkpoints (ensemble.json: state "
          "\"stopped\"): run the same command again to go on";
      if (signalled > 0) throw RunStopped(message);
      throw ScheduledStop(message);
    }
    if (broken > 0) {
      std::cerr << "fracture: ensemble: " << broken
                << " completed member(s) broke an invariant (ensemble.json: invariants_broken); "
                   "this setting is outside the invariants\n";
      return exit_invariants;
    }
    return exit_ok;
  }

  EnsembleOptions o_;
  fs::path dir_;
  std::string exe_;
  std::string scene_, digest_;
  double dt_ = 0.0, stress_rate_ = 0.0;
  bool user_sample_ = false;
  std::vector<Member> members_;
  std::set<std::int64_t> accumulated_;
};

} // namespace

void add_ensemble_command(CLI::App& app) {
  auto o = std::make_shared<EnsembleOptions>();
  CLI::App* cmd = app.add_subcommand(
      "ensemble", "Run N realisations of an oedometer scene (child runs, resumable) and check "
                  "their invariants");
  cmd->add_option("scene", o->scene, "Scene file (TOML), kind oedometer")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--realisations", o->realisations, "Number of members N (>= 1)")->required();
  cmd->add_option("--first-seed", o->first_seed,
                  "Seed of member 0 (member k: S + k with --vary sample; the sample's with "
                  "--vary perturbation); default 1");
  cmd->add_option("--vary", o->vary,
                  "sample (default): each member its own mesh and placement seeds; "
                  "perturbation: one sample, stress rate x (1 + 1e-9 k)");
  cmd->add_option("--jobs", o->jobs, "Members run at a time (default: one per core)");
  cmd->add_option("--set", o->overrides, "Override a scene key for every member: KEY=VALUE")
      ->take_all();
  cmd->add_option("--out", o->out, "Ensemble directory")->required();
  cmd->add_flag("--force", o->force,
                "Clear an earlier ensemble of other settings in DIR (what it wrote only)");
  cmd->add_option("--member", o->member,
                  "Run member K only (a workflow's fan-out: one member per job)");
  cmd->callback([o] {
    Ensemble ensemble(*o);
    const int rc = ensemble.run();
    if (rc != exit_ok) throw InvariantsBroken("ensemble: members outside the invariants");
  });
}

} // namespace fracture::pipeline
