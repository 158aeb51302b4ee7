// The robot's collision shapes other than its foot contact spheres. The
// URDF carries inertias and frames, no geometry (and URDF has no capsule),
// so the shapes follow one rule from the model's links, here, for every
// user: the ODE plant collides with them (non-foot contacts: a shin on a
// step, a fall) and `toehold-bag view` draws them.
#pragma once

#include <vector>

#include "toehold/model/model.hpp"

namespace toehold::model {

struct LinkShape {
  enum class Kind { kBox, kCapsule };
  int body = 0;
  Kind kind = Kind::kBox;
  // Box: edge lengths; capsule: (radius, length of the cylinder between the caps, 0).
  Vector3d size = Vector3d::Zero();
  Transform X_body_shape;  // the shape's centre and axes (a capsule along z) in the body frame
};

// Boxes for pelvis, torso and head (at their CoMs); a capsule along each
// other link with a child joint over 0.1 m away, from the body origin to
// that joint, shortened to end clear of both joints (thighs 6 cm radius,
// shins 4.5 cm, arms 4 cm); a capsule for each forearm; nothing for small
// joint links or, in a humanoid layout, the feet. In body order.
std::vector<LinkShape> LinkCollisionShapes(const Model& model);

}  // namespace toehold::model
