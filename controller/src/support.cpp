#include "toehold/controller/support.hpp"

#include <algorithm>
#include <cmath>

namespace toehold::controller {

namespace {

// Eq. (18) in least squares: foot 0's share w of the desired CoP along the
// segment from cop1 to cop0, within [0, 1] (0.5 when the two coincide).
double SplitWeight(const Vec2& cop0, const Vec2& cop1, const Vec2& desired) {
  const Vec2 d01 = cop0 - cop1;
  const double L2 = d01.squaredNorm();
  return L2 > 1e-18 ? std::clamp((desired - cop1).dot(d01) / L2, 0.0, 1.0) : 0.5;
}

}  // namespace

CopDistribution DistributeCop(const Polygon& foot0, const Polygon& foot1, const Vec2& desired, double on_edge) {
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
  // on_edge > 0: a desired CoP on a bridge (where the support polygon's
  // projection puts one the ICP asks beyond it between the feet) gets the
  // limit of L_CoP from inside, the bridge itself: its two ends are the
  // feet's CoPs. (Along the edge L_CoP touches each foot at a corner or
  // misses it by rounding, and which one followed the robot's distance from
  // the world origin: Gains::cop_on_edge.)
  for (int i = 0; on_edge > 0 && i < nb; ++i) {
    const auto& [a, b] = bridges[static_cast<size_t>(i)];
    if ((model::ClosestOnSegment(a, b, desired) - desired).norm() > on_edge) continue;
    out.cop0 = a;
    out.cop1 = b;
    out.ok = true;
    out.w = SplitWeight(a, b, desired);
    return out;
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
    // With on_edge, a desired CoP on a foot's edge counts as on that foot: its
    // chord's end lies at t = 0 up to rounding, either side.
    const double e = std::max(on_edge, 0.0);
    if (t0 > t1) {
      if (t0 < 0 && b0 >= -e) t0 = 0;
      if (t1 > 0 && a1 <= e) t1 = 0;
    } else {
      if (t0 > 0 && a0 <= e) t0 = 0;
      if (t1 < 0 && b1 >= -e) t1 = 0;
    }
    out.cop0 = desired + t0 * dir;
    out.cop1 = desired + t1 * dir;
    out.ok = true;
  }
  out.w = SplitWeight(out.cop0, out.cop1, desired);
  return out;
}

}  // namespace toehold::controller
