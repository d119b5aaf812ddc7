#include "fracture/output/json_file.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "fracture/output/atomic_file.hpp"

namespace fracture::output {
namespace {

const char* non_finite_name(double value) {
  if (std::isnan(value)) return "nan";
  return value > 0 ? "inf" : "-inf";
}

// The key path of the first non-finite number under `node`, or false if there is none.
bool find_non_finite(const nlohmann::json& node, std::string& path, double& value) {
  if (node.is_number_float()) {
    value = node.get<double>();
    return !std::isfinite(value);
  }
  if (node.is_object()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      std::string child = path.empty() ? it.key() : path + "." + it.key();
      if (find_non_finite(it.value(), child, value)) {
        path = std::move(child);
        return true;
      }
    }
  } else if (node.is_array()) {
    for (std::size_t k = 0; k < node.size(); ++k) {
      std::string child = path + "[" + std::to_string(k) + "]";
      if (find_non_finite(node[k], child, value)) {
        path = std::move(child);
        return true;
      }
    }
  }
  return false;
}

} // namespace

void check_finite_json(const nlohmann::json& document, std::string_view what) {
  std::string path;
  double value = 0.0;
  if (!find_non_finite(document, path, value)) return;
  std::string when;
  if (document.is_object() && document.contains("steps") && document["steps"].is_number_integer()) {
    when = " after step " + std::to_string(document["steps"].get<long long>());
  }
  throw std::runtime_error(std::string(what) + ": key '" + (path.empty() ? "(root)" : path) +
                           "' is " + non_finite_name(value) + when + ": expected a finite number");
}

std::int64_t json_integer(const nlohmann::json& node, std::string_view name, std::int64_t min,
                          std::int64_t max) {
  // Unsigned values above INT64_MAX are stored as number_unsigned: out of any range asked here.
  if (node.is_number_integer() && !node.is_number_unsigned()) {
    const auto value = node.get<std::int64_t>();
    if (value >= min && value <= max) return value;
  } else if (node.is_number_unsigned()) {
    const auto value = node.get<std::uint64_t>();
    if (max >= 0 && value <= static_cast<std::uint64_t>(max) &&
        static_cast<std::int64_t>(value) >= min) {
      return static_cast<std::int64_t>(value);
    }
  }
  std::string found = node.dump();
  if (found.size() > 40) found = found.substr(0, 40) + "...";
  throw std::runtime_error("key '" + std::string(name) + "': expected an integer in [" +
                           std::to_string(min) + ", " + std::to_string(max) + "], found " + found);
}

void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& document,
                           int indent) {
  try {
    check_finite_json(document, path.string());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) +
                             " (the run diverged or a quantity is undefined; the file was not "
                             "written)");
  }
  write_file_atomically(path, document.dump(indent) + "\n");
}

} // namespace fracture::output
