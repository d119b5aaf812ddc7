// The velocity form of an exported contact problem (/fracture_rows, output/fclib_file.hpp;
// pipeline/contact_problem_file.hpp): a step of a small pile written, read back, its rows
// rebuilt bit for bit, its stored answer judged by the same residual as in the world, and the
// step solved again by NLGS from the rebuilt start to the same residual.
#include "fracture/pipeline/contact_problem_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <tuple>

#include "child_process.hpp"
#include "fracture/output/fclib_file.hpp"
#include "fracture/output/hdf5_image.hpp"
#include "fracture/solver/contact/contact_residual.hpp"
#include "fracture/solver/worlds/particle_world.hpp"
#include "solver/contact_problems.hpp"

namespace fracture::pipeline {
namespace {

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "fracture_test_fclib_rows";
  std::filesystem::create_directories(dir);
  return dir / name;
}

// 40 polygons settled for 150 steps (well under a second), friction 0.5.
const solver::World& pile() {
  static const solver::World world = solver::testing::settled_pile(40, 5, 0.5, 150);
  return world;
}

TEST(FclibRows, StepRebuildsExactlyAndSolvesAgainToTheSameResidual) {
  const solver::World& world = pile();
  const solver::LocalProblem lp = world.last_local_problem();
  ASSERT_GT(lp.contacts, 10u);
  const auto path = scratch("pile.hdf5");
  output::write_fclib_local(path, fclib_of(lp));
  const output::FclibLocal back = output::read_fclib_local(path);
  ASSERT_TRUE(back.rows.has_value());
  EXPECT_EQ(back.rows->rows(), lp.rows.size());
  EXPECT_EQ(back.rows->bodies(), world.body_count());

  const RowProblem p = row_problem(back, path);
  ASSERT_EQ(p.rows.size(), world.rows().size());
  for (std::size_t k = 0; k < p.rows.size(); ++k) {
    const solver::ConstraintRow &a = p.rows[k], &b = world.rows()[k];
    EXPECT_EQ(a.body_a, b.body_a);
    EXPECT_EQ(a.body_b, b.body_b);
    EXPECT_EQ(a.normal.x, b.normal.x);
    EXPECT_EQ(a.rb_t, b.rb_t);
    EXPECT_EQ(a.w_nt, b.w_nt);
    EXPECT_EQ(a.inv_tt, b.inv_tt);
    EXPECT_EQ(a.bias_n, b.bias_n);
    EXPECT_EQ(a.friction, b.friction);
    EXPECT_EQ(a.impulse_n, lp.row_start[k].x) << "rows start at the step's warm start";
    EXPECT_EQ(p.solution[k].x, b.impulse_n);
    EXPECT_EQ(p.solution[k].y, b.impulse_t);
  }

  // The stored answer, at v = v_free + M^-1 H r, is the world's own state.
  const solver::testing::ContactProblem here = solver::testing::problem_of(world);
  const double world_residual = solver::contact_residual(here.rows, here.v).relative;
  const RowProblem answer = at_solution(p);
  for (std::size_t b = 0; b < here.v.size(); ++b) {
    EXPECT_NEAR(answer.v[b].vx, here.v[b].vx, 1e-12);
    EXPECT_NEAR(answer.v[b].w, here.v[b].w, 1e-10);
  }
  EXPECT_NEAR(solver::contact_residual(answer.rows, answer.v).relative, world_residual,
              1e-6 * world_residual + 1e-14);

  // The same NLGS from the rebuilt start: the same residual (up to rounding in v_free).
  RowProblem again = p;
  solver::NlgsOptions o; // settled_pile's own settings
  o.max_iterations = 200;
  o.tolerance = 1e-5;
  solver::solve_nlgs(again.rows, again.v, again.inv, o);
  EXPECT_NEAR(solver::contact_residual(again.rows, again.v).relative, world_residual,
              1e-3 * world_residual);
}

TEST(FclibRows, AFileWithoutRowsIsRefusedByName) {
  const solver::LocalProblem lp = pile().last_local_problem();
  output::FclibLocal f = fclib_of(lp);
  f.rows.reset();
  const auto path = scratch("local_only.hdf5");
  output::write_fclib_local(path, f);
  const output::FclibLocal back = output::read_fclib_local(path);
  EXPECT_FALSE(back.rows.has_value());
  try {
    row_problem(back, path);
    FAIL() << "no /fracture_rows: refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("/fracture_rows"), std::string::npos) << e.what();
  }
}

TEST(FclibRows, InconsistentRowsAreRefusedAndLeaveNoFile) {
  output::FclibLocal f = fclib_of(pile().last_local_problem());
  f.rows->body_b[0] = 100000; // no such body
  const auto path = scratch("bad_rows.hdf5");
  std::filesystem::remove(path);
  EXPECT_THROW(output::write_fclib_local(path, f), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(path));
  f = fclib_of(pile().last_local_problem());
  f.rows->row[3].pop_back();
  try {
    output::write_fclib_local(path, f);
    FAIL() << "a short field: refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ra_t"), std::string::npos) << e.what();
  }
}

