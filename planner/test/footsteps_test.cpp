// Footsteps from the stairs geometry and the swing trajectory through its waypoint.
#include "toehold/planner/footsteps.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace toehold::planner {
namespace {

TEST(Footsteps, OneStepPerStairWithTheToesJustPastEachNosing) {
  const StairsGeometry stairs{0.15, 0.35, 0.20, 10};
  const auto steps = StairFootsteps(stairs, 10, 0.20, 0.15);
  ASSERT_EQ(steps.size(), 10u);
  for (size_t j = 0; j < steps.size(); ++j) {
    const Footstep& f = steps[j];
    EXPECT_EQ(f.foot, j % 2 == 0 ? 1 : 0) << "right foot first, then alternating";
    EXPECT_NEAR(f.toe.z(), 0.35 * static_cast<double>(j + 1), 1e-12);
    // The toes stand on step j + 1, inside its tread; the heel hangs over the step below.
    const double nosing = 0.20 + 0.15 * static_cast<double>(j);
    EXPECT_GT(f.toe.x(), nosing);
    EXPECT_LT(f.toe.x(), nosing + 0.15);
    EXPECT_NEAR(f.sole.x(), f.toe.x() - 0.15, 1e-12);
    EXPECT_NEAR(std::abs(f.sole.y()), 0.10, 1e-12);
  }
  EXPECT_THROW(StairFootsteps(stairs, 11, 0.2, 0.15), std::invalid_argument);
}

TEST(Footsteps, ClosingStepsPutBothFeetFlatOnTheTopLanding) {
  const StairsGeometry stairs{0.25, 0.25, 0.20, 10};
  const auto climb = StairFootsteps(stairs, 10, 0.20, 0.15);
  const auto close = ClosingFootsteps(stairs, climb.back(), 0.15, 0.07);
  ASSERT_EQ(close.size(), 2u);
  const double top_nosing = 0.20 + 0.25 * 9, top = 0.25 * 10;
  EXPECT_EQ(close[0].foot, 1 - climb.back().foot) << "the trailing foot first, then the one on the top step";
  EXPECT_EQ(close[1].foot, climb.back().foot);
  for (const Footstep& f : close) {
    EXPECT_FALSE(f.toes_only);
    EXPECT_NEAR(f.sole.z(), top, 1e-12);
    EXPECT_NEAR(f.toe.z(), top, 1e-12);
    // The whole foot on the landing: the heel 2 cm past the top step's nosing.
    EXPECT_NEAR(f.sole.x() - 0.07, top_nosing + 0.02, 1e-12);
    EXPECT_NEAR(f.toe.x(), f.sole.x() + 0.15, 1e-12);
  }
  EXPECT_NEAR(close[0].sole.y(), -climb.back().sole.y(), 1e-12) << "side by side at the step width";
  EXPECT_NEAR(close[1].sole.y(), climb.back().sole.y(), 1e-12);
  EXPECT_THROW(ClosingFootsteps(stairs, climb.back(), 0.15, -0.07), std::invalid_argument);
}

TEST(Footsteps, FlatGroundStepsAlternate) {
  const auto steps = FlatFootsteps(4, 0.25, 0.2, 0.15);
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_NEAR(steps[3].sole.x(), 1.0, 1e-12);
  EXPECT_LT(steps[0].sole.y(), 0);
  EXPECT_GT(steps[1].sole.y(), 0);
}

// At rest at both ends, and velocity and acceleration the derivatives of position.
void ExpectRestingEndsAndConsistentDerivatives(const SwingTrajectory& s, const Eigen::Vector3d& p0,
                                               const Eigen::Vector3d& p1) {
  EXPECT_LT((s.Position(0) - p0).norm(), 1e-12);
  EXPECT_LT((s.Position(s.duration()) - p1).norm(), 1e-11);
  const double e = 1e-7;
  EXPECT_LT(s.Velocity(e).norm(), 1e-4);
  EXPECT_LT(s.Velocity(s.duration() - e).norm(), 1e-4);
  for (double u : {0.1, 0.45, 0.9}) {
    const double t = u * s.duration(), h = 1e-6;
    EXPECT_LT((s.Velocity(t) - (s.Position(t + h) - s.Position(t - h)) / (2 * h)).norm(), 1e-6);
    EXPECT_LT((s.Acceleration(t) - (s.Velocity(t + h) - s.Velocity(t - h)) / (2 * h)).norm(), 1e-4);
  }
}

TEST(SwingTrajectory, TwoWaypointsLiftThenReach) {
  // Step-over-step: over the middle step's edge first, then above the target.
  const Eigen::Vector3d p0(0.0, -0.1, 0.0), w1(0.05, -0.1, 0.30), w2(0.2, -0.1, 0.55), p1(0.25, -0.1, 0.5);
  const SwingTrajectory s(p0, {{1.0 / 3, w1}, {2.0 / 3, w2}}, p1, 0.45);
  EXPECT_LT((s.Position(0.15) - w1).norm(), 1e-12);
  EXPECT_LT((s.Position(0.30) - w2).norm(), 1e-12);
  ExpectRestingEndsAndConsistentDerivatives(s, p0, p1);
  EXPECT_THROW(SwingTrajectory(p0, {{1.0, w1}}, p1, 0.45), std::invalid_argument);
}

TEST(SwingTrajectory, StartsAndEndsAtRestAndPassesTheWaypoint) {
  const Eigen::Vector3d p0(0.0, -0.1, 0.0), w(0.2, -0.1, 0.5), p1(0.3, -0.1, 0.35);
  const SwingTrajectory s(p0, w, p1, 0.45);
  EXPECT_LT((s.Position(0.225) - w).norm(), 1e-12);
  ExpectRestingEndsAndConsistentDerivatives(s, p0, p1);
}

}  // namespace
}  // namespace toehold::planner
