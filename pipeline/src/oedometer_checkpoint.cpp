#include "oedometer_checkpoint.hpp"

#include "build_identity.hpp"

#include "fracture/mesher/input_file.hpp"
#include "fracture/output/atomic_file.hpp"
#include "fracture/output/checksum.hpp"
#include "fracture/output/json_file.hpp"
#include "fracture/pipeline/scene_config.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>

#include <nlohmann/json.hpp>

#include <fstream>

namespace fracture::pipeline::detail {

std::string state_format_hint(std::string_view expected) {
  return "this build reads state format '" + std::string(expected) +
         "'; a state of format 1 holds no selection multipliers and cannot be continued "
         "bit for bit";
}

std::uint64_t checksum(std::string_view bytes) {
  return output::fnv1a64(bytes);
}

std::string checkpoint_fields(const Checkpoint& c) {
  std::string text = std::to_string(c.steps) + "\n" + std::to_string(c.state_hash) + "\n";
  char number[40];
  for (const double t : c.frame_times) {
    std::snprintf(number, sizeof number, "%a ", t); // every bit of the double
    text += number;
  }
  text += "\n" + c.build + "\n" + c.state_file + "\n" + std::to_string(c.state_size) + "\n" +
          std::to_string(c.state_checksum);
  for (const output::FrameFile& f : c.frame_files) {
    text += "\n" + f.name + " " + std::to_string(f.size) + " " + std::to_string(f.checksum);
  }
  return text;
}

void write_checkpoint(const std::filesystem::path& dir, Checkpoint c, std::string_view state) {
  nlohmann::json j;
  j["format"] = kCheckpointFormat;
  j["steps"] = c.steps;
  j["state_hash"] = std::to_string(c.state_hash);
  j["frame_times"] = c.frame_times;
  nlohmann::json files = nlohmann::json::array();
  for (const output::FrameFile& f : c.frame_files) {
    files.push_back({{"file", f.name}, {"size", f.size}, {"checksum", std::to_string(f.checksum)}});
  }
  j["frame_files"] = std::move(files);
  j["build"] = build_identity();
  if (c.cost_recorded) {
    j["cost"] = {{"wall_s", c.cost_wall_s},
                 {"cpu_s", c.cost_cpu_s},
                 {"processes", c.cost_processes},
                 {"complete", c.cost_complete}};
  }
  if (!state.empty()) {
    output::write_file_atomically(dir / "state.bin", state);
    j["state_file"] = "state.bin";
    j["state_size"] = state.size();
    j["state_checksum"] = std::to_string(checksum(state));
    c.state_file = "state.bin";
    c.state_size = state.size();
    c.state_checksum = checksum(state);
  }
  c.build = build_identity();
  j["checksum"] = std::to_string(checksum(checkpoint_fields(c)));
  // No non-finite frame time reaches the file (json_file.hpp refuses it, naming the key).
  output::write_json_atomically(dir / "checkpoint.json", j, 1);
}

std::string read_checkpoint_state(const std::filesystem::path& dir, const Checkpoint& c) {
  const std::filesystem::path file = dir / c.state_file;
  std::string bytes;
  try {
    bytes = mesher::read_input_file(
        file, "checkpoint state",
        std::min<std::uintmax_t>(c.state_size, mesher::max_input_file_bytes));
  } catch (const std::exception& e) {
    throw ConfigError(std::string("--resume: ") + e.what() +
                      " (resume by replaying the steps instead: fracture run --resume " +
                      dir.string() + " --replay)");
  }
  if (bytes.size() != c.state_size || checksum(bytes) != c.state_checksum) {
    throw ConfigError("--resume: " + file.string() + " is not the state checkpoint.json names (" +
                      std::to_string(bytes.size()) + " bytes, checksum " +
                      std::to_string(checksum(bytes)) + "; expected " +
                      std::to_string(c.state_size) + " bytes, checksum " +
                      std::to_string(c.state_checksum) +
                      "); resume by replaying the steps instead: fracture run --resume " +
                      dir.string() + " --replay");
  }
  return bytes;
}

Checkpoint read_checkpoint(const std::filesystem::path& dir, std::int64_t total_steps) {
  Checkpoint c = read_oedometer_checkpoint(dir);
  if (c.steps > total_steps) {
    throw ConfigError(
        "--resume: " + (dir / "checkpoint.json").string() + ": steps = " + std::to_string(c.steps) +
        " is beyond the scene's last step (" + std::to_string(total_steps) + " loading steps)");
  }
  return c;
}

} // namespace fracture::pipeline::detail