// Rows that do not fit the bodies (as after a fragment re-split following the solve) give no
// velocity form, and the file no /fracture_rows, rather than a wrong one.
TEST(FclibRows, RowsThatDoNotFitTheBodiesAreLeftOut) {
  const solver::testing::ContactProblem here = solver::testing::problem_of(pile());
  std::vector<solver::InverseMass> inv = here.inv;
  for (solver::InverseMass& m : inv) m.mass *= 2.0;
  const solver::LocalProblem lp = solver::local_problem(here.rows, 0, here.v, inv);
  EXPECT_TRUE(lp.rows.empty());
  EXPECT_NE(lp.velocity_form_missing.find("W_nn"), std::string::npos) << lp.velocity_form_missing;
  EXPECT_FALSE(fclib_of(lp).rows.has_value());
  EXPECT_TRUE(pile().last_local_problem().velocity_form_missing.empty());
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `fracture contact-solve` end to end: JSON with the residual it reached, and a named refusal
// (exit 1) of a file without /fracture_rows.
TEST(FclibRows, ContactSolveCommandReportsAndRefusesByName) {
  const auto good = scratch("cli_pile.hdf5");
  output::write_fclib_local(good, fclib_of(pile().last_local_problem()));
  const auto log = scratch("cli.log"), err = scratch("cli.err");
  for (const char* solver : {"nlgs", "newton"}) {
    const auto r = detail::run_process({FRACTURE_EXE, "contact-solve", good.string(), "--solver",
                                        solver, "--max-iterations", "50", "--json"},
                                       log, err);
    ASSERT_TRUE(r.ok()) << r.describe() << ": " << slurp(err);
    const auto j = nlohmann::json::parse(slurp(log));
    EXPECT_EQ(j["solver"], solver);
    EXPECT_GT(j["contacts"].get<int>(), 10);
    EXPECT_LT(j["residual"].get<double>(), j["start_residual"].get<double>());
    EXPECT_GE(j["time_s"].get<double>(), 0.0);
    EXPECT_GE(j["points"].size(), 2u);
    // What the answer leaves undone: the worst rows, sorted, each within the whole residual.
    const nlohmann::json& a = j["answer"];
    EXPECT_GE(a["fastest_approach_m_s"].get<double>(), 0.0);
    EXPECT_LE(a["approaching_contacts"].get<int>(), j["contacts"].get<int>());
    ASSERT_EQ(a["worst_rows"].size(), 5u);
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_LE(a["worst_rows"][k]["residual"].get<double>(), j["residual"].get<double>() + 1e-15);
      if (k > 0) {
        EXPECT_LE(a["worst_rows"][k]["residual"].get<double>(),
                  a["worst_rows"][k - 1]["residual"].get<double>());
      }
    }
    EXPECT_GE(a["worst_rows_share"].get<double>(), 0.0);
    EXPECT_LE(a["worst_rows_share"].get<double>(), 1.0 + 1e-12);
    // Every contact is open, on its cone's edge or inside it; the pile has all three.
    const int open = a["contacts_open"], edge = a["contacts_on_cone_edge"],
              inside = a["contacts_inside_cone"];
    EXPECT_EQ(open + edge + inside, j["rows"].get<int>() - j["joint_rows"].get<int>());
    EXPECT_GT(open, 0);
    EXPECT_GT(inside, 0);
    // Without skipping, NLGS updates every row on every sweep.
    if (std::string(solver) == "nlgs") {
      EXPECT_EQ(j["row_visits"].get<std::uint64_t>(),
                j["iterations"].get<std::uint64_t>() * j["rows"].get<std::uint64_t>());
    }
  }
  {
    // Skipping, it updates fewer: the pile's open rows between the chunks' checks.
    const auto r = detail::run_process({FRACTURE_EXE, "contact-solve", good.string(),
                                        "--max-iterations", "50", "--skip-open-rows", "--json"},
                                       log, err);
    ASSERT_TRUE(r.ok()) << r.describe() << ": " << slurp(err);
    const auto j = nlohmann::json::parse(slurp(log));
    EXPECT_GT(j["row_visits"].get<std::uint64_t>(), 0u);
    EXPECT_LT(j["row_visits"].get<std::uint64_t>(),
              j["iterations"].get<std::uint64_t>() * j["rows"].get<std::uint64_t>());
  }
  // Solved to 1e-10, no contact is left closing faster than a micrometre per second.
  const auto tight =
      detail::run_process({FRACTURE_EXE, "contact-solve", good.string(), "--tolerance", "1e-10",
                           "--max-iterations", "200000", "--json"},
                          log, err);
  ASSERT_TRUE(tight.ok()) << tight.describe() << ": " << slurp(err);
  const auto t = nlohmann::json::parse(slurp(log));
  ASSERT_TRUE(t["converged"].get<bool>()) << t["residual"];
  EXPECT_LT(t["answer"]["fastest_approach_m_s"].get<double>(), 1e-6);
  output::FclibLocal f = fclib_of(pile().last_local_problem());
  f.rows.reset();
  const auto bare = scratch("cli_bare.hdf5");
  output::write_fclib_local(bare, f);
  const auto r = detail::run_process({FRACTURE_EXE, "contact-solve", bare.string()}, log, err);
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  EXPECT_NE(slurp(err).find(bare.string()), std::string::npos) << slurp(err);
  EXPECT_NE(slurp(err).find("/fracture_rows"), std::string::npos) << slurp(err);
  const auto bad = detail::run_process(
      {FRACTURE_EXE, "contact-solve", good.string(), "--solver", "lemke"}, log, err);
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(slurp(err).find("--solver"), std::string::npos) << slurp(err);
  const auto bad_acceleration = detail::run_process(
      {FRACTURE_EXE, "contact-solve", good.string(), "--acceleration", "cg"}, log, err);
  EXPECT_EQ(bad_acceleration.exit_code, 1) << bad_acceleration.describe();
  EXPECT_NE(slurp(err).find("--acceleration"), std::string::npos) << slurp(err);
  EXPECT_NE(slurp(err).find("'cg'"), std::string::npos) << slurp(err);
  const auto nncg =
      detail::run_process({FRACTURE_EXE, "contact-solve", good.string(), "--acceleration", "nncg",
                           "--max-iterations", "50", "--json"},
                          log, err);
  ASSERT_TRUE(nncg.ok()) << nncg.describe() << ": " << slurp(err);
  EXPECT_EQ(nlohmann::json::parse(slurp(log))["options"]["acceleration"], "nncg");
}

