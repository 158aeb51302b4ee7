#include "toehold/controller/support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace toehold::controller {

namespace {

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

// Parameter range [t0, t1] of the line o + t d inside the convex polygon; false if it misses.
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

}  // namespace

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

CopDistribution DistributeCop(const Polygon& foot0, const Polygon& foot1, const Vec2& desired) {
  CopDistribution out;
  // The support polygon and its two edges that join the feet (L1, L2).
  Polygon all;
  for (int i = 0; i < foot0.n; ++i) all.Add(foot0[i]);
  for (int i = 0; i < foot1.n; ++i) all.Add(foot1[i]);
  const Polygon hull = ConvexHull(all);
  auto in_foot = [](const Polygon& f, const Vec2& p) {
    for (int i = 0; i < f.n; ++i)
      if ((f[i] - p).norm() < 1e-12) return true;
    return false;
  };
  std::array<std::pair<Vec2, Vec2>, 2> bridges{};
  int nb = 0;
  for (int i = 0; i < hull.n && nb < 2; ++i) {
    const Vec2 a = hull[i], b = hull[(i + 1) % hull.n];
    const bool a0 = in_foot(foot0, a), b0 = in_foot(foot0, b);
    if (a0 != b0) bridges[static_cast<size_t>(nb++)] = a0 ? std::make_pair(a, b) : std::make_pair(b, a);
  }
  Vec2 dir;
  if (nb == 2) {
    // Intersection X of L1 and L2; L_CoP runs through X and the desired CoP.
    const Vec2 p1 = bridges[0].first, d1 = bridges[0].second - bridges[0].first;
    const Vec2 p2 = bridges[1].first, d2 = bridges[1].second - bridges[1].first;
    const double den = d1.x() * d2.y() - d1.y() * d2.x();
    if (std::abs(den) < 1e-9 * d1.norm() * d2.norm()) {
      dir = d1.normalized();  // parallel edges: L_CoP parallel to them
    } else {
      const Vec2 diff = p2 - p1;
      const double t = (diff.x() * d2.y() - diff.y() * d2.x()) / den;
      const Vec2 X = p1 + t * d1;
      dir = desired - X;
      if (dir.norm() < 1e-9) dir = d1;
      dir.normalize();
    }
  } else {
    // Overlapping feet or degenerate polygons: the line through both foot centres.
    Vec2 c0 = Vec2::Zero(), c1 = Vec2::Zero();
    for (int i = 0; i < foot0.n; ++i) c0 += foot0[i] / foot0.n;
    for (int i = 0; i < foot1.n; ++i) c1 += foot1[i] / foot1.n;
    dir = (c0 - c1).norm() > 1e-9 ? Vec2((c0 - c1).normalized()) : Vec2(1, 0);
  }
  double a0 = 0, b0 = 0, a1 = 0, b1 = 0;
  const bool hit0 = ClipLine(ConvexHull(foot0), desired, dir, a0, b0);
  const bool hit1 = ClipLine(ConvexHull(foot1), desired, dir, a1, b1);
  if (!hit0 || !hit1) {
    // The line misses a foot (the desired CoP was not inside the support polygon):
    // put each CoP at its foot's closest point, weight by distance.
    out.cop0 = Project(ConvexHull(foot0), desired);
    out.cop1 = Project(ConvexHull(foot1), desired);
  } else {
    double t0 = 0.5 * (a0 + b0), t1 = 0.5 * (a1 + b1);  // centres along L_CoP (desired CoP at t = 0)
    // A CoP beyond a foot's centre, towards that foot's outer edge, is used as is.
    // (Foot 0's outer edge is at larger t when t0 > t1, else at smaller t.)
    if (t0 > t1) {
      if (t0 < 0 && b0 >= 0) t0 = 0;
      if (t1 > 0 && a1 <= 0) t1 = 0;
    } else {
      if (t0 > 0 && a0 <= 0) t0 = 0;
      if (t1 < 0 && b1 >= 0) t1 = 0;
    }
    out.cop0 = desired + t0 * dir;
    out.cop1 = desired + t1 * dir;
    out.ok = true;
  }
  const Vec2 d01 = out.cop0 - out.cop1;
  const double L2 = d01.squaredNorm();
  out.w = L2 > 1e-18 ? std::clamp((desired - out.cop1).dot(d01) / L2, 0.0, 1.0) : 0.5;  // eq. (18), least squares
  return out;
}

}  // namespace toehold::controller