namespace fracture::pipeline {
namespace {

// checkpoint.json's "frame_files": output::kFrameParts objects {file, size, checksum} per frame,
// named as the writer names them (a plain name in DIR/vtk, nothing that points elsewhere).
std::vector<output::FrameFile> frame_files_of(const nlohmann::json& list,
                                              const OedometerCheckpoint& c) {
  if (!list.is_array() || list.size() != c.frame_times.size() * output::kFrameParts) {
    throw std::runtime_error(
        "frame_files: expected " + std::to_string(c.frame_times.size() * output::kFrameParts) +
        " entries (" + std::to_string(output::kFrameParts) + " per frame time), found " +
        (list.is_array() ? std::to_string(list.size()) : list.type_name()));
  }
  std::vector<output::FrameFile> files;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const nlohmann::json& e = list[k];
    output::FrameFile f;
    f.name = e.at("file").get<std::string>();
    const std::string expected =
        output::frame_file_names(k / output::kFrameParts).at(k % output::kFrameParts);
    if (f.name != expected) {
      throw std::runtime_error("frame_files[" + std::to_string(k) + "].file = \"" + f.name +
                               "\", expected \"" + expected + "\"");
    }
    f.size = static_cast<std::uint64_t>(output::json_integer(
        e.at("size"), "frame_files[" + std::to_string(k) + "].size", 1, INT64_MAX));
    f.checksum = std::stoull(e.at("checksum").get<std::string>());
    files.push_back(std::move(f));
  }
  return files;
}

} // namespace

OedometerCheckpoint read_oedometer_checkpoint(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "checkpoint.json";
  if (!std::filesystem::exists(file))
    throw ConfigError("--resume: " + file.string() + " not found");
  OedometerCheckpoint c;
  std::int64_t steps = 0;
  try {
    // Size-capped like every input file (mesher/input_file.hpp).
    const nlohmann::json j = nlohmann::json::parse(mesher::read_input_file(file, "checkpoint"));
    // Any integer, so that a negative count gets its own message below (get<> of 1e20 is UB).
    steps = output::json_integer(j.at("steps"), "steps", INT64_MIN, INT64_MAX);
    c.state_hash = std::stoull(j.at("state_hash").get<std::string>());
    c.frame_times = j.at("frame_times").get<std::vector<double>>();
    if (j.contains("build")) c.build = j.at("build").get<std::string>();
    if (j.contains("state_file")) {
      // A plain name in the run directory, nothing that points elsewhere.
      c.state_file = j.at("state_file").get<std::string>();
      if (c.state_file != "state.bin") {
        throw std::runtime_error("state_file = \"" + c.state_file + "\", expected \"state.bin\"");
      }
      c.state_size = static_cast<std::uint64_t>(
          output::json_integer(j.at("state_size"), "state_size", 1, INT64_MAX));
      c.state_checksum = std::stoull(j.at("state_checksum").get<std::string>());
    }
    if (j.contains("frame_files")) c.frame_files = frame_files_of(j.at("frame_files"), c);
    if (j.contains("cost")) {
      const nlohmann::json& cost = j.at("cost");
      c.cost_recorded = true;
      for (const char* key : {"wall_s", "cpu_s"}) {
        const double v = cost.at(key).is_number() ? cost.at(key).get<double>() : -1.0;
        if (!(v >= 0.0 && v < 1e300)) {
          throw std::runtime_error("cost." + std::string(key) + " = " + cost.at(key).dump() +
                                   ", expected a non-negative number of seconds");
        }
      }
      c.cost_wall_s = cost.at("wall_s").get<double>();
      c.cost_cpu_s = cost.at("cpu_s").get<double>();
      c.cost_processes = output::json_integer(cost.at("processes"), "cost.processes", 0, INT64_MAX);
      if (!cost.at("complete").is_boolean()) {
        throw std::runtime_error("cost.complete = " + cost.at("complete").dump() +
                                 ", expected true or false");
      }
      c.cost_complete = cost.at("complete").get<bool>();
    }
    // Every field a resume trusts is under the checksum (format 3 on); format 2, written before
    // it, has none.
    const std::string format = j.value("format", "");
    if (j.contains("checksum") || format == detail::kCheckpointFormat ||
        format == detail::kCheckpointFormat3) {
      c.steps = steps;
      const std::uint64_t expected = std::stoull(j.at("checksum").get<std::string>());
      const std::uint64_t actual = detail::checksum(detail::checkpoint_fields(c));
      if (actual != expected) {
        throw ConfigError("--resume: " + file.string() +
                          " does not match its checksum (a field was changed after the run "
                          "wrote it: steps, state_hash, frame_times, build or the state's size "
                          "or checksum); resume from an unedited checkpoint, or run again");
      }
    }
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError("--resume: " + file.string() + " is malformed: " + e.what());
  }
  if (steps < 0) {
    throw ConfigError("--resume: " + file.string() + ": steps = " + std::to_string(steps) +
                      " is negative");
  }
  c.steps = steps;
  return c;
}

} // namespace fracture::pipeline