// The partitioned order (two body ranges swept side by side, then the rows joining them) from
// the command line: the same residual, bit for bit, on one and two threads, another method than
// the fixed order (a different residual after the same sweeps), and a bad thread count refused
// by name.
TEST(FclibRows, ContactSolvePartitionedOrderGivesTheSameBitsOnOneAndTwoThreads) {
  const auto file = scratch("cli_partitioned.hdf5");
  output::write_fclib_local(file, fclib_of(pile().last_local_problem()));
  const auto log = scratch("cli_partitioned.log"), err = scratch("cli_partitioned.err");
  const auto solve = [&](const std::string& order, const std::string& threads) {
    const auto r = detail::run_process({FRACTURE_EXE, "contact-solve", file.string(), "--order",
                                        order, "--threads", threads, "--tolerance", "1e-300",
                                        "--max-iterations", "40", "--json"},
                                       log, err);
    EXPECT_TRUE(r.ok()) << r.describe() << ": " << slurp(err);
    return nlohmann::json::parse(slurp(log));
  };
  const nlohmann::json one = solve("partitioned", "1");
  const nlohmann::json two = solve("partitioned", "2");
  const nlohmann::json fixed = solve("fixed", "1");
  EXPECT_EQ(one["options"]["threads"], 1);
  EXPECT_EQ(two["options"]["threads"], 2);
  EXPECT_EQ(one["iterations"], 40);
  EXPECT_EQ(one["residual"].get<double>(), two["residual"].get<double>());
  EXPECT_EQ(one["iterations"], two["iterations"]);
  EXPECT_NE(one["residual"].get<double>(), fixed["residual"].get<double>());
  EXPECT_LT(one["residual"].get<double>(), one["start_residual"].get<double>());
  const auto bad = detail::run_process(
      {FRACTURE_EXE, "contact-solve", file.string(), "--order", "partitioned", "--threads", "0"},
      log, err);
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(slurp(err).find("--threads"), std::string::npos) << slurp(err);
}

