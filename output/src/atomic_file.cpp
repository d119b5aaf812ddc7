#include "fracture/output/atomic_file.hpp"

#include <atomic>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

#include <unistd.h>

namespace fracture::output {
namespace {

// A sibling of `path`, so that the final rename stays on one file system (hence atomic).
std::filesystem::path temporary_for(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return tmp;
}

void commit(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot write " + path.string() + ": rename failed: " +
                             ec.message());
  }
}

} // namespace

void write_stream_atomically(const std::filesystem::path& path,
                             const std::function<void(std::ostream&)>& fill) {
  const std::filesystem::path tmp = temporary_for(path);
  try {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open " + tmp.string() + " for writing");
    fill(out);
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + path.string() + ": write failed");
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  commit(tmp, path);
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  write_stream_atomically(path, [&](std::ostream& out) {
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
  });
}

void write_via_temporary(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path&)>& produce) {
  const std::filesystem::path tmp = temporary_for(path);
  try {
    produce(tmp);
    if (!std::filesystem::exists(tmp)) {
      throw std::runtime_error("cannot write " + path.string() + ": nothing was produced");
    }
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  commit(tmp, path);
}

} // namespace fracture::output
