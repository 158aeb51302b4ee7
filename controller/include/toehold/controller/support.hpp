// Planar geometry of the support polygon (overhead view, world x-y), with
// fixed-size storage so the control tick never allocates: convex hull,
// projection onto a polygon, and the foot-CoP construction of the paper's
// Fig. 3.
#pragma once

#include <Eigen/Core>
#include <array>

namespace toehold::controller {

using Vec2 = Eigen::Vector2d;

// Up to 8 points: two feet of four contact points.
struct Polygon {
  std::array<Vec2, 8> v{};
  int n = 0;
  void Add(const Vec2& p) { v[static_cast<size_t>(n++)] = p; }
  const Vec2& operator[](int i) const { return v[static_cast<size_t>(i)]; }
};

// Counter-clockwise convex hull (monotone chain). Degenerate inputs give a
// segment (2 points) or a point.
Polygon ConvexHull(const Polygon& points);
bool Contains(const Polygon& hull, const Vec2& p, double tolerance = 1e-12);
// The closest point of the (convex) hull to p; p itself when inside.
Vec2 Project(const Polygon& hull, const Vec2& p);
// How far p lies inside the (convex) hull: the distance to its nearest edge;
// for a segment (a toe line) the distance along it to its nearer end; 0 for
// a point or when p is outside. A CoP that far inside has at least that lever
// for friction against a torque about the normal.
double DepthInside(const Polygon& hull, const Vec2& p);

// The paper's Fig. 3 in double support: line L_CoP through the desired CoP
// and the intersection of the support-polygon edges L1, L2 that join the
// foot polygons; each foot's CoP is the centre of the piece of L_CoP inside
// that foot (or the desired CoP itself when it lies beyond that centre,
// towards the foot's outer edge); w from (18), least squares along the
// segment between the two CoPs. Foot polygons are convex hulls (4 points
// flat, 2 on the toes).
struct CopDistribution {
  Vec2 cop0 = Vec2::Zero(), cop1 = Vec2::Zero();
  double w = 0.5;   // eq. (12): share of foot 0
  bool ok = false;  // false: the construction failed (then w from the nearer foot)
};
CopDistribution DistributeCop(const Polygon& foot0, const Polygon& foot1, const Vec2& desired_cop);

}  // namespace toehold::controller
