// ORCA half-planes and the linear programs that choose a velocity from them, on hand cases.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "hmr/world/orca.hpp"

namespace hmr::world::orca {
namespace {

// The half-plane n·v ≥ b, as a Line.
Line at_least(const Eigen::Vector2d& n, double b) {
  const Eigen::Vector2d unit = n.normalized();
  Line line;
  line.point = unit * (b / n.norm());
  line.direction = Eigen::Vector2d(unit.y(), -unit.x());
  return line;
}

void expect_near(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x(), b.x(), tol) << a.transpose() << " vs " << b.transpose();
  EXPECT_NEAR(a.y(), b.y(), tol) << a.transpose() << " vs " << b.transpose();
}

TEST(WorldOrcaLp, NoLinesKeepsThePreferredVelocityInsideTheDisc) {
  expect_near(solve({}, 0, 2.0, {1.0, 1.0}).velocity, {1.0, 1.0});
  expect_near(solve({}, 0, 2.0, {3.0, 4.0}).velocity, {1.2, 1.6});  // clipped to radius 2
}

TEST(WorldOrcaLp, OneLineProjectsOntoIt) {
  const std::vector<Line> lines{at_least({1, 0}, 1.0)};  // v.x ≥ 1
  EXPECT_GT(violation(lines[0], {0.0, 0.0}), 0.0);
  EXPECT_LE(violation(lines[0], {1.5, 0.0}), 0.0);
  const Solution s = solve(lines, 0, 5.0, {0.0, 2.0});
  EXPECT_TRUE(s.feasible);
  expect_near(s.velocity, {1.0, 2.0});
  // Inside already: unchanged.
  expect_near(solve(lines, 0, 5.0, {3.0, -1.0}).velocity, {3.0, -1.0});
}

TEST(WorldOrcaLp, TwoLinesMeetAtTheCorner) {
  // v.x ≥ 1 and v.x + v.y ≤ 1 (i.e. −v.x − v.y ≥ −1): from (2, 2) the nearest point is (1, 0).
  const std::vector<Line> lines{at_least({1, 0}, 1.0), at_least({-1, -1}, -1.0)};
  const Solution s = solve(lines, 0, 5.0, {2.0, 2.0});
  EXPECT_TRUE(s.feasible);
  expect_near(s.velocity, {1.0, 0.0});
  // Order of the lines does not matter.
  expect_near(solve({lines[1], lines[0]}, 0, 5.0, {2.0, 2.0}).velocity, {1.0, 0.0});
}

TEST(WorldOrcaLp, LineOnlyPartlyInsideTheDisc) {
  // v.y ≥ 1.2 within radius 2 from (3, 0): the LP optimises on the chord, ending at the disc.
  const Solution s = solve({at_least({0, 1}, 1.2)}, 0, 2.0, {3.0, 0.0});
  EXPECT_TRUE(s.feasible);
  expect_near(s.velocity, {1.6, 1.2});
}

TEST(WorldOrcaLp, InfeasibleSoftLinesShareTheViolation) {
  // v.x ≥ 1 and v.x ≤ −1 cannot both hold: the 3-D program minimises the larger violation,
  // which is 1 at v.x = 0.
  const std::vector<Line> lines{at_least({1, 0}, 1.0), at_least({-1, 0}, 1.0)};
  const Solution s = solve(lines, 0, 5.0, {0.3, 0.4});
  EXPECT_FALSE(s.feasible);
  EXPECT_NEAR(s.velocity.x(), 0.0, 1e-9);
  EXPECT_NEAR(violation(lines[0], s.velocity), 1.0, 1e-9);
  EXPECT_NEAR(violation(lines[1], s.velocity), 1.0, 1e-9);
}

TEST(WorldOrcaLp, HardLinesAreNeverRelaxed) {
  // Hard v.x ≥ 1, soft v.x ≤ −1: the hard one holds, the soft one takes all the violation.
  const std::vector<Line> lines{at_least({1, 0}, 1.0), at_least({-1, 0}, 1.0)};
  const Solution s = solve(lines, 1, 5.0, {0.0, 0.0});
  EXPECT_FALSE(s.feasible);
  EXPECT_LE(violation(lines[0], s.velocity), 1e-9);
  EXPECT_NEAR(s.velocity.x(), 1.0, 1e-9);
}

TEST(WorldOrcaLp, ALineOutsideTheDiscIsApproachedAsNearAsTheDiscAllows) {
  // v.x ≥ 3 with speeds up to 2: the least violation is at (2, 0).
  const Solution s = solve({at_least({1, 0}, 3.0)}, 0, 2.0, {0.0, 1.0});
  EXPECT_FALSE(s.feasible);
  expect_near(s.velocity, {2.0, 0.0});
}

TEST(WorldOrcaLp, ThreeLinesTriangle) {
  // A triangle x ≥ 0, y ≥ 0, x + y ≤ 1; from (2, 2) the nearest point is (0.5, 0.5), from
  // (−1, −1) the corner (0, 0), from (3, −1) the corner (1, 0).
  const std::vector<Line> lines{at_least({1, 0}, 0.0), at_least({0, 1}, 0.0), at_least({-1, -1}, -1.0)};
  expect_near(solve(lines, 0, 10.0, {2.0, 2.0}).velocity, {0.5, 0.5});
  expect_near(solve(lines, 0, 10.0, {-1.0, -1.0}).velocity, {0.0, 0.0});
  expect_near(solve(lines, 0, 10.0, {3.0, -1.0}).velocity, {1.0, 0.0});
}

TEST(WorldOrcaAgents, HeadOnLineByHand) {
  // A at 0 moving +x at 1 m/s, B at (4, 0) coming back at 1 m/s, radii adding up to 1, τ = 2 s:
  // they would touch after 1.5 s. w = v_rel − p_rel/τ = 0 lies on neither side, so the right leg
  // is used: direction −(4·√15, −4)/16, and A's velocity must change by half of u.
  const Line a = agent_line({0, 0}, {1, 0}, {4, 0}, {-1, 0}, 1.0, 2.0, 0.05);
  const double leg = std::sqrt(15.0);
  const Eigen::Vector2d dir = -Eigen::Vector2d(4.0 * leg, -4.0) / 16.0;
  expect_near(a.direction, dir);
  const Eigen::Vector2d rel_v(2.0, 0.0);
  const Eigen::Vector2d u = rel_v.dot(dir) * dir - rel_v;
  expect_near(a.point, Eigen::Vector2d(1.0, 0.0) + 0.5 * u);
  EXPECT_GT(violation(a, {1.0, 0.0}), 0.0);  // the current velocity collides
  // B's line is the mirror image: together they make them pass on the same side.
  const Line b = agent_line({4, 0}, {-1, 0}, {0, 0}, {1, 0}, 1.0, 2.0, 0.05);
  expect_near(b.point, Eigen::Vector2d(-1.0, 0.0) - 0.5 * u);
}

TEST(WorldOrcaAgents, FarApartAndSlowLeavesEverySmallVelocity) {
  const Line a = agent_line({0, 0}, {0, 0}, {10, 0}, {0, 0}, 1.0, 2.0, 0.05);
  EXPECT_LE(violation(a, {0.0, 0.0}), 0.0);
  EXPECT_LE(violation(a, {1.0, 0.0}), 0.0);
  EXPECT_LE(violation(a, {0.0, 3.0}), 0.0);
}

TEST(WorldOrcaAgents, OverlappingBodiesArePushedApartWithinOneStep) {
  // Centres 0.5 apart with radii adding to 1: A must move away from B.
  const Line a = agent_line({0, 0}, {0, 0}, {0.5, 0}, {0, 0}, 1.0, 2.0, 0.1);
  EXPECT_GT(violation(a, {0.0, 0.0}), 0.0);
  EXPECT_LE(violation(a, {-3.0, 0.0}), 0.0);
  EXPECT_GT(violation(a, {0.5, 0.0}), 0.0);
}

TEST(WorldOrcaAgents, VelocitiesInBothHalfPlanesNeverCollideWithinTheHorizon) {
  // ORCA's guarantee: any pair of velocities in the two robots' half-planes keeps them apart for
  // τ. Checked on random situations and random permitted velocities.
  std::mt19937_64 rng(7);
  const auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  };
  const double tau = 2.0, r = 0.8;
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector2d pa(uniform(-3, 3), uniform(-3, 3)), pb(uniform(-3, 3), uniform(-3, 3));
    if ((pa - pb).norm() <= r) continue;
    const Eigen::Vector2d va(uniform(-1.5, 1.5), uniform(-1.5, 1.5)), vb(uniform(-1.5, 1.5), uniform(-1.5, 1.5));
    const Line la = agent_line(pa, va, pb, vb, r, tau, 0.05);
    const Line lb = agent_line(pb, vb, pa, va, r, tau, 0.05);
    for (int k = 0; k < 10; ++k) {
      const Eigen::Vector2d a(uniform(-2, 2), uniform(-2, 2)), b(uniform(-2, 2), uniform(-2, 2));
      if (violation(la, a) > 0.0 || violation(lb, b) > 0.0) continue;
      // Closest approach of pa + a·t and pb + b·t over [0, τ].
      const Eigen::Vector2d dp = pb - pa, dv = b - a;
      const double t = dv.squaredNorm() > 0 ? std::clamp(-dp.dot(dv) / dv.squaredNorm(), 0.0, tau) : 0.0;
      EXPECT_GE((dp + t * dv).norm(), r - 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000);
}

TEST(WorldOrcaObstacles, WallLineBoundsTheApproachSpeed) {
  // Wall point 1 m ahead along +x, radius 0.4, horizon 1 s: approach at most 0.6 m/s.
  const Line line = obstacle_line({0, 0}, {1, 0}, 0.4, 1.0);
  EXPECT_LE(violation(line, {0.6, 5.0}), 1e-12);
  EXPECT_GT(violation(line, {0.61, 0.0}), 0.0);
  EXPECT_LE(violation(line, {0.0, 0.0}), 0.0);
  EXPECT_LE(violation(line, {-2.0, 0.0}), 0.0);
  // Closer than the radius: only moving away or along.
  const Line inside = obstacle_line({0, 0}, {0.3, 0}, 0.4, 1.0);
  EXPECT_LE(violation(inside, {0.0, 1.0}), 0.0);
  EXPECT_GT(violation(inside, {0.01, 0.0}), 0.0);
}

}  // namespace
}  // namespace hmr::world::orca
