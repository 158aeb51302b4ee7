#include "toehold/planner/planner.hpp"

#include <cmath>

namespace toehold::planner {

Planner::Planner(const model::Model& model, PlannerConfig config) : model_(model), cfg_(config) {
  const auto& hl = model.humanoid();
  for (int f = 0; f < 2; ++f) {
    const Transform X_bs = model.frames()[hl.sole_frame[f]].X_body_frame;
    for (int c = 0; c < 4; ++c) {
      contact_in_sole_[f][c] = X_bs.Inverse().Apply(model.frames()[hl.contact_frame[f][c]].X_body_frame.p);
    }
  }
  ref_.q_u_d = Eigen::VectorXd::Zero(static_cast<int>(hl.upper_body_joints.size()));
  ref_.v_u_d = ref_.q_u_d;
}

const Reference& Planner::Update(const PlannerInput& in) {
  if (!latched_) {
    // Halt: hold both feet flat where they are (roll and pitch zero, yaw kept).
    for (int f = 0; f < 2; ++f) {
      const Transform& X = in.feet[f];
      const double yaw = std::atan2(X.R(1, 0), X.R(0, 0));
      FootReference& r = ref_.feet[f];
      r.constraint = FootConstraint::kFlat;
      r.X_d.R = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
      r.X_d.p = X.p;
    }
    // ICP at the centre of the support polygon (the mean of the 8 contact points).
    Vector3d centre = Vector3d::Zero();
    double ground = 0;
    for (int f = 0; f < 2; ++f) {
      for (int c = 0; c < 4; ++c) centre += ref_.feet[f].X_d.Apply(contact_in_sole_[f][c]) / 8.0;
      ground += ref_.feet[f].X_d.p.z() / 2.0;
    }
    ref_.icp_d = Vector3d(centre.x(), centre.y(), 0);
    ref_.pcmp_nominal = ref_.icp_d;
    ref_.z_d = ground + cfg_.com_height;
    latched_ = true;
  }
  ref_.state = WalkingState::kHalt;
  return ref_;
}

std::string Planner::Start() { return "start: walking (transfer / single support) is not implemented yet; staying in halt"; }
std::string Planner::Stop() { return "stop: already in halt"; }

}  // namespace toehold::planner