// The pile's exported step with one dataset edited (output/hdf5_image.hpp), as a file.
std::filesystem::path
edited_pile(const std::string& name,
            const std::function<void(std::vector<output::Hdf5Entry>&)>& edit) {
  std::vector<output::Hdf5Entry> e = output::fclib_entries(fclib_of(pile().last_local_problem()));
  edit(e);
  const auto path = scratch(name);
  std::ofstream(path, std::ios::binary) << output::hdf5_image(e);
  return path;
}

output::Hdf5Entry& entry(std::vector<output::Hdf5Entry>& e, const std::string& path) {
  for (output::Hdf5Entry& x : e) {
    if (x.path == path) return x;
  }
  throw std::logic_error("no entry " + path);
}

// Each hostile file that crashed `fracture contact-solve` (double free, SIGSEGV, "malloc():
// invalid size") or was solved with exit 0: exit 1, no signal, the file and dataset named.
TEST(FclibRows, ContactSolveRefusesEachHostileFileByName) {
  using Edit = std::function<void(std::vector<output::Hdf5Entry>&)>;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::tuple<std::string, Edit, std::string>> cases = {
      {"spacedim", [](auto& e) { entry(e, "/fclib_local/spacedim").integers = {3}; },
       "spacedim is 3"},
      {"w_sizes", [](auto& e) { entry(e, "/fclib_local/W/n").integers[0] += 2; }, "W is "},
      {"nzmax", [](auto& e) { entry(e, "/fclib_local/W/nzmax").integers[0] -= 5; },
       "/fclib_local/W/p: column pointer"},
      {"column_pointer", [](auto& e) { entry(e, "/fclib_local/W/p").integers[3] = 1 << 30; },
       "/fclib_local/W/p: column pointer 3"},
      {"long_guess", [](auto& e) { entry(e, "/guesses/1/r").reals.resize(100000, 0.0); },
       "/guesses/1/r has 100000 entries"},
      {"w_near_2_31",
       [](auto& e) {
         entry(e, "/fclib_local/W/m").integers = {2147483646};
         entry(e, "/fclib_local/W/n").integers = {2147483646};
       },
       "/fclib_local/W/p has"},
      {"nan_q", [nan](auto& e) { entry(e, "/fclib_local/vectors/q").reals[0] = nan; },
       "/fclib_local/vectors/q entry 0 is nan"},
      {"inf_bias", [](auto& e) { entry(e, "/fracture_rows/bias_n").reals[2] = 1.0 / 0.0; },
       "/fracture_rows/bias_n entry 2 is inf"},
      {"negative_friction", [](auto& e) { entry(e, "/fracture_rows/friction").reals[0] = -0.5; },
       "/fracture_rows/friction entry 0 is -0.500000 < 0"},
      {"negative_mass", [](auto& e) { entry(e, "/fracture_rows/inverse_mass").reals[1] = -1.0; },
       "/fracture_rows/inverse_mass entry 1"},
  };
  const auto log = scratch("hostile.log"), err = scratch("hostile.err");
  for (const auto& [name, edit, what] : cases) {
    const auto file = edited_pile("hostile_" + name + ".hdf5", edit);
    for (const char* solver : {"nlgs", "newton"}) {
      const auto r = detail::run_process(
          {FRACTURE_EXE, "contact-solve", file.string(), "--solver", solver, "--json"}, log, err);
      EXPECT_EQ(r.signal, 0) << name << ": " << r.describe();
      EXPECT_EQ(r.exit_code, 1) << name << ": " << r.describe() << ": " << slurp(err);
      EXPECT_NE(slurp(err).find(file.string()), std::string::npos) << name << ": " << slurp(err);
      EXPECT_NE(slurp(err).find(what), std::string::npos) << name << ": " << slurp(err);
      EXPECT_EQ(slurp(log), "") << name << ": no JSON for a refused file";
    }
  }
}

