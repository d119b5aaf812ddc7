// The oedometer's saved files read back (pipeline/src/oedometer_sample.cpp: sample.json;
// oedometer_scene.cpp: checkpoint.json): malformed content is an error naming the file, never
// undefined behaviour. The inputs are those fuzz/ found (fuzz/regressions/).
#include "fracture/pipeline/oedometer.hpp"
#include "fracture/pipeline/scene_config.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <unistd.h>

namespace fracture::pipeline {
namespace {

using test_support::error_of;

const std::string kSample =
    R"({"box_width":0.13,"deposit_steps":10,"deposit_time":0.5,"format":"fracture oedometer sample 1",)"
    R"("grains":1,"interfaces":[{"a":0,"b":1,"broken":false,"damage":0.0,"end":[0.01,0.01],)"
    R"("length":0.01,"normal":[1.0,0.0],"start":[0.01,0.0]}],"particles":[{"grain":0,"vertices":)"
    R"([[0.0,0.0],[0.01,0.0],[0.01,0.01],[0.0,0.01]]},{"grain":0,"vertices":[[0.01,0.0],[0.02,0.0],)"
    R"([0.02,0.01],[0.01,0.01]]}],"settled_height":0.01,"thickness":0.01})";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

TEST(PreparedSampleReader, ReadsAValidSample) {
  const PreparedSample s = parse_prepared_sample(kSample, "s.json");
  EXPECT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.interfaces.size(), 1u);
  EXPECT_EQ(s.deposit_steps, 10);
}

TEST(PreparedSampleReader, NonIntegerOrOutOfRangeCountsAreErrorsNotUndefinedBehaviour) {
  // get<int>() of 1e20 is undefined behaviour in nlohmann::json.
  const std::string huge = error_of([] {
    parse_prepared_sample(replaced(kSample, "\"grains\":1", "\"grains\":1e20"), "s.json");
  });
  EXPECT_NE(huge.find("prepared sample s.json: key 'grains': expected an integer in [0, "),
            std::string::npos)
      << huge;
  EXPECT_NE(error_of([] {
              parse_prepared_sample(replaced(kSample, "\"a\":0", "\"a\":-1"), "s.json");
            }).find("key 'a': expected an integer"),
            std::string::npos);
}

TEST(PreparedSampleReader, InfiniteCoordinateAndTooFewVerticesAreRefused) {
  const std::string inf = error_of(
      [] { parse_prepared_sample(replaced(kSample, "[0.02,0.0]", "[1e400,0.0]"), "s.json"); });
  EXPECT_NE(inf.find("prepared sample s.json is malformed"), std::string::npos) << inf;
  const std::string two = error_of([] {
    parse_prepared_sample(replaced(kSample, "[[0.0,0.0],[0.01,0.0],[0.01,0.01],[0.0,0.01]]",
                                   "[[0.0,0.0],[0.01,0.0]]"),
                          "s.json");
  });
  EXPECT_NE(two.find("particle 0 has 2 vertices (a polygon needs at least 3)"), std::string::npos)
      << two;
}

// Pieces of non-convex particles (docs/mesher.md): particle ids written where a particle has
// several pieces, read back; on every piece or none, each particle's pieces together.
TEST(PreparedSampleReader, ParticleIdsOfPiecesRoundTripAndAreChecked) {
  const std::string pieces =
      replaced(replaced(kSample, "{\"grain\":0,\"vertices\":[[0.0,0.0]",
                        "{\"grain\":0,\"particle_id\":0,\"vertices\":[[0.0,0.0]"),
               "{\"grain\":0,\"vertices\":[[0.01,0.0]",
               "{\"grain\":0,\"particle_id\":0,\"vertices\":[[0.01,0.0]");
  const PreparedSample s = parse_prepared_sample(pieces, "s.json");
  ASSERT_TRUE(s.has_pieces());
  EXPECT_EQ(s.particle_of(1), 0);
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() /
      ("fracture_sample_pieces_" + std::to_string(::getpid()) + ".json");
  write_prepared_sample(file, s);
  const PreparedSample back = read_prepared_sample(file);
  std::filesystem::remove(file);
  EXPECT_EQ(back.particle_of(0), 0);
  EXPECT_EQ(back.particle_of(1), 0);
  // A sample of one-piece particles has no ids, and is written without them.
  EXPECT_FALSE(parse_prepared_sample(kSample, "s.json").has_pieces());
  EXPECT_EQ(parse_prepared_sample(kSample, "s.json").particle_of(1), 1);

  const std::string some = error_of([&] {
    parse_prepared_sample(
        replaced(pieces, "\"particle_id\":0,\"vertices\":[[0.01", "\"vertices\":[[0.01"), "s.json");
  });
  EXPECT_NE(
      some.find("prepared sample s.json: 1 of 2 particles have a particle_id (expected all or "
                "none)"),
      std::string::npos)
      << some;
  const std::string order = error_of([&] {
    parse_prepared_sample(replaced(pieces, "\"particle_id\":0,\"vertices\":[[0.01",
                                   "\"particle_id\":2,\"vertices\":[[0.01"),
                          "s.json");
  });
  EXPECT_NE(order.find("particle 1: particle_id 2 after 0"), std::string::npos) << order;
}

TEST(CheckpointReader, StepsOfTenToTheTwentyAreAnErrorNotUndefinedBehaviour) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("fracture_checkpoint_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  // fuzz/regressions/checkpoint/steps_1e20.json
  std::ofstream(dir / "checkpoint.json")
      << R"({"frame_times":[0.0],"state_hash":"-1","steps":1e20})";
  const std::string message = error_of([&] { read_oedometer_checkpoint(dir); });
  EXPECT_NE(message.find("checkpoint.json is malformed: key 'steps': expected an integer"),
            std::string::npos)
      << message;
  std::ofstream(dir / "checkpoint.json")
      << R"({"frame_times":[0.0, 0.1],"state_hash":"12345","steps":200})";
  const OedometerCheckpoint c = read_oedometer_checkpoint(dir);
  EXPECT_EQ(c.steps, 200);
  EXPECT_EQ(c.state_hash, 12345u);
  EXPECT_EQ(c.frame_times.size(), 2u);
  EXPECT_FALSE(c.cost_recorded); // written before the cost record existed
  std::filesystem::remove_all(dir);
}

// The cost of the earlier processes (checkpoint.json "cost"): read as written, and a value that
// is not a count of seconds is an error naming the key, not a negative cost carried on.
TEST(CheckpointReader, TheCostRecordIsReadAndAValueThatIsNoDurationIsAnError) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("fracture_checkpoint_cost_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string head = R"({"frame_times":[0.0],"state_hash":"12345","steps":200,"cost":)";
  std::ofstream(dir / "checkpoint.json")
      << head << R"({"wall_s":12.5,"cpu_s":10.25,"processes":3,"complete":false}})";
  const OedometerCheckpoint c = read_oedometer_checkpoint(dir);
  EXPECT_TRUE(c.cost_recorded);
  EXPECT_FALSE(c.cost_complete);
  EXPECT_EQ(c.cost_wall_s, 12.5);
  EXPECT_EQ(c.cost_cpu_s, 10.25);
  EXPECT_EQ(c.cost_processes, 3);
  for (const auto& [cost, expected] :
       {std::pair{R"({"wall_s":-1,"cpu_s":1,"processes":1,"complete":true})",
                  "cost.wall_s = -1, expected a non-negative number of seconds"},
        std::pair{R"({"wall_s":1,"cpu_s":"x","processes":1,"complete":true})",
                  R"(cost.cpu_s = "x", expected a non-negative number of seconds)"},
        std::pair{R"({"wall_s":1,"cpu_s":1,"processes":1,"complete":1})",
                  "cost.complete = 1, expected true or false"},
        std::pair{R"({"wall_s":1,"cpu_s":1,"processes":-2,"complete":true})", "cost.processes"}}) {
    std::ofstream(dir / "checkpoint.json") << head << cost << "}";
    const std::string message = error_of([&] { read_oedometer_checkpoint(dir); });
    EXPECT_NE(message.find("checkpoint.json is malformed"), std::string::npos) << message;
    EXPECT_NE(message.find(expected), std::string::npos) << message;
  }
  std::filesystem::remove_all(dir);
}

} // namespace
} // namespace fracture::pipeline
