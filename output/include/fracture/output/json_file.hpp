// JSON results (summary.json and the like) written atomically, with every number checked.
//
// nlohmann::json writes NaN and infinity as `null`, so a diverged run would leave a summary
// that parses and reads as "no value". Every writer of results goes through
// write_json_atomically instead: a non-finite number anywhere in the document is an error
// naming the file and the key path ("final.strain", "frames[3].time"), and the file is not
// written. A legitimate "no value" is an explicit null, which passes.
//
// Reading integers back: nlohmann's get<int>() converts a floating-point value such as 1e20
// with undefined behaviour (fuzz/checkpoint_fuzz found it), so readers of our own files use
// json_integer, which accepts only integers in a range.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

namespace fracture::output {

/// Throws std::runtime_error "<what>: key '<path>' is nan|inf|-inf ..." for the first
/// non-finite number in `document` (depth first, in key order). When the root object has an
/// integer "steps", the message gives it: the results are those after that step.
void check_finite_json(const nlohmann::json& document, std::string_view what);

/// check_finite_json (naming the file), then write_file_atomically(path, dump(indent) + "\n").
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& document,
                           int indent = 2);

/// `node` as an integer in [min, max]. Throws std::runtime_error "key '<name>': expected an
/// integer in [min, max], found <value>" for anything else (a float, a string, out of range).
std::int64_t json_integer(const nlohmann::json& node, std::string_view name, std::int64_t min,
                          std::int64_t max);

} // namespace fracture::output