// `converged` says the named solver met the tolerance: not for a tolerance no solver meets,
// not when Newton fell back to NLGS, and not at friction 1e308 (where Newton reported
// converged at residual 0.24 against 1e-8).
TEST(FclibRows, ContactSolveSaysConvergedOnlyWhenTheSolverMetTheTolerance) {
  const auto good = scratch("converged_pile.hdf5");
  output::write_fclib_local(good, fclib_of(pile().last_local_problem()));
  const auto log = scratch("converged.log"), err = scratch("converged.err");
  const auto solve = [&](const std::filesystem::path& file, std::vector<std::string> extra) {
    std::vector<std::string> args = {FRACTURE_EXE, "contact-solve", file.string(), "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = detail::run_process(args, log, err);
    EXPECT_TRUE(r.ok()) << r.describe() << ": " << slurp(err);
    return nlohmann::json::parse(slurp(log));
  };
  for (const char* solver : {"nlgs", "newton"}) {
    const nlohmann::json met = solve(good, {"--solver", solver, "--tolerance", "1e-6"});
    EXPECT_TRUE(met["converged"].get<bool>()) << solver << ": " << met.dump();
    EXPECT_LE(met["residual"].get<double>(), 1e-6) << solver;
    const nlohmann::json unmet =
        solve(good, {"--solver", solver, "--tolerance", "1e-300", "--max-iterations", "4"});
    EXPECT_FALSE(unmet["converged"].get<bool>()) << solver << ": " << unmet.dump();
  }
  // One Newton iteration, then the NLGS fallback meets the tolerance: Newton did not.
  const nlohmann::json fell_back =
      solve(good, {"--solver", "newton", "--tolerance", "1e-5", "--max-iterations", "1"});
  EXPECT_TRUE(fell_back["fell_back"].get<bool>()) << fell_back.dump();
  EXPECT_LE(fell_back["residual"].get<double>(), 1e-5) << fell_back.dump();
  EXPECT_FALSE(fell_back["converged"].get<bool>()) << fell_back.dump();
  const auto high = edited_pile("friction_1e308.hdf5", [](auto& e) {
    for (double& mu : entry(e, "/fracture_rows/friction").reals) mu = 1e308;
    for (double& mu : entry(e, "/fclib_local/vectors/mu").reals) mu = 1e308;
  });
  for (const char* solver : {"nlgs", "newton"}) {
    const nlohmann::json j = solve(high, {"--solver", solver});
    ASSERT_TRUE(j["residual"].is_number()) << solver << ": " << j.dump();
    EXPECT_GT(j["residual"].get<double>(), 1e-8) << solver << ": " << j.dump();
    EXPECT_FALSE(j["converged"].get<bool>()) << solver << ": " << j.dump();
  }
}

} // namespace
} // namespace fracture::pipeline
