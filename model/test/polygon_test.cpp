// Where a ray leaves a support polygon, against hand-computed distances.
#include "toehold/model/polygon.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace toehold::model {
namespace {

Polygon Hull(std::initializer_list<Vec2> points) {
  Polygon p;
  for (const Vec2& v : points) p.Add(v);
  return ConvexHull(p);
}

TEST(Polygon, ARayLeavesAConvexHullAtItsNearestEdgeAlongIt) {
  // Two feet side by side: 0.2 x 0.1 soles 0.2 apart, given in any order.
  const Polygon both = Hull(
      {{0.1, 0.15}, {-0.1, -0.05}, {0.1, -0.15}, {-0.1, 0.15}, {0.1, -0.05}, {-0.1, -0.15}, {0.1, 0.05}, {-0.1, 0.05}});
  ASSERT_EQ(both.n, 4);
  EXPECT_NEAR(ExitAlong(both, Vec2(0, 0), Vec2(-1, 0)), 0.1, 1e-12);
  EXPECT_NEAR(ExitAlong(both, Vec2(0.05, 0), Vec2(1, 0)), 0.05, 1e-12);
  EXPECT_NEAR(ExitAlong(both, Vec2(0, 0.1), Vec2(0, 1)), 0.05, 1e-12);
  // Diagonally from the centre: the x edge at t = 0.1 / cos 45 deg before the y edge at 0.15 / sin 45 deg.
  const Vec2 diag = Vec2(-1, -1).normalized();
  EXPECT_NEAR(ExitAlong(both, Vec2(0, 0), diag), 0.1 * std::sqrt(2.0), 1e-12);
  // On the edge, heading out: nothing left; outside: 0.
  EXPECT_NEAR(ExitAlong(both, Vec2(0.1, 0), Vec2(1, 0)), 0.0, 1e-12);
  EXPECT_EQ(ExitAlong(both, Vec2(0.2, 0), Vec2(-1, 0)), 0.0);
  // A triangle: from (0.1, 0.1) down the -y ray to the x axis edge at 0.1,
  // and along +x to the hypotenuse x + y = 1 at 0.8.
  const Polygon tri = Hull({{0, 0}, {1, 0}, {0, 1}});
  EXPECT_NEAR(ExitAlong(tri, Vec2(0.1, 0.1), Vec2(0, -1)), 0.1, 1e-12);
  EXPECT_NEAR(ExitAlong(tri, Vec2(0.1, 0.1), Vec2(1, 0)), 0.8, 1e-12);
}

TEST(Polygon, AHullWithoutAreaHasNoInsideToRunThrough) {
  // Two toe lines in a row (collinear points): a segment, no area.
  const Polygon line = Hull({{0, 0}, {0.1, 0}, {0.3, 0}, {0.4, 0}});
  ASSERT_EQ(line.n, 2);
  EXPECT_EQ(ExitAlong(line, Vec2(0.2, 0), Vec2(1, 0)), 0.0);
  EXPECT_EQ(ExitAlong(Hull({{0.2, 0}}), Vec2(0.2, 0), Vec2(1, 0)), 0.0);
}

}  // namespace
}  // namespace toehold::model
