#include "fracture/mesher/input_file.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace fracture::mesher {

std::string read_input_file(const std::filesystem::path& file, std::string_view what,
                            std::uintmax_t limit) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw std::runtime_error(file.string() + ": cannot read the " + std::string(what) +
                             ": it is a directory");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open the " + std::string(what));
  std::string text;
  char chunk[1 << 16];
  while (in) {
    in.read(chunk, sizeof chunk);
    const auto n = static_cast<std::size_t>(in.gcount());
    if (text.size() + n > limit) { // checked before appending: memory stays under the cap
      char size[32];
      std::snprintf(size, sizeof size, "%.0f MiB", static_cast<double>(limit) / (1 << 20));
      throw std::runtime_error(file.string() + ": the " + std::string(what) + " is larger than " +
                               size + " (the limit for input files): is it the right file?");
    }
    text.append(chunk, n);
  }
  if (in.bad()) throw std::runtime_error(file.string() + ": cannot read the " + std::string(what));
  return text;
}

std::string_view without_utf8_bom(std::string_view text) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  return text;
}

} // namespace fracture::mesher
