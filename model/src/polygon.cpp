#include "toehold/model/polygon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace toehold::model {

double Cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

Vec2 ClosestOnSegment(const Vec2& a, const Vec2& b, const Vec2& p) {
  const Vec2 ab = b - a;
  const double L2 = ab.squaredNorm();
  if (L2 <= 0) return a;
  const double t = std::clamp((p - a).dot(ab) / L2, 0.0, 1.0);
  return a + t * ab;
}

bool ClipLine(const Polygon& hull, const Vec2& o, const Vec2& d, double& t0, double& t1) {
  if (hull.n == 1) {
    const double t = (hull[0] - o).dot(d) / d.squaredNorm();
    t0 = t1 = t;
    return (o + t * d - hull[0]).norm() < 1e-9;
  }
  if (hull.n == 2) {
    // Intersection of the line with the segment (a point), or the segment when collinear.
    const Vec2 a = hull[0], b = hull[1];
    const Vec2 e = b - a;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-12) {
      if (std::abs(Cross(o, o + d, a)) > 1e-9) return false;
      const double ta = (a - o).dot(d) / d.squaredNorm(), tb = (b - o).dot(d) / d.squaredNorm();
      t0 = std::min(ta, tb);
      t1 = std::max(ta, tb);
      return true;
    }
    const Vec2 ao = a - o;
    const double t = (ao.x() * e.y() - ao.y() * e.x()) / den;
    const double s = (ao.x() * d.y() - ao.y() * d.x()) / den;
    if (s < -1e-9 || s > 1 + 1e-9) return false;
    t0 = t1 = t;
    return true;
  }
  // Cyrus-Beck against each edge's inner half-plane (hull is counter-clockwise).
  t0 = -std::numeric_limits<double>::infinity();
  t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < hull.n; ++i) {
    const Vec2 a = hull[i], b = hull[(i + 1) % hull.n];
    const Vec2 e = b - a;
    const Vec2 inward(-e.y(), e.x());  // left of a CCW edge is inside
    const double num = inward.dot(a - o), den = inward.dot(d);
    if (std::abs(den) < 1e-15) {
      if (num > 1e-12) return false;  // parallel and outside
      continue;
    }
    const double t = num / den;
    if (den > 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 > t1 + 1e-12) return false;
  }
  return true;
}

Polygon ConvexHull(const Polygon& points) {
  Polygon sorted = points;
  std::sort(sorted.v.begin(), sorted.v.begin() + sorted.n,
            [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  // Drop exact duplicates.
  Polygon p;
  for (int i = 0; i < sorted.n; ++i)
    if (p.n == 0 || (sorted[i] - p[p.n - 1]).norm() > 1e-12) p.Add(sorted[i]);
  if (p.n <= 2) return p;
  std::array<Vec2, 17> h{};
  int k = 0;
  for (int i = 0; i < p.n; ++i) {
    while (k >= 2 && Cross(h[static_cast<size_t>(k - 2)], h[static_cast<size_t>(k - 1)], p[i]) <= 0) --k;
    h[static_cast<size_t>(k++)] = p[i];
  }
  for (int i = p.n - 2, lower = k + 1; i >= 0; --i) {
    while (k >= lower && Cross(h[static_cast<size_t>(k - 2)], h[static_cast<size_t>(k - 1)], p[i]) <= 0) --k;
    h[static_cast<size_t>(k++)] = p[i];
  }
  Polygon hull;
  for (int i = 0; i < k - 1 && hull.n < 8; ++i) hull.Add(h[static_cast<size_t>(i)]);
  if (hull.n < 3) {  // all collinear: keep the two extremes
    Polygon seg;
    seg.Add(p[0]);
    seg.Add(p[p.n - 1]);
    return seg;
  }
  return hull;
}

bool Contains(const Polygon& hull, const Vec2& p, double tolerance) {
  if (hull.n < 3) return hull.n > 0 && (Project(hull, p) - p).norm() <= tolerance;
  for (int i = 0; i < hull.n; ++i)
    if (Cross(hull[i], hull[(i + 1) % hull.n], p) < -tolerance) return false;
  return true;
}

Vec2 Project(const Polygon& hull, const Vec2& p) {
  if (hull.n == 0) return p;
  if (hull.n == 1) return hull[0];
  if (hull.n == 2) return ClosestOnSegment(hull[0], hull[1], p);
  if (Contains(hull, p)) return p;
  Vec2 best = hull[0];
  double best_d = INFINITY;
  for (int i = 0; i < hull.n; ++i) {
    const Vec2 c = ClosestOnSegment(hull[i], hull[(i + 1) % hull.n], p);
    const double dist = (c - p).squaredNorm();
    if (dist < best_d) {
      best_d = dist;
      best = c;
    }
  }
  return best;
}

double DepthInside(const Polygon& hull, const Vec2& p) {
  if (hull.n < 2) return 0.0;
  if (hull.n == 2) {
    const Vec2 d = hull[1] - hull[0];
    const double len = d.norm();
    if (len <= 0) return 0.0;
    const double s = (p - hull[0]).dot(d) / len;
    return std::max(0.0, std::min(s, len - s));
  }
  if (!Contains(hull, p)) return 0.0;
  double depth = INFINITY;
  for (int i = 0; i < hull.n; ++i)
    depth = std::min(depth, (ClosestOnSegment(hull[i], hull[(i + 1) % hull.n], p) - p).norm());
  return depth;
}

double ExitAlong(const Polygon& hull, const Vec2& p, const Vec2& d) {
  double t0 = 0, t1 = 0;
  if (hull.n < 3 || !Contains(hull, p) || !ClipLine(hull, p, d, t0, t1)) return 0.0;
  return std::max(t1, 0.0);
}

}  // namespace toehold::model
