#include "toehold/model/collision.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <string>

namespace toehold::model {

namespace {

constexpr double kChildJointMin = 0.1;  // m: a child joint this far away makes a link capsule
constexpr double kThighRadius = 0.06, kShinRadius = 0.045, kLimbRadius = 0.04;  // m
constexpr double kJointClearance = 0.03;   // m taken off a link capsule's cylinder (its ends clear the joints)
constexpr double kCylinderMin = 0.01;      // m
constexpr double kForearmCylinder = 0.22;  // m
constexpr double kForearmCentreZ = -0.16;  // m below the elbow

}  // namespace

std::vector<LinkShape> LinkCollisionShapes(const Model& model) {
  std::vector<LinkShape> shapes;
  for (int b = 0; b < model.nb(); ++b) {
    if (model.has_humanoid_layout() && (b == model.humanoid().foot_body[0] || b == model.humanoid().foot_body[1])) {
      continue;  // the feet collide with their contact spheres
    }
    const Body& body = model.bodies()[b];
    const std::string& n = body.name;
    int child = -1;
    for (int c = 1; c < model.nb(); ++c)
      if (model.bodies()[c].parent == b && model.bodies()[c].X_parent_joint.p.norm() > kChildJointMin) child = c;
    LinkShape s;
    s.body = b;
    if (n == "pelvis" || n == "torso" || n == "head") {
      s.kind = LinkShape::Kind::kBox;
      s.size = n == "pelvis"  ? Vector3d(0.20, 0.30, 0.18)
               : n == "torso" ? Vector3d(0.25, 0.38, 0.45)
                              : Vector3d(0.20, 0.16, 0.22);
      s.X_body_shape.p = body.com_B;
    } else if (child >= 0) {
      const Vector3d end = model.bodies()[child].X_parent_joint.p;
      const double len = end.norm();
      const double radius = n.find("thigh") != std::string::npos  ? kThighRadius
                            : n.find("shin") != std::string::npos ? kShinRadius
                                                                  : kLimbRadius;
      s.kind = LinkShape::Kind::kCapsule;
      s.size = Vector3d(radius, std::max(kCylinderMin, len - 2 * radius - kJointClearance), 0);
      s.X_body_shape.p = 0.5 * end;
      s.X_body_shape.R = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), end / len).toRotationMatrix();
    } else if (n.find("forearm") != std::string::npos) {
      s.kind = LinkShape::Kind::kCapsule;
      s.size = Vector3d(kLimbRadius, kForearmCylinder, 0);
      s.X_body_shape.p = Vector3d(0, 0, kForearmCentreZ);
    } else {
      continue;  // small joint links: no geometry
    }
    shapes.push_back(s);
  }
  return shapes;
}

}  // namespace toehold::model
