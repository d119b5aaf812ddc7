// Helper programs started without a shell (pipeline/src/child_process.cpp): arguments arrive
// verbatim whatever characters they hold, output goes to the log file, the exit status and a
// killing signal are reported, and a missing program is an error, not a crash.
#include "child_process.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <unistd.h>

namespace fracture::pipeline::detail {
namespace {

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class ChildProcess : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() / ("fracture_child_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(ChildProcess, ArgumentsWithQuotesSpacesDollarAndNewlinesArriveVerbatim) {
  const std::string nasty = "x';touch " + (dir_ / "PWNED").string() + ";' $(touch " +
                            (dir_ / "PWNED2").string() + ") \"q\"\nline2 `id` ; | &";
  const ProcessResult r = run_process({"/usr/bin/printf", "%s", nasty}, dir_ / "log.txt");
  ASSERT_TRUE(r.ok()) << r.describe();
  EXPECT_EQ(read_text(dir_ / "log.txt"), nasty);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "PWNED"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "PWNED2"));
}

TEST_F(ChildProcess, ExitStatusAndSignalAreReported) {
  const ProcessResult fail = run_process({"/bin/false"}, dir_ / "log.txt");
  EXPECT_TRUE(fail.started);
  EXPECT_FALSE(fail.ok());
  EXPECT_EQ(fail.exit_code, 1);
  EXPECT_EQ(fail.describe(), "exit 1");
  const ProcessResult killed = run_process(
      {"/usr/bin/python3", "-c", "import os, signal; os.kill(os.getpid(), signal.SIGKILL)"},
      dir_ / "log.txt");
  EXPECT_FALSE(killed.ok());
  EXPECT_EQ(killed.signal, 9) << killed.describe();
}

TEST_F(ChildProcess, StderrGoesToTheLogAndAMissingProgramIsAnError) {
  const ProcessResult r = run_process(
      {"/usr/bin/python3", "-c", "import sys; sys.stderr.write('oops')"}, dir_ / "log.txt");
  EXPECT_TRUE(r.ok()) << r.describe();
  EXPECT_EQ(read_text(dir_ / "log.txt"), "oops");
  const ProcessResult missing = run_process({"/no/such/program"}, dir_ / "log.txt");
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.describe().find("/no/such/program"), std::string::npos) << missing.describe();
}

} // namespace
} // namespace fracture::pipeline::detail
