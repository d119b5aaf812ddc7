// Opt-in speed paths of FragmentWorld against the same run without them, bit for bit: each path
// must leave the trajectory as it is (docs/scaling.md).
#include "fracture/solver/worlds/fragment_world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "solver/solver_fixtures.hpp"

namespace fracture::solver {
namespace {

using testing::fixed_box;
using testing::rectangle;

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// A brick grain: `rows` rows of `columns` bricks w x w (m), odd rows shifted by w / 2 and one
// brick shorter, glued along every shared edge, lower-left corner at `origin`; with one more
// brick on top of the last glued by a single interface (a bridge: a joint row under
// HingePolicy::joint, carried rigidly under HingePolicy::rigid).
void add_brick_grain(FragmentWorld& world, int columns, int rows, double w, Vec2 origin,
                     const law::Material& material) {
  struct Brick {
    std::uint32_t body;
    double x0, x1, y0;
    int row;
  };
  std::vector<Brick> bricks;
  const auto add = [&](double x0, double y0, int row) {
    BodyDef d;
    d.vertices = rectangle(x0, y0, x0 + w, y0 + w);
    bricks.push_back({world.add_body(d), x0, x0 + w, y0, row});
  };
  for (int j = 0; j < rows; ++j) {
    const double shift = (j % 2) * 0.5 * w;
    for (int i = 0; i < columns - (j % 2); ++i) add(origin.x + shift + i * w, origin.y + j * w, j);
  }
  const Brick last = bricks.back();
  add(last.x0, last.y0 + w, rows);
  const auto glue = [&](const Brick& a, const Brick& b, Vec2 point, Vec2 normal, double length) {
    InterfaceDef f;
    f.body_a = a.body;
    f.body_b = b.body;
    f.point = point;
    f.normal = normal;
    f.length = length;
    f.material = material;
    world.add_interface(f);
  };
  for (std::size_t a = 0; a < bricks.size(); ++a) {
    for (std::size_t b = a + 1; b < bricks.size(); ++b) {
      const Brick &p = bricks[a], &q = bricks[b];
      if (p.row == q.row && std::abs(p.x1 - q.x0) < 1e-12) {
        glue(p, q, {p.x1, p.y0 + 0.5 * w}, {1.0, 0.0}, w);
      } else if (q.row == p.row + 1) {
        const double lo = std::max(p.x0, q.x0), hi = std::min(p.x1, q.x1);
        if (hi - lo > 1e-12) glue(p, q, {0.5 * (lo + hi), p.y0 + w}, {0.0, 1.0}, hi - lo);
      }
    }
  }
}

// Six grains dropped into a box, glue as the oedometer's unbreakable deposit makes it (or as
// `glue` says).
void build_deposit(FragmentWorld& world, const law::Material* glue = nullptr) {
  law::Material unbreakable;
  unbreakable.sigma0 = 1e30; // Pa, as pipeline/src/oedometer_deposit.cpp
  unbreakable.eta = 1.0;
  if (glue) unbreakable = *glue;
  world.add_body(fixed_box(-0.01, -0.01, 0.07, 0.0));
  world.add_body(fixed_box(-0.01, 0.0, 0.0, 0.2));
  world.add_body(fixed_box(0.06, 0.0, 0.07, 0.2));
  for (int k = 0; k < 6; ++k) {
    const Vec2 origin{0.002 + 0.03 * (k % 2) + 0.003 * (k % 3), 0.001 + 0.022 * k};
    add_brick_grain(world, 3 + k % 2, 3, 0.006, origin, unbreakable);
  }
}

// Every body's pose and velocity, the same bits in a and b.
void expect_same_bodies(const FragmentWorld& a, const FragmentWorld& b, int step) {
  for (std::uint32_t k = 0; k < a.body_count(); ++k) {
    const Vec2 xa = a.position(k), xb = b.position(k), va = a.velocity(k), vb = b.velocity(k);
    ASSERT_TRUE(same_bits(xa.x, xb.x) && same_bits(xa.y, xb.y) &&
                same_bits(a.angle(k), b.angle(k)) && same_bits(va.x, vb.x) &&
                same_bits(va.y, vb.y) && same_bits(a.angular_velocity(k), b.angular_velocity(k)))
        << "body " << k << " parted at step " << step;
  }
}

// The glue forces of unbreakable glue cannot move the damage: skipping them
// (FragmentWorldOptions::skip_glue_forces, the oedometer deposit's setting) leaves every body's
// pose and velocity, the contacts and the interfaces' state the same bits, step after step.
TEST(FragmentWorld, SkippedGlueForcesOfUnbreakableGlueKeepTheTrajectory) {
  for (const HingePolicy hinges : {HingePolicy::joint, HingePolicy::rigid}) {
    FragmentWorldOptions computed;
    computed.hinges = hinges;
    computed.world.overlap_correction = 1.0; // the deposit's
    FragmentWorldOptions skipped = computed;
    skipped.skip_glue_forces = true;
    FragmentWorld a(computed), b(skipped);
    build_deposit(a);
    build_deposit(b);
    std::size_t contacts = 0, joints = 0;
    for (int s = 0; s < 500; ++s) {
      const FragmentStepReport ra = a.step(), rb = b.step();
      ASSERT_EQ(ra.contact_points, rb.contact_points) << "step " << s;
      ASSERT_EQ(ra.solve.iterations, rb.solve.iterations) << "step " << s;
      contacts = std::max(contacts, ra.contact_points);
      joints = std::max(joints, ra.interface_rows);
      expect_same_bodies(a, b, s);
      if (::testing::Test::HasFatalFailure()) return;
    }
    EXPECT_GT(contacts, 20u) << "the grains must land on each other";
    if (hinges == HingePolicy::joint) {
      EXPECT_GT(joints, 0u) << "no joint row was exercised";
    }
    ASSERT_EQ(a.interfaces().size(), b.interfaces().size());
    for (std::size_t k = 0; k < a.interfaces().size(); ++k) {
      const GluedInterface &ga = a.interfaces()[k], &gb = b.interfaces()[k];
      EXPECT_TRUE(ga.intact && gb.intact) << "interface " << k;
      EXPECT_TRUE(same_bits(ga.damage, gb.damage)) << "interface " << k;
    }
  }
}

// Regrouping only the fragments that fractures cut (FragmentWorldOptions::incremental_split,
// HingePolicy::rigid) gives the whole regrouping's fragments, numbering and state: weak grains
// dropped on each other and crushed by a falling block break into many pieces, cracks close,
// with both fracture policies and both crack rules; every step the same bits, the same
// fragments, the same state hash (interfaces, warm start).
TEST(FragmentWorld, IncrementalSplitIsTheWholeRegroupingBitForBit) {
  law::Material weak;
  weak.sigma0 = 2e4; // Pa: the grains break on landing and under the block
  weak.r = 0.5;
  weak.eta = 0.01; // s
  weak.mu = 0.5;
  for (const FracturePolicy policy : {FracturePolicy::defer, FracturePolicy::resolve}) {
    for (const CrackForces cracks : {CrackForces::coulomb, CrackForces::opening}) {
      FragmentWorldOptions whole;
      whole.hinges = HingePolicy::rigid;
      whole.fracture = policy;
      whole.cracks = cracks;
      whole.incremental_split = false;
      FragmentWorldOptions cut = whole;
      cut.incremental_split = true;
      FragmentWorld a(whole), b(cut);
      for (FragmentWorld* w : {&a, &b}) {
        build_deposit(*w, &weak);
        BodyDef block; // a heavy block dropped from above onto the grains
        block.vertices = rectangle(0.0005, 0.16, 0.0595, 0.18);
        block.density = 20000.0;
        w->add_body(block);
      }
      std::size_t broken = 0, most_fragments = 0;
      for (int s = 0; s < 600; ++s) {
        const FragmentStepReport ra = a.step(), rb = b.step();
        ASSERT_EQ(ra.broken_this_step, rb.broken_this_step) << "step " << s;
        ASSERT_EQ(ra.fragments, rb.fragments) << "step " << s;
        broken += ra.broken_this_step;
        most_fragments = std::max(most_fragments, ra.fragments);
        expect_same_bodies(a, b, s);
        if (::testing::Test::HasFatalFailure()) return;
        for (std::uint32_t k = 0; k < a.body_count(); ++k) {
          ASSERT_EQ(a.fragment_of(k), b.fragment_of(k)) << "body " << k << ", step " << s;
        }
        ASSERT_EQ(a.state_hash(), b.state_hash()) << "step " << s;
      }
      EXPECT_GT(broken, 20u) << "the grains must break";
      EXPECT_GT(most_fragments, 20u);
      EXPECT_GT(a.factorizations(), 10u);
      EXPECT_EQ(a.factorizations(), b.factorizations());
    }
  }
}

// A step of h done as two substeps (FragmentWorld::step(2)) is two steps of a world whose dt is
// h / 2, bit for bit: weak grains crushed by a falling block (fractures, splits, closed cracks,
// with both fracture policies), every body's pose and velocity and every interface's damage the
// same after each step, the clock at t + h. Out of [1, 64] substeps is refused.
TEST(FragmentWorld, TwoSubstepsAreTwoStepsOfHalfTheTimeStepBitForBit) {
  law::Material weak;
  weak.sigma0 = 2e4; // Pa
  weak.r = 0.5;
  weak.eta = 0.01; // s
  weak.mu = 0.5;
  for (const FracturePolicy policy : {FracturePolicy::defer, FracturePolicy::resolve}) {
    FragmentWorldOptions whole;
    whole.hinges = HingePolicy::rigid;
    whole.fracture = policy;
    whole.world.dt = 5e-4;
    FragmentWorldOptions half = whole;
    half.world.dt = 2.5e-4;
    FragmentWorld a(whole), b(half);
    for (FragmentWorld* w : {&a, &b}) {
      build_deposit(*w, &weak);
      BodyDef block;
      block.vertices = rectangle(0.0005, 0.16, 0.0595, 0.18);
      block.density = 20000.0;
      w->add_body(block);
    }
    std::size_t broken = 0;
    for (int s = 0; s < 300; ++s) {
      const FragmentStepReport ra = a.step(2);
      const FragmentStepReport rb1 = b.step();
      const FragmentStepReport rb2 = b.step();
      ASSERT_EQ(ra.substeps, 2);
      ASSERT_EQ(ra.broken_this_step, rb1.broken_this_step + rb2.broken_this_step) << "step " << s;
      ASSERT_EQ(ra.solve.iterations, rb1.solve.iterations + rb2.solve.iterations);
      ASSERT_EQ(ra.solve.row_visits, rb1.solve.row_visits + rb2.solve.row_visits);
      ASSERT_EQ(ra.profile.row_visits, rb1.profile.row_visits + rb2.profile.row_visits);
      ASSERT_EQ(ra.solve.converged, rb1.solve.converged && rb2.solve.converged);
      ASSERT_EQ(ra.fragments, rb2.fragments);
      broken += ra.broken_this_step;
      expect_same_bodies(a, b, s);
      if (::testing::Test::HasFatalFailure()) return;
      ASSERT_EQ(a.steps_done(), s + 1);
      ASSERT_NEAR(a.time(), (s + 1) * 5e-4, 1e-15);
      ASSERT_NEAR(a.time(), b.time(), 1e-15);
    }
    for (std::size_t k = 0; k < a.interfaces().size(); ++k) {
      EXPECT_TRUE(same_bits(a.interfaces()[k].damage, b.interfaces()[k].damage)) << k;
    }
    EXPECT_GT(broken, 20u) << "the grains must break";
    const std::vector<ContactPoint> ca = a.contacts(), cb = b.contacts();
    ASSERT_EQ(ca.size(), cb.size());
    for (std::size_t k = 0; k < ca.size(); ++k) {
      EXPECT_TRUE(same_bits(ca[k].normal_force, cb[k].normal_force))
          << "forces of the last substep";
    }
  }
  FragmentWorld w{FragmentWorldOptions{}};
  EXPECT_THROW(w.step(0), std::invalid_argument);
  EXPECT_THROW(w.step(65), std::invalid_argument);
}

} // namespace
} // namespace fracture::solver
