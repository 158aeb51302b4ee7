// The walking planner (paper section V, Fig. 4). So far its halt state:
// both feet flat where they stand, constant CoM height above them, the ICP
// at the centre of the support polygon, upper body at zero. The operator's
// start/stop arrive here; the transfer and single-support states come with
// the walking issue. No DDS.
#pragma once

#include "toehold/model/model.hpp"

#include <array>
#include <string>

namespace toehold::planner {

using model::Transform;
using model::Vector3d;
using Vector6d = model::Vector6d;

enum class WalkingState { kHalt, kTransfer, kSingleSupport };
enum class FootConstraint { kFree, kFlat, kToeLine };

struct FootReference {
  FootConstraint constraint = FootConstraint::kFlat;
  Transform X_d;
  Vector6d V_d = Vector6d::Zero();
  Vector6d A_ff = Vector6d::Zero();
};

struct Reference {
  WalkingState state = WalkingState::kHalt;
  std::array<FootReference, 2> feet;
  double z_d = 0, dz_dx = 0, d2z_dx2 = 0;
  Vector3d icp_d = Vector3d::Zero(), icp_velocity_d = Vector3d::Zero(), pcmp_nominal = Vector3d::Zero();
  Eigen::VectorXd q_u_d, v_u_d;  // upper body, HumanoidLayout::upper_body_joints order
  uint32_t steps_planned = 0, steps_completed = 0;
};

// What the planner reads of the estimated state.
struct PlannerInput {
  std::array<Transform, 2> feet;  // sole poses
  std::array<bool, 2> foot_in_contact{};
  Vector3d com = Vector3d::Zero();
};

struct PlannerConfig {
  double com_height = 1.05;  // m above the soles in halt
};

class Planner {
 public:
  Planner(const model::Model& model, PlannerConfig config = {});
  const Reference& Update(const PlannerInput& in);
  // Operator commands; returns a note for the log (walking is not implemented yet).
  std::string Start();
  std::string Stop();
  WalkingState state() const { return ref_.state; }

 private:
  const model::Model& model_;
  PlannerConfig cfg_;
  Reference ref_;
  bool latched_ = false;
  std::array<std::array<Vector3d, 4>, 2> contact_in_sole_{};
};

}  // namespace toehold::planner
