// The foot-CoP construction of the paper's Fig. 3 on the support polygon
// (overhead view, world x-y); the polygon geometry itself is the model
// library's (toehold/model/polygon.hpp), shared with the planner.
#pragma once

#include "toehold/model/polygon.hpp"

namespace toehold::controller {

using model::ClipLine;
using model::Contains;
using model::ConvexHull;
using model::DepthInside;
using model::Polygon;
using model::Project;
using model::Vec2;

// The paper's Fig. 3 in double support: line L_CoP through the desired CoP
// and the intersection of the support-polygon edges L1, L2 that join the
// foot polygons; each foot's CoP is the centre of the piece of L_CoP inside
// that foot (or the desired CoP itself when it lies beyond that centre,
// towards the foot's outer edge); w from (18), least squares along the
// segment between the two CoPs. Foot polygons are convex hulls (4 points
// flat, 2 on the toes). on_edge (m, 0: exact comparisons only): a desired
// CoP within it of a bridge (L1, L2) takes that bridge's ends as the feet's
// CoPs, and one within it of a foot's edge counts as on that foot
// (Gains::cop_on_edge).
struct CopDistribution {
  Vec2 cop0 = Vec2::Zero(), cop1 = Vec2::Zero();
  double w = 0.5;   // eq. (12): share of foot 0
  bool ok = false;  // false: the construction failed (then w from the nearer foot)
};
CopDistribution DistributeCop(const Polygon& foot0, const Polygon& foot1, const Vec2& desired_cop,
                              double on_edge = 0.0);

}  // namespace toehold::controller
