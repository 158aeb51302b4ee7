#include "toehold/model/collision.hpp"

namespace toehold::model {

std::vector<LinkShape> LinkCollisionShapes(const Model& model) {
  std::vector<LinkShape> shapes;
  for (const LinkShape& s : model.collision_shapes()) {
    if (model.has_humanoid_layout() &&
        (s.body == model.humanoid().foot_body[0] || s.body == model.humanoid().foot_body[1])) {
      continue;  // the feet collide with their contact spheres
    }
    shapes.push_back(s);
  }
  return shapes;
}

}  // namespace toehold::model
