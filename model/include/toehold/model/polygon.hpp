// Planar geometry of support polygons (overhead view, world x-y), with
// fixed-size storage so a control tick never allocates: convex hull,
// containment, projection, depth inside and where a line or ray leaves a
// convex polygon. Shared by the controller (CoP distribution, friction
// levers) and the planner (what the CoP can drive).
#pragma once

#include <Eigen/Core>
#include <array>

namespace toehold::model {

using Vec2 = Eigen::Vector2d;

// Up to 8 points: two feet of four contact points.
struct Polygon {
  std::array<Vec2, 8> v{};
  int n = 0;
  void Add(const Vec2& p) { v[static_cast<size_t>(n++)] = p; }
  const Vec2& operator[](int i) const { return v[static_cast<size_t>(i)]; }
};

// (a - o) x (b - o): positive when o, a, b turn counter-clockwise.
double Cross(const Vec2& o, const Vec2& a, const Vec2& b);
Vec2 ClosestOnSegment(const Vec2& a, const Vec2& b, const Vec2& p);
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
// Parameter range [t0, t1] of the line o + t d inside the convex hull (a
// point, a segment or a counter-clockwise polygon); false if it misses.
bool ClipLine(const Polygon& hull, const Vec2& o, const Vec2& d, double& t0, double& t1);
// How far the ray p + t d (t >= 0, |d| = 1 for a distance) runs inside the
// convex hull before it leaves it; 0 when p is outside or the hull has no
// area (a segment or a point).
double ExitAlong(const Polygon& hull, const Vec2& p, const Vec2& d);

}  // namespace toehold::model
