// The robot's collision shapes other than its foot contact spheres, from the
// URDF's <collision> elements (model/urdf/generate_urdf.py says why each is
// what it is): the ODE plant collides with them (non-foot contacts: a shin on
// a step, a fall) and `toehold-bag view` draws them.
#pragma once

#include <vector>

#include "toehold/model/model.hpp"

namespace toehold::model {

// Model::collision_shapes() without the feet's in a humanoid layout (the feet
// touch the world at their contact points only), in body order.
std::vector<LinkShape> LinkCollisionShapes(const Model& model);

}  // namespace toehold::model
