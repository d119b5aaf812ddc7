// Clean stops and progress lines (pipeline/src/run_control.cpp).
#include "fracture/pipeline/run_control.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>

namespace fracture::pipeline {
namespace {

TEST(RunControl, SignalsSetTheStopFlagInsteadOfKilling) {
  StopSignal stop;
  EXPECT_FALSE(stop.requested());
  std::raise(SIGTERM); // would end the process without the handler
  EXPECT_TRUE(stop.requested());
  EXPECT_EQ(stop.signal_number(), SIGTERM);
}

TEST(RunControl, FreshStopSignalStartsClear) {
  { StopSignal first; StopSignal::simulate(SIGINT); EXPECT_TRUE(first.requested()); }
  StopSignal second;
  EXPECT_FALSE(second.requested());
}

TEST(RunControl, FormatsDurations) {
  EXPECT_EQ(format_duration(0), "0:00:00");
  EXPECT_EQ(format_duration(3723.4), "1:02:03");
  EXPECT_EQ(format_duration(-1), "?");
  EXPECT_EQ(format_duration(NAN), "?");
}

TEST(RunControl, ProgressLineIsSilentWhenNotInteractive) {
  testing::internal::CaptureStderr();
  ProgressLine quiet(false, 10.0);
  quiet.update(1.0, 10);
  quiet.finish();
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  testing::internal::CaptureStderr();
  ProgressLine loud(true, 10.0);
  loud.update(0.0, 0);
  loud.update(5.0, 100, "nu = 0.5");
  loud.finish();
  const std::string text = testing::internal::GetCapturedStderr();
  EXPECT_NE(text.find("%"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
}

} // namespace
} // namespace fracture::pipeline
