#include "toehold/services/stack_messages.hpp"

#include <cmath>
#include <iterator>

#include "toehold/services/robot_messages.hpp"
#include "toehold/services/wire_conversions.hpp"

namespace toehold::services {

namespace {

using model::Transform;
using model::Vector3d;
using model::Vector6d;

using wire::Get;
using wire::Put;

bool Finite(const double* p, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

// The libraries' enums travel as the IDL's: the same values, checked here
// where the static_casts between them are.
template <class E>
constexpr bool WalkingStateIsTheIdls() {
  return static_cast<int>(E::kHalt) == toehold_msg_WALKING_HALT &&
         static_cast<int>(E::kTransfer) == toehold_msg_WALKING_TRANSFER &&
         static_cast<int>(E::kSingleSupport) == toehold_msg_WALKING_SINGLE_SUPPORT &&
         static_cast<int>(E::kFallen) == toehold_msg_WALKING_FALLEN;
}
template <class E>
constexpr bool FootConstraintIsTheIdls() {
  return static_cast<int>(E::kFree) == toehold_msg_FOOT_FREE && static_cast<int>(E::kFlat) == toehold_msg_FOOT_FLAT &&
         static_cast<int>(E::kToeLine) == toehold_msg_FOOT_TOE_LINE;
}
static_assert(WalkingStateIsTheIdls<planner::WalkingState>() && WalkingStateIsTheIdls<controller::WalkingState>());
static_assert(FootConstraintIsTheIdls<planner::FootConstraint>() &&
              FootConstraintIsTheIdls<controller::FootConstraint>());

}  // namespace

void FromMessage(const toehold_msg_RobotState& in, estimator::SensorInput& out) {
  out.q = Eigen::Map<const Eigen::VectorXd>(in.q, kNumJoints);
  out.qd = Eigen::Map<const Eigen::VectorXd>(in.qd, kNumJoints);
  out.imu_orientation = Get(in.imu.orientation);
  out.imu_angular_velocity = Get(in.imu.angular_velocity);
  out.imu_linear_acceleration = Get(in.imu.linear_acceleration);
  for (int f = 0; f < 2; ++f)
    for (int c = 0; c < 4; ++c) out.contact_normal_force[f][c] = in.feet[f].contact_normal_force[c];
}

void ToMessage(const estimator::EstimatorOutput& in, toehold_msg_EstimatorState& out) {
  out.valid = in.valid;
  Put(model::BasePose(in.q), out.pelvis);
  Put(in.V_WP, out.pelvis_twist);
  for (int j = 0; j < kNumJoints; ++j) {
    out.q[j] = in.q(model::Model::PositionIndex(j));
    out.qd[j] = in.v(model::Model::VelocityIndex(j));
  }
  Put(in.com, out.com);
  Put(in.com_velocity, out.com_velocity);
  Put(in.h_c, out.centroidal_momentum);
  Put(in.icp, out.icp);
  out.omega0 = in.omega0;
  for (int f = 0; f < 2; ++f) {
    Put(in.feet[f], out.feet[f]);
    out.foot_in_contact[f] = in.foot_in_contact[f];
    out.foot_normal_force[f] = in.foot_normal_force[f];
  }
}

void FromMessage(const toehold_msg_EstimatorState& in, Eigen::VectorXd& q, Eigen::VectorXd& v) {
  const Transform X = Get(in.pelvis);
  model::SetBasePose(q, X);
  const Vector6d V = Get(in.pelvis_twist);  // omega, velocity of the pelvis origin
  v.head<3>() = V.head<3>();
  v.segment<3>(3) = V.tail<3>() - V.head<3>().cross(X.p);
  for (int j = 0; j < kNumJoints; ++j) {
    q(model::Model::PositionIndex(j)) = in.q[j];
    v(model::Model::VelocityIndex(j)) = in.qd[j];
  }
}

void FromMessage(const toehold_msg_EstimatorState& in, planner::PlannerInput& out) {
  for (int f = 0; f < 2; ++f) {
    out.feet[f] = Get(in.feet[f]);
    out.foot_in_contact[f] = in.foot_in_contact[f];
  }
  out.com = Get(in.com);
  out.com_velocity = Get(in.com_velocity);
  out.pelvis = Get(in.pelvis);
  out.time = static_cast<double>(in.header.stamp_ns) * 1e-9;
}

void ToMessage(const planner::Reference& in, toehold_msg_PlannerReference& out) {
  out.state = static_cast<toehold_msg_WalkingState>(in.state);
  const bool l = in.feet[0].constraint != planner::FootConstraint::kFree;
  const bool r = in.feet[1].constraint != planner::FootConstraint::kFree;
  out.support = l && r ? toehold_msg_SUPPORT_BOTH : (l ? toehold_msg_SUPPORT_LEFT : toehold_msg_SUPPORT_RIGHT);
  for (int f = 0; f < 2; ++f) {
    out.feet[f].constraint = static_cast<toehold_msg_FootConstraint>(in.feet[f].constraint);
    Put(in.feet[f].X_d, out.feet[f].pose);
    Put(in.feet[f].V_d, out.feet[f].twist);
    Put(in.feet[f].A_ff, out.feet[f].acceleration_ff);
  }
  out.com_height = in.z_d;
  out.com_height_slope = in.dz_dx;
  out.com_height_curvature = in.d2z_dx2;
  Put(in.icp_d, out.icp);
  Put(in.icp_velocity_d, out.icp_velocity);
  Put(in.pcmp_nominal, out.pcmp_nominal);
  for (int k = 0; k < kNumUpperBodyJoints; ++k) {
    out.upper_body_q[k] = k < in.q_u_d.size() ? in.q_u_d(k) : 0.0;
    out.upper_body_qd[k] = k < in.v_u_d.size() ? in.v_u_d(k) : 0.0;
  }
  out.steps_planned = in.steps_planned;
  out.steps_completed = in.steps_completed;
}

double MidYaw(double a, double b) { return a + 0.5 * std::remainder(b - a, 2 * M_PI); }

void FromMessage(const toehold_msg_PlannerReference& in, controller::Reference& out) {
  out.state = static_cast<controller::WalkingState>(in.state);
  for (int f = 0; f < 2; ++f) {
    out.feet[f].constraint = static_cast<controller::FootConstraint>(in.feet[f].constraint);
    out.feet[f].X_d = Get(in.feet[f].pose);
    out.feet[f].V_d = Get(in.feet[f].twist);
    out.feet[f].A_ff = Get(in.feet[f].acceleration_ff);
  }
  out.pelvis_yaw_d = MidYaw(model::Yaw(out.feet[0].X_d.R), model::Yaw(out.feet[1].X_d.R));
  out.z_d = in.com_height;
  out.dz_dx = in.com_height_slope;
  out.d2z_dx2 = in.com_height_curvature;
  out.icp_d = Get(in.icp);
  out.icp_velocity_d = Get(in.icp_velocity);
  out.pcmp_nominal = Get(in.pcmp_nominal);
  if (out.q_u_d.size() != kNumUpperBodyJoints) out.q_u_d.resize(kNumUpperBodyJoints);
  if (out.v_u_d.size() != kNumUpperBodyJoints) out.v_u_d.resize(kNumUpperBodyJoints);
  for (int k = 0; k < kNumUpperBodyJoints; ++k) {
    out.q_u_d(k) = in.upper_body_q[k];
    out.v_u_d(k) = in.upper_body_qd[k];
  }
}

void ToMessage(const controller::Diagnostics& in, toehold_msg_ControllerDiagnostics& out) {
  out.mode = in.mode == controller::Mode::kTorque ? toehold_msg_COMMAND_TORQUE : toehold_msg_COMMAND_DAMPING;
  Put(in.W_gr, out.desired_wrench);
  for (int f = 0; f < 2; ++f) {
    Put(in.foot_wrench[f], out.foot_wrench[f]);
    Put(in.foot_cop[f], out.foot_cop[f]);
  }
  Put(in.pseudo_cop, out.pseudo_cop);
  Put(in.pseudo_cmp, out.pseudo_cmp);
  Put(in.cmp_offset, out.cmp_offset);
  out.w = in.w;
  out.omega0 = in.omega0;
  Put(in.residual, out.residual);
}

std::string CheckFinite(const toehold_msg_EstimatorState& s) {
  if (!Finite(s.q, kNumJoints) || !Finite(s.qd, kNumJoints)) return "non-finite joint state";
  if (!Finite(&s.pelvis.position.x, 7) || !Finite(&s.pelvis_twist.angular.x, 6)) return "non-finite pelvis state";
  // What the planner reads too: CoM, ICP, feet.
  const double v[] = {s.com.x, s.com.y, s.com.z, s.com_velocity.x, s.com_velocity.y,       s.com_velocity.z,
                      s.icp.x, s.icp.y, s.icp.z, s.omega0,         s.foot_normal_force[0], s.foot_normal_force[1]};
  if (!Finite(v, std::size(v)) || !Finite(&s.centroidal_momentum.angular.x, 6))
    return "non-finite CoM, momentum or ICP";
  for (const auto& f : s.feet)
    if (!Finite(&f.position.x, 7)) return "non-finite foot pose";
  return {};
}

std::string CheckFinite(const toehold_msg_PlannerReference& s) {
  for (const auto& f : s.feet) {
    if (!Finite(&f.pose.position.x, 7) || !Finite(&f.twist.angular.x, 6) || !Finite(&f.acceleration_ff.angular.x, 6)) {
      return "non-finite foot reference";
    }
  }
  const double v[] = {s.com_height, s.com_height_slope, s.com_height_curvature};
  if (!Finite(v, std::size(v)) || !Finite(&s.icp.x, 3) || !Finite(&s.icp_velocity.x, 3) ||
      !Finite(&s.pcmp_nominal.x, 3) || !Finite(s.upper_body_q, kNumUpperBodyJoints) ||
      !Finite(s.upper_body_qd, kNumUpperBodyJoints)) {
    return "non-finite reference";
  }
  return {};
}

}  // namespace toehold::services
