// The URDF's proportions make the paper's stair climb kinematically
// feasible: at the end of a transfer on 15 cm tread / 35 cm rise stairs,
// both feet on their toes just past the step nosings, the legs reach with
// every joint inside its limits and the trailing knee almost stretched.
// Reach and joint limits only: collisions are not checked, and in the
// posture found here the leading shin is inside the next riser
// (deploy/analysis/stair_clearance.py: with the hip within 0.15 m of the
// leading toes no posture keeps the shin clear; issue 7).
#include <gtest/gtest.h>

#include <cstdio>

#include "test_util.hpp"

namespace toehold::model {
namespace {

constexpr double kTread = 0.15, kRise = 0.35;

// Damped least-squares IK of one leg's sole pose with the pelvis fixed.
// Returns false when it does not converge or leaves the joint limits.
bool SolveLeg(const Model& m, Data& d, Eigen::VectorXd& q, int foot, const Transform& X_W_sole_target) {
  const HumanoidLayout& h = m.humanoid();
  Matrix6d J;
  for (int it = 0; it < 200; ++it) {
    CalcForwardKinematics(m, d, q);
    const Transform X = FramePose(m, d, h.sole_frame[foot]);
    Vector6d err;  // world twist that moves the sole onto the target in unit time
    err.head<3>() = LogSO3(X_W_sole_target.R * X.R.transpose());
    const Vector3d dp = X_W_sole_target.p - X.p;
    err.tail<3>() = dp - err.head<3>().cross(X.p);
    if (err.head<3>().norm() < 1e-10 && dp.norm() < 1e-10) {
      for (int j : h.leg_joints[foot]) {
        const double qj = q(Model::PositionIndex(j));
        if (qj < m.joints()[j].lower || qj > m.joints()[j].upper) return false;
      }
      return true;
    }
    CalcLegJacobian(m, d, foot, J);
    const Matrix6d JJt = J * J.transpose() + 1e-6 * Matrix6d::Identity();
    const Vector6d dq = J.transpose() * JJt.ldlt().solve(err);
    for (int k = 0; k < 6; ++k) {
      const int j = h.leg_joints[foot][k];
      double& qj = q(Model::PositionIndex(j));
      qj = std::clamp(qj + dq(k), m.joints()[j].lower - 0.05, m.joints()[j].upper + 0.05);
    }
  }
  return false;
}

Transform SoleOnToes(const Model& m, int foot, int step, double pitch) {
  // Toe line 2 cm past the nosing of `step`; sole pitched toes-down by `pitch`.
  const HumanoidLayout& h = m.humanoid();
  const Vector3d p_sole_toe = m.frames()[h.contact_frame[foot][0]].X_body_frame.p -
                              m.frames()[h.sole_frame[foot]].X_body_frame.p;  // toe in the sole frame
  Transform X;
  X.R = AxisAngle(Vector3d::UnitY(), pitch);
  const double y = foot == 0 ? 0.10 : -0.10;
  const Vector3d toe(step * kTread + 0.02, y, step * kRise);
  X.p = toe - X.R * Vector3d(p_sole_toe.x(), 0, p_sole_toe.z());
  return X;
}

TEST(StairFeasibility, EndOfTransferOnPaperStairsIsWithinJointLimits) {
  const Model& m = test::Robot();
  Data d(m);
  const Transform trailing = SoleOnToes(m, /*right*/ 1, 0, 0.5);
  const Transform leading = SoleOnToes(m, /*left*/ 0, 1, 0.0);
  // Pelvis upright above the leading toes; find the highest pelvis height at
  // which both legs reach.
  double best_z = -1, trailing_knee = 0, leading_knee = 0;
  for (double z = leading.p.z() + 1.05; z > leading.p.z() + 0.5; z -= 0.005) {
    Eigen::VectorXd q = m.NeutralConfiguration();
    q.head<3>() = Vector3d(leading.p.x() - 0.05, 0, z);
    q(Model::PositionIndex(m.FindJoint("l_knee"))) = 1.0;
    q(Model::PositionIndex(m.FindJoint("l_hip_pitch"))) = -1.0;
    q(Model::PositionIndex(m.FindJoint("r_knee"))) = 0.3;
    if (SolveLeg(m, d, q, 0, leading) && SolveLeg(m, d, q, 1, trailing)) {
      best_z = z;
      trailing_knee = q(Model::PositionIndex(m.FindJoint("r_knee")));
      leading_knee = q(Model::PositionIndex(m.FindJoint("l_knee")));
      break;
    }
  }
  ASSERT_GT(best_z, 0) << "no pelvis height reaches both steps within the joint limits";
  std::printf("pelvis %.3f m above the leading toes, trailing knee %.3f rad, leading knee %.3f rad\n",
              best_z - leading.p.z(), trailing_knee, leading_knee);
  EXPECT_LT(trailing_knee, 0.6) << "trailing knee should be almost stretched";
  EXPECT_GT(leading_knee, 1.0);
  EXPECT_LT(leading_knee, m.joints()[m.FindJoint("l_knee")].upper);
}

}  // namespace
}  // namespace toehold::model
