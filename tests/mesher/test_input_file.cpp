// Reading outside files: the size cap and the byte order mark (mesher/src/input_file.cpp).
#include "fracture/mesher/input_file.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include <fstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

namespace fracture::mesher {
namespace {

using test_support::error_of;

TEST(InputFile, EndlessDeviceIsCutAtTheCap) {
  const std::string message =
      error_of([] { read_input_file("/dev/zero", "outline file", 1 << 20); });
  EXPECT_NE(message.find("/dev/zero: the outline file is larger than 1 MiB"), std::string::npos)
      << message;
}

TEST(InputFile, FileAtTheCapIsReadWhole) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("fracture_input_" + std::to_string(::getpid()) + ".txt");
  std::ofstream(file, std::ios::binary) << std::string(1 << 16, 'a');
  EXPECT_EQ(read_input_file(file, "x", 1 << 16).size(), std::size_t{1} << 16);
  EXPECT_NE(error_of([&] { read_input_file(file, "x", (1 << 16) - 1); }).find("larger than"),
            std::string::npos);
  std::filesystem::remove(file);
}

TEST(InputFile, DirectoryAndMissingFileAreNamed) {
  EXPECT_NE(error_of([] { read_input_file("/tmp", "scene file"); })
                .find("/tmp: cannot read the "
                      "scene file: it is a "
                      "directory"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              read_input_file("/no/such/file", "scene file");
            }).find("/no/such/file: cannot open the scene file"),
            std::string::npos);
}

TEST(InputFile, ByteOrderMarkIsSkippedOnlyAtTheStart) {
  EXPECT_EQ(without_utf8_bom("\xEF\xBB\xBFPOLYGON"), "POLYGON");
  EXPECT_EQ(without_utf8_bom("POLYGON"), "POLYGON");
  EXPECT_EQ(without_utf8_bom("\xEF\xBB"), "\xEF\xBB");
}

} // namespace
} // namespace fracture::mesher
