// Files that are either complete or absent: content goes to a temporary file in the same
// directory, is flushed, then renamed over the target (rename is atomic on POSIX). An
// interrupted run therefore never leaves a half-written result behind.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string_view>

namespace fracture::output {

/// Writes `content` to `path` atomically. Throws std::runtime_error naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

/// Calls `fill` with a stream to a temporary file, then renames it to `path`. If `fill`
/// throws, the temporary file is removed and `path` is left as it was.
void write_stream_atomically(const std::filesystem::path& path,
                             const std::function<void(std::ostream&)>& fill);

/// Atomic write for producers that only take a file name (VTK writers): `produce` writes the
/// file it is given, which is then renamed to `path`.
void write_via_temporary(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path&)>& produce);

} // namespace fracture::output
