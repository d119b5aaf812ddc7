// Reading files that come from outside (outlines, scenes, saved samples, checkpoints): one cap
// on their size and one treatment of a UTF-8 byte order mark, shared by every reader.
//
// The cap exists because a reader handed /dev/zero, a FIFO or a multi-GB file by mistake would
// otherwise grow its buffer until the machine swaps; the largest real input (the 75-grain
// sample.json) is a few MB, so 256 MiB refuses nothing legitimate. The file is read in chunks
// and the read stops one chunk past the cap, so even an endless device costs 256 MiB at most.
// It lives in the mesher because that is the lowest module reading outside data; the pipeline
// uses it for its own files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace fracture::mesher {

/// The largest input file any reader accepts, bytes.
inline constexpr std::uintmax_t max_input_file_bytes = std::uintmax_t{256} << 20;

/// The whole content of `file`. Throws std::runtime_error "<file>: cannot open the <what>",
/// "... cannot read ..." or "... is larger than 256 MiB ..." (`what`: "scene file", ...).
std::string read_input_file(const std::filesystem::path& file, std::string_view what,
                            std::uintmax_t limit = max_input_file_bytes);

/// `text` without a leading UTF-8 byte order mark (EF BB BF), which some Windows editors put
/// at the start of a text file; WKT and TOML readers accept it.
std::string_view without_utf8_bom(std::string_view text);

} // namespace fracture::mesher
