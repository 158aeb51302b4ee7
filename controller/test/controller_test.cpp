// The momentum controller against its own equations: the foot wrenches sum
// to the desired total wrench, every CoP lies in its foot's polygon, the
// accelerations are compatible (zero inverse-dynamics residual), the ICP
// closed form matches integration, safe mode, and no allocation per tick.
#include "toehold/controller/controller.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <random>

#include "allocation_counter.hpp"
#include "robot_fixtures.hpp"
#include "toehold/controller/icp.hpp"

namespace toehold::controller {
namespace {

using model::Model;

using testkit::Robot;

// Standing pose: knees bent, feet flat on z = 0, pelvis at x.
Eigen::VectorXd Standing(double knee = 0.4, double x = 0.0) {
  Eigen::VectorXd q = testkit::StandingPose(Robot(), knee);
  q(0) = x;
  return q;
}

Reference HaltReference(const Eigen::VectorXd& q) {
  const Model& m = Robot();
  model::Data d(m);
  model::CalcForwardKinematics(m, d, q);
  Reference r;
  for (int f = 0; f < 2; ++f) {
    r.feet[f].constraint = FootConstraint::kFlat;
    r.feet[f].X_d = model::FramePose(m, d, m.humanoid().sole_frame[f]);
  }
  r.z_d = 1.05;
  r.icp_d = Vector3d(0.04, 0, 0);
  r.q_u_d = Eigen::VectorXd::Zero(14);
  r.v_u_d = Eigen::VectorXd::Zero(14);
  return r;
}

Polygon FootPolygon(const MomentumController& c, int foot, int n) {
  const Model& m = Robot();
  Polygon p;
  for (int k = 0; k < n; ++k) p.Add(model::FramePose(m, c.data(), m.humanoid().contact_frame[foot][k]).p.head<2>());
  return ConvexHull(p);
}

void ExpectConsistent(const MomentumController& c, const std::string& what) {
  const Diagnostics& d = c.diagnostics();
  const Vector3d r = c.data().com;
  Vector6d sum = Vector6d::Zero();
  for (int f = 0; f < 2; ++f) {
    if (!d.support[f]) continue;
    const Vector6d& W = d.foot_wrench[f];
    sum.head<3>() += (d.foot_cop[f] - r).cross(W.tail<3>()) + W.head<3>();  // eq. (6), about the CoM
    sum.tail<3>() += W.tail<3>();
  }
  EXPECT_LT((sum - d.W_gr).norm(), 1e-9 * std::max(1.0, d.W_gr.norm())) << what << ": foot wrenches sum to W_GR";
  EXPECT_LT(d.residual.head<3>().norm(), 1e-6) << what << ": residual torque";
  EXPECT_LT(d.residual.tail<3>().norm(), 1e-6) << what << ": residual force";
}

TEST(MomentumController, DoubleSupportWrenchesSumAndCopsStayInTheFeet) {
  const Model& m = Robot();
  MomentumController c(m);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd q = Standing(0.4 + 0.2 * u(rng), 0.02 * u(rng));
    Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
    v.segment<3>(3) = Vector3d(0.3 * u(rng), 0.2 * u(rng), 0.05 * u(rng));  // pelvis moving: ICP error
    Reference ref = HaltReference(q);
    ref.icp_d = Vector3d(0.05 * u(rng), 0.05 * u(rng), 0);
    ASSERT_TRUE(c.Compute(q, v, ref)) << c.diagnostics().reason;
    ExpectConsistent(c, "double support " + std::to_string(trial));
    const Diagnostics& d = c.diagnostics();
    for (int f = 0; f < 2; ++f) {
      EXPECT_TRUE(Contains(FootPolygon(c, f, 4), d.foot_cop[f].head<2>(), 1e-9)) << "foot " << f << " trial " << trial;
    }
    EXPECT_GE(d.w, 0);
    EXPECT_LE(d.w, 1);
    EXPECT_NEAR(d.W_gr(5), d.foot_wrench[0](5) + d.foot_wrench[1](5), 1e-9);
  }
}

TEST(MomentumController, VerticalForceCarriesTheVariableHeightPendulumsFeedForward) {
  // On a sloped z_d = f(x) the wrench must give zddot = f' xddot + f'' xdot^2
  // + PD, with xddot the wrench's own horizontal acceleration (STAIRS-NOTES.md
  // section 2), not a previous tick's or none.
  const Model& m = Robot();
  MomentumController c(m);
  const Eigen::VectorXd q = Standing();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  v.segment<3>(3) = Vector3d(0.2, 0.0, 0.05);  // pelvis moving forward and up
  Reference ref = HaltReference(q);
  ref.icp_d = Vector3d(0.1, 0, 0);
  const Gains& G = c.gains();
  for (const auto& [slope, curvature] : {std::pair{0.8, 0.0}, std::pair{-0.5, 3.0}, std::pair{0.0, 0.0}}) {
    ref.dz_dx = slope;
    ref.d2z_dx2 = curvature;
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(c.Compute(q, v, ref)) << c.diagnostics().reason;
    const Vector6d& W = c.diagnostics().W_gr;
    const Vector3d r = c.data().com, rd = c.data().com_velocity;
    const double mass = m.total_mass(), g = -m.gravity().z();
    const double xddot = W(3) / mass, zddot = W(5) / mass - g;
    const double pd = G.k_z * (ref.z_d - r.z()) + G.b_z * (slope * rd.x() - rd.z());
    EXPECT_NEAR(zddot, slope * xddot + curvature * rd.x() * rd.x() + pd, 1e-9 * std::max(1.0, std::abs(zddot)))
        << "f' = " << slope << ", f'' = " << curvature;
    ExpectConsistent(c, "sloped height");
  }
}

// The robot's rotational inertia about its CoM, summed here from the links'
// own inertias at their poses (independent of the composite-inertia pass).
Eigen::Matrix3d InertiaAboutCom(const Model& m, const model::Data& d) {
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (int b = 0; b < m.nb(); ++b) {
    const model::Body& body = m.bodies()[b];
    const Transform& X = d.X_WB[b];
    const Vector3d r = X.R * body.com_B + X.p - d.com;
    I += X.R * body.I_com_B * X.R.transpose() +
         body.inertia.m * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
  }
  return I;
}

TEST(MomentumController, TheTiltAndYawLoopsActOnTheRobotsCompositeInertia) {
  // Gains::k_tilt and k_yaw are per unit of the robot's own inertia about its
  // CoM, in whatever posture: standing straight and crouched (and with a leg
  // swung out) the same pelvis tilt and yaw error ask rates in proportion.
  const Model& m = Robot();
  const Gains G;
  const int hip = Model::PositionIndex(m.FindJoint("l_hip_pitch"));
  for (const double knee : {0.2, 1.2}) {
    for (const double swing : {0.0, -0.6}) {
      MomentumController c(m);
      Eigen::VectorXd q = Standing(knee);
      q(hip) += swing;
      Transform X = model::BasePose(q);
      X.R = Eigen::AngleAxisd(model::Yaw(X.R), Vector3d::UnitZ()).toRotationMatrix() *
            Eigen::AngleAxisd(0.012, Vector3d(1, -0.5, 0).normalized()).toRotationMatrix();
      model::SetBasePose(q, X);
      const double yaw = model::Yaw(X.R);  // of the tilted pelvis, as the controller reads it
      const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
      Reference ref = HaltReference(q);
      ref.pelvis_yaw_d = yaw + 0.02;
      // At rest with the ICP on its reference, the pseudo-CMP is the CoM's
      // ground point; the tilt's CMP offset is the only lever.
      model::Data d(m);
      model::CalcForwardKinematics(m, d, q);
      model::CalcCenterOfMass(m, d, q, v);
      ref.icp_d = Vector3d(d.com.x(), d.com.y(), 0);
      for (int k = 0; k < 3; ++k) ASSERT_TRUE(c.Compute(q, v, ref)) << c.diagnostics().reason;
      const std::string what = "knee " + std::to_string(knee) + ", swing " + std::to_string(swing);
      const Eigen::Matrix3d I = InertiaAboutCom(m, c.data());
      const Vector3d tilt =
          model::LogSO3(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix() * X.R.transpose());
      const Eigen::Vector2d kdot = I.topLeftCorner<2, 2>() * (G.k_tilt * tilt.head<2>());
      const Diagnostics& diag = c.diagnostics();
      ASSERT_LT(diag.cmp_offset.norm(), G.max_cmp_offset) << what << ": the offset is not clamped";
      EXPECT_LT((diag.W_gr.head<2>() - kdot).norm(), 0.01 * kdot.norm())
          << what << ": asked " << diag.W_gr.head<2>().transpose() << ", I_c k theta " << kdot.transpose();
      const double tau_n = diag.foot_wrench[0](2) + diag.foot_wrench[1](2);
      EXPECT_NEAR(tau_n, I(2, 2) * G.k_yaw * 0.02, 1e-9) << what << ": the normal torque";
    }
  }
}

TEST(MomentumController, SingleSupportAndToeStance) {
  const Model& m = Robot();
  MomentumController c(m);
  const Eigen::VectorXd q = Standing(0.5);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  v.segment<3>(3) = Vector3d(0.1, -0.05, 0);
  for (FootConstraint stance : {FootConstraint::kFlat, FootConstraint::kToeLine}) {
    Reference ref = HaltReference(q);
    ref.feet[1].constraint = FootConstraint::kFree;  // right foot swings towards a raised target
    ref.feet[1].X_d.p += Vector3d(0.1, 0, 0.05);
    ref.feet[0].constraint = stance;
    ref.icp_d = Vector3d(0.05, 0.1, 0);
    ASSERT_TRUE(c.Compute(q, v, ref)) << c.diagnostics().reason;
    ExpectConsistent(c, stance == FootConstraint::kFlat ? "single support" : "toe stance");
    const Diagnostics& d = c.diagnostics();
    EXPECT_DOUBLE_EQ(d.w, 1.0);
    EXPECT_EQ(d.foot_wrench[1].norm(), 0.0);
    EXPECT_TRUE(Contains(FootPolygon(c, 0, stance == FootConstraint::kFlat ? 4 : 2), d.foot_cop[0].head<2>(), 1e-9));
  }
}

// The ground's yaw moment on a foot is friction about its CoP: a share of the
// pelvis-yaw torque beyond friction_coefficient x F_n x DepthInside spins the
// foot (one toe loaded leaves no lever at all). A toe stance asked for a
// large yaw turn: the commanded normal torque stays within it, the foot
// wrenches still sum to W_GR, and without the limit it would not.
TEST(MomentumController, EachFootsNormalTorqueStaysWithinItsFriction) {
  const Model& m = Robot();
  const Eigen::VectorXd q = Standing(0.5);
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  for (double icp_y : {0.1, 0.2}) {  // two CoPs on the toe line
    Reference ref = HaltReference(q);
    ref.feet[1].constraint = FootConstraint::kFree;
    ref.feet[0].constraint = FootConstraint::kToeLine;
    ref.icp_d = Vector3d(0.1, icp_y, 0);
    ref.pelvis_yaw_d = 0.5;
    Gains with_friction;
    with_friction.friction_coefficient = 0.7;
    MomentumController limited(m, with_friction), unlimited(m);  // the default: no limit
    ASSERT_TRUE(limited.Compute(q, v, ref)) << limited.diagnostics().reason;
    ASSERT_TRUE(unlimited.Compute(q, v, ref)) << unlimited.diagnostics().reason;
    ExpectConsistent(limited, "toe stance turning");
    const Diagnostics& d = limited.diagnostics();
    const double depth = DepthInside(FootPolygon(limited, 0, 2), d.foot_cop[0].head<2>());
    const double cap = with_friction.friction_coefficient * d.foot_wrench[0](5) * depth;
    std::printf("CoP %.1f mm inside the toe line: normal torque %.2f N m (friction %.2f), unlimited %.2f N m\n",
                depth * 1e3, d.foot_wrench[0](2), cap, unlimited.diagnostics().foot_wrench[0](2));
    EXPECT_LE(std::abs(d.foot_wrench[0](2)), cap + 1e-9);
    EXPECT_GT(std::abs(unlimited.diagnostics().foot_wrench[0](2)), cap + 1.0) << "the limit must bind here";
  }
}

// A pitched foot on its toes touches the ground where its toe spheres do: the
// bottom of a sphere of Gains::contact_radius whose bottom is the URDF point
// with the sole flat, i.e. r (sin p, 0, cos p - 1) from that point for a foot
// pitched p toes down (the ODE plant's contact geometry).
TEST(MomentumController, ToeLineCopIsAtTheBottomOfThePitchedToeSpheres) {
  const Model& m = Robot();
  const Gains gains;
  MomentumController c(m, gains);
  Eigen::VectorXd q = Standing(0.5);
  int ankle = -1;
  for (int j = 0; j < m.nj(); ++j)
    if (m.joints()[j].name == "l_ankle_pitch") ankle = j;
  ASSERT_GE(ankle, 0);
  q(Model::PositionIndex(ankle)) += 0.6;  // toes down
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  Reference ref = HaltReference(q);
  ref.feet[1].constraint = FootConstraint::kFree;
  ref.feet[0].constraint = FootConstraint::kToeLine;
  ref.icp_d = Vector3d(0.3, 0.1, 0);  // far ahead: the CoP goes to the toe line
  ASSERT_TRUE(c.Compute(q, v, ref)) << c.diagnostics().reason;
  ExpectConsistent(c, "pitched toe stance");
  model::Data d(m);
  model::CalcForwardKinematics(m, d, q);
  const Eigen::Matrix3d R = model::FramePose(m, d, m.humanoid().sole_frame[0]).R;
  const double p = std::atan2(R(0, 2), R(2, 2));  // toes-down pitch of the sole
  ASSERT_NEAR(p, 0.6, 0.2);
  const double r = gains.contact_radius;
  const Vector3d toe = model::FramePose(m, d, m.humanoid().contact_frame[0][0]).p;
  const Vector3d cop = c.diagnostics().foot_cop[0];
  EXPECT_NEAR(cop.x(), toe.x() + r * std::sin(p), 1e-9) << "on the line of the sphere bottoms, r sin p ahead";
  EXPECT_NEAR(cop.z(), toe.z() + r * (std::cos(p) - 1), 1e-9);
  EXPECT_GT(r * std::sin(p), 0.004);  // what the URDF points alone would miss
}

TEST(MomentumController, StanceFootAccelerationIsZeroAndSwingFootFollowsThePd) {
  const Model& m = Robot();
  MomentumController c(m);
  const Eigen::VectorXd q = Standing(0.5);
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  Reference ref = HaltReference(q);
  ref.feet[1].constraint = FootConstraint::kFree;
  ref.feet[1].X_d.p += Vector3d(0.0, 0, 0.02);
  ASSERT_TRUE(c.Compute(q, v, ref));
  // The resulting vdot moves the stance sole with zero spatial acceleration.
  model::Data d(m);
  model::CalcForwardKinematics(m, d, q, v, c.vdot());
  const Vector6d a0 = d.A[m.humanoid().foot_body[0]];
  EXPECT_LT(a0.norm(), 1e-9);
  // And the swing sole accelerates upwards (towards its raised target).
  const Vector6d a1 = d.A[m.humanoid().foot_body[1]];
  EXPECT_GT(a1(5), 1.0);
}

// With Gains::dls_at_sole the legs' inverse is the leg's own wherever the
// robot stands: a swing leg with a stretched knee (inside the damping band,
// smallest singular value below dls_epsilon at its sole) and the same leg
// with the whole robot and its references 1.75 m ahead and 4 m up (the top
// of stairs_paper) get the same joint accelerations. Taken at the world
// origin (the default, as the gait was tuned) they differ: its linear rows
// grow with the distance from it, and so does the damping.
TEST(MomentumController, AtTheSoleTheLegsDampedInverseDoesNotDependOnWhereTheRobotStands) {
  const Model& m = Robot();
  const auto& hl = m.humanoid();
  Eigen::VectorXd q = Standing(0.5);
  const int knee = hl.leg_joints[0][model::HumanoidLayout::kKneeInLeg];
  q(Model::PositionIndex(knee)) = 0.15;  // the left leg nearly straight
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  const Vector3d shift(1.75, 0.0, 4.0);
  Eigen::VectorXd vdot[4];  // {origin, shifted} x {at the sole, at the world origin}
  for (int i = 0; i < 2; ++i) {
    Eigen::VectorXd qi = q;
    if (i == 1) qi.head<3>() += shift;
    model::Data d(m);
    model::CalcForwardKinematics(m, d, qi);
    // The leg's columns of the sole frame's Jacobian (world-aligned axes at the sole).
    Eigen::MatrixXd J_sole(6, m.nv());
    model::CalcFrameJacobian(m, d, hl.sole_frame[0], model::ReferenceFrame::kWorldAligned, J_sole);
    Matrix6d J_leg;
    for (int k = 0; k < 6; ++k)
      J_leg.col(k) = J_sole.col(Model::VelocityIndex(hl.leg_joints[0][static_cast<size_t>(k)]));
    const double sigma_min = Eigen::JacobiSVD<Matrix6d>(J_leg).singularValues()(5);
    ASSERT_LT(sigma_min, Gains().dls_epsilon) << "the stretched leg is inside the damping band";
    Reference ref = HaltReference(qi);
    ref.feet[0].constraint = FootConstraint::kFree;
    ref.feet[0].X_d.p += Vector3d(0.01, 0.01, 0.03);
    if (i == 1) {
      ref.icp_d += Vector3d(shift.x(), shift.y(), 0);
      ref.z_d += shift.z();
    }
    for (const bool at_sole : {true, false}) {
      Gains g;
      g.dls_at_sole = at_sole;
      MomentumController c(m, g);
      ASSERT_TRUE(c.Compute(qi, v, ref)) << c.diagnostics().reason;
      ExpectConsistent(c, i ? "shifted" : "at the origin");
      vdot[2 * i + (at_sole ? 0 : 1)] = c.vdot().tail(m.nv() - 6);
    }
  }
  EXPECT_LT((vdot[2] - vdot[0]).norm(), 1e-6 * vdot[0].norm()) << "at the sole: the same joint accelerations 4 m up";
  EXPECT_GT((vdot[3] - vdot[1]).norm(), 0.1 * vdot[1].norm()) << "at the world origin: not";
}

// The joint-limit bounds on (as by default, 300 rad/s^2) and off.
Gains WithLimitBounds(bool on) {
  Gains g;
  g.limit_deceleration = on ? 300.0 : 0.0;
  return g;
}

// Joint-limit avoidance: a joint braking at its bound from any speed stops
// short of its limit (a 1 kHz double integrator, pushed toward the limit by
// a large free acceleration), and far from the limit the bound is loose.
TEST(JointLimits, BrakingAtTheBoundStopsShortOfTheLimit) {
  const Gains G = WithLimitBounds(true);
  for (double v0 : {0.5, 3.0, 10.0, 12.0}) {
    double q = 0.0, v = v0, q_max = q;
    for (int k = 0; k < 2000; ++k) {
      double lo, hi;
      JointLimitAccelerationBounds(G, -2.4, 0.6, q, v, lo, hi);
      const double a = std::clamp(500.0, lo, hi);
      v += a * 1e-3;
      q += v * 1e-3;
      q_max = std::max(q_max, q);
    }
    EXPECT_LT(q_max, 0.6) << "from " << v0 << " rad/s";
    EXPECT_GT(q_max, 0.6 - G.limit_margin - 0.01) << "it gets there";
  }
  double lo, hi;
  JointLimitAccelerationBounds(G, -2.4, 0.6, -1.0, 1.0, lo, hi);
  EXPECT_GT(hi, 1000.0);
  EXPECT_LT(lo, -1000.0);
  JointLimitAccelerationBounds(WithLimitBounds(false), -2.4, 0.6, 0.6, 5.0, lo, hi);
  EXPECT_TRUE(std::isinf(hi) && std::isinf(lo));
}

// A swing leg's hip extending fast near its stop while its foot task pulls
// it on: the hip's acceleration is held at its bound, the other five joints
// take the foot task, and the accelerations stay compatible with the
// desired momentum rate (zero inverse-dynamics residual). Without the bound
// the hip accelerates into its stop.
TEST(MomentumController, ASwingLegJointNearItsLimitIsHeldAtItsBound) {
  const Model& m = Robot();
  const int hip = m.FindJoint("r_hip_pitch");
  ASSERT_GE(hip, 0);
  const double upper = m.joints()[static_cast<size_t>(hip)].upper;
  Eigen::VectorXd q = Standing(0.5);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  q(Model::PositionIndex(hip)) = upper - 0.03;  // the right leg behind, as at a long step's lift-off
  v(Model::VelocityIndex(hip)) = 4.0;
  Reference ref = HaltReference(q);
  ref.feet[1].constraint = FootConstraint::kFree;
  ref.feet[1].X_d.p += Vector3d(-0.3, 0, 0.1);  // pulled back and up, at the sole's own speed: on into the stop
  model::Data moving(m);
  model::CalcForwardKinematics(m, moving, q, v);
  ref.feet[1].V_d = model::FrameVelocity(m, moving, m.humanoid().sole_frame[1], model::ReferenceFrame::kWorldAligned);
  ref.feet[0].constraint = FootConstraint::kFlat;
  MomentumController free_leg(m, WithLimitBounds(false));
  ASSERT_TRUE(free_leg.Compute(q, v, ref)) << free_leg.diagnostics().reason;
  MomentumController c(m, WithLimitBounds(true));
  ASSERT_TRUE(c.Compute(q, v, ref)) << c.diagnostics().reason;
  double lo, hi;
  JointLimitAccelerationBounds(c.gains(), m.joints()[static_cast<size_t>(hip)].lower, upper,
                               q(Model::PositionIndex(hip)), v(Model::VelocityIndex(hip)), lo, hi);
  ASSERT_LT(hi, 0.0) << "4 rad/s, 0.03 rad from the stop: braking";
  EXPECT_GT(free_leg.vdot()(Model::VelocityIndex(hip)), hi) << "the foot task alone drives the hip on";
  EXPECT_NEAR(c.vdot()(Model::VelocityIndex(hip)), hi, 1e-9);
  const auto& leg = m.humanoid().leg_joints[1];
  const int k = static_cast<int>(std::find(leg.begin(), leg.end(), hip) - leg.begin());
  EXPECT_TRUE(c.limit_clamped()[1][static_cast<size_t>(k)]);
  EXPECT_FALSE(free_leg.limit_clamped()[1][static_cast<size_t>(k)]);
  ExpectConsistent(c, "a swing hip held at its limit bound");
  // The stance sole still has zero spatial acceleration.
  model::Data d(m);
  model::CalcForwardKinematics(m, d, q, v, c.vdot());
  EXPECT_LT(d.A[m.humanoid().foot_body[0]].norm(), 1e-9);
  // And a tick that clamps allocates nothing either.
  const long before = testkit::HeapAllocationCount();
  for (int i = 0; i < 100; ++i) c.Compute(q, v, ref);
  EXPECT_EQ(testkit::HeapAllocationCount() - before, 0);
  EXPECT_TRUE(c.limit_clamped()[1][static_cast<size_t>(k)]);
}

TEST(MomentumController, FallsBackToSafeModeOnBadInput) {
  const Model& m = Robot();
  MomentumController c(m);
  const Eigen::VectorXd q = Standing();
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  Reference ref = HaltReference(q);
  ref.feet[0].constraint = ref.feet[1].constraint = FootConstraint::kFree;
  EXPECT_FALSE(c.Compute(q, v, ref));
  EXPECT_EQ(c.diagnostics().mode, Mode::kSafeDamping);
  EXPECT_STREQ(c.diagnostics().reason, "no foot in support: the wrench is infeasible");
  EXPECT_EQ(c.tau().norm(), 0.0);
  Eigen::VectorXd bad = q;
  bad(9) = std::nan("");
  EXPECT_FALSE(c.Compute(bad, v, HaltReference(q)));
  EXPECT_TRUE(c.tau().allFinite());
}

TEST(MomentumController, ATickAllocatesNothing) {
  const Model& m = Robot();
  MomentumController c(m);
  const Eigen::VectorXd q = Standing();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  v(3) = 0.1;
  const Reference ref = HaltReference(q);
  ASSERT_TRUE(c.Compute(q, v, ref));  // warm-up
  Gains delayed_gains;
  delayed_gains.actuation_delay = 1e-3;  // the pipelined plant's: predicts the state (and copies the reference)
  MomentumController delayed(m, delayed_gains);
  ASSERT_TRUE(delayed.Compute(q, v, ref));
  ASSERT_TRUE(delayed.Compute(q, v, ref));  // warm-up of the prediction
  const long before = testkit::HeapAllocationCount();
  for (int i = 0; i < 100; ++i) c.Compute(q, v, ref);
  for (int i = 0; i < 100; ++i) delayed.Compute(q, v, ref);
  EXPECT_EQ(testkit::HeapAllocationCount() - before, 0);
}

// actuation_delay: a tick controls the state one delay ahead, carried
// forward by the accelerations the previous tick commanded, against the
// reference moved along its own rates; the first tick (and the first after
// a damped one) has no commanded acceleration and controls the state as read.
TEST(MomentumController, ActuationDelayControlsThePredictedStateAndReference) {
  const Model& m = Robot();
  constexpr double kDelay = 1e-3;
  Gains delayed_gains;
  delayed_gains.actuation_delay = kDelay;
  MomentumController plain(m), delayed(m, delayed_gains);
  const Eigen::VectorXd q = Standing(0.5);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  v(0) = 0.05;  // base drifting forward and rolling a little
  v(3) = 0.2;
  Reference ref = HaltReference(q);
  ref.icp_velocity_d = Vector3d(0.3, -0.1, 0);
  ref.feet[1].constraint = FootConstraint::kFree;
  ref.feet[1].V_d << 0, 0.5, 0, 0.4, 0, 0.2;
  ref.feet[1].A_ff << 0, 0, 0, 1.0, 0, -2.0;
  ASSERT_TRUE(plain.Compute(q, v, ref));
  ASSERT_TRUE(delayed.Compute(q, v, ref));
  EXPECT_LT((plain.tau() - delayed.tau()).norm(), 1e-12) << "the first tick has nothing to predict with";
  const Eigen::VectorXd a = delayed.vdot();

  // The prediction by hand: q (+) (v + a dt/2) dt, v + a dt, the reference along its rates.
  Eigen::VectorXd q1(m.nq());
  model::Integrate(m, q, v + 0.5 * kDelay * a, kDelay, q1);
  const Eigen::VectorXd v1 = v + kDelay * a;
  Reference ref1 = ref;
  ref1.icp_d += kDelay * ref.icp_velocity_d;
  const Vector3d w = ref.feet[1].V_d.head<3>();
  ref1.feet[1].X_d.p += kDelay * ref.feet[1].V_d.tail<3>() + 0.5 * kDelay * kDelay * ref.feet[1].A_ff.tail<3>();
  ref1.feet[1].X_d.R = Eigen::AngleAxisd(w.norm() * kDelay, w.normalized()).toRotationMatrix() * ref.feet[1].X_d.R;
  ref1.feet[1].V_d += kDelay * ref.feet[1].A_ff;
  ASSERT_TRUE(plain.Compute(q1, v1, ref1));
  ASSERT_TRUE(delayed.Compute(q, v, ref));
  EXPECT_LT((plain.tau() - delayed.tau()).norm(), 1e-9 * plain.tau().norm());
  // Not the same as controlling the state as read.
  MomentumController again(m);
  ASSERT_TRUE(again.Compute(q, v, ref));
  ASSERT_TRUE(again.Compute(q, v, ref));
  EXPECT_GT((again.tau() - delayed.tau()).norm(), 1e-3);

  // A damped tick leaves no commanded acceleration: the next reads the state as is.
  Reference none = ref;
  none.feet[0].constraint = none.feet[1].constraint = FootConstraint::kFree;
  EXPECT_FALSE(delayed.Compute(q, v, none));
  EXPECT_FALSE(again.Compute(q, v, none));
  ASSERT_TRUE(delayed.Compute(q, v, ref));
  ASSERT_TRUE(again.Compute(q, v, ref));
  EXPECT_LT((again.tau() - delayed.tau()).norm(), 1e-12);
}

// eq. (14)/(15): with a constant pseudo-CMP the closed form matches RK4.
TEST(Icp, ClosedFormMatchesIntegration) {
  const Eigen::Vector2d r_pcmp(0.03, -0.02), r0(0.05, 0.01);
  const double omega0 = 3.1;
  Eigen::Vector2d r = r0;
  const double dt = 1e-4;
  for (int k = 0; k < 5000; ++k) {  // 0.5 s
    const auto f = [&](const Eigen::Vector2d& x) { return IcpVelocity(x, r_pcmp, omega0); };
    const Eigen::Vector2d k1 = f(r), k2 = f(r + dt / 2 * k1), k3 = f(r + dt / 2 * k2), k4 = f(r + dt * k3);
    r += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  EXPECT_LT((r - IcpAfter(r0, r_pcmp, omega0, 0.5)).norm(), 1e-12);
  // The ICP diverges away from the pseudo-CMP.
  EXPECT_GT((r - r_pcmp).norm(), (r0 - r_pcmp).norm());
}

// DepthInside is a lower bound on the friction lever: for two loaded points
// a distance L apart and a CoP s from one, the largest normal torque friction
// can hold is mu F 2 s (L - s) / L (each point's load times its distance to
// the CoP), at least mu F min(s, L - s), equal at the middle.
TEST(Support, DepthInsideIsALowerBoundOnTheFrictionLever) {
  Polygon line;
  line.Add(Vec2(0.1, 0.05));
  line.Add(Vec2(0.1, -0.05));
  const double L = 0.1;
  for (double s = 0; s <= L + 1e-12; s += 0.005) {
    const Vec2 cop(0.1, 0.05 - s);
    const double exact = 2 * s * (L - s) / L;  // per unit mu F
    EXPECT_LE(DepthInside(line, cop), exact + 1e-12) << s;
    EXPECT_NEAR(DepthInside(line, cop), std::min(s, L - s), 1e-12) << s;
  }
  EXPECT_NEAR(DepthInside(line, Vec2(0.1, 0.0)), 2 * 0.05 * 0.05 / L, 1e-12);
  EXPECT_EQ(DepthInside(line, Vec2(0.1, 0.08)), 0.0);  // beyond an end
  // A 22 x 10 cm sole: the nearest edge.
  Polygon sole;
  for (double x : {0.15, -0.07})
    for (double y : {0.05, -0.05}) sole.Add(Vec2(x, y));
  sole = ConvexHull(sole);
  EXPECT_NEAR(DepthInside(sole, Vec2(0.04, 0.0)), 0.05, 1e-12);
  EXPECT_NEAR(DepthInside(sole, Vec2(0.13, 0.01)), 0.02, 1e-12);
  EXPECT_EQ(DepthInside(sole, Vec2(0.2, 0.0)), 0.0);
  Polygon point;
  point.Add(Vec2(0, 0));
  EXPECT_EQ(DepthInside(point, Vec2(0, 0)), 0.0);
}

TEST(Support, HullProjectionAndFig3Distribution) {
  // Two flat feet side by side: left at y = +0.1, right at y = -0.1, 22 x 10 cm.
  auto foot = [](double y) {
    Polygon p;
    for (double x : {0.15, -0.07})
      for (double dy : {0.05, -0.05}) p.Add(Vec2(x, y + dy));
    return ConvexHull(p);
  };
  const Polygon l = foot(0.1), r = foot(-0.1);
  EXPECT_EQ(l.n, 4);
  EXPECT_TRUE(Contains(l, Vec2(0.0, 0.1)));
  EXPECT_FALSE(Contains(l, Vec2(0.2, 0.1)));
  EXPECT_TRUE(Project(l, Vec2(0.3, 0.1)).isApprox(Vec2(0.15, 0.1)));
  // Desired CoP midway: each foot's CoP at its own centre line, w = 0.5.
  CopDistribution d = DistributeCop(l, r, Vec2(0.04, 0.0));
  EXPECT_TRUE(d.ok);
  EXPECT_NEAR(d.w, 0.5, 1e-12);
  EXPECT_NEAR(d.cop0.y(), 0.1, 1e-12);
  EXPECT_NEAR(d.cop1.y(), -0.1, 1e-12);
  EXPECT_NEAR(d.cop0.x(), 0.04, 1e-12);  // parallel edges: L_CoP parallel to them
  // Desired CoP in the left foot beyond its centre: the left CoP is the desired one, w = 1.
  d = DistributeCop(l, r, Vec2(0.04, 0.13));
  EXPECT_NEAR(d.cop0.y(), 0.13, 1e-12);
  EXPECT_NEAR(d.w, 1.0, 1e-12);
  // Staggered feet: the pseudo-CoP w cop0 + (1 - w) cop1 is the desired CoP.
  Polygon l2;
  for (const Vec2& p : l.v) l2.Add(p + Vec2(0.15, 0));
  l2.n = 4;
  const Vec2 want(0.1, 0.02);
  d = DistributeCop(ConvexHull(l2), r, want);
  EXPECT_TRUE(d.ok);
  EXPECT_LT((d.w * d.cop0 + (1 - d.w) * d.cop1 - want).norm(), 1e-9);
  EXPECT_TRUE(Contains(ConvexHull(l2), d.cop0, 1e-9));
  EXPECT_TRUE(Contains(r, d.cop1, 1e-9));
}

// A desired CoP on a bridge between the feet (where the support polygon's
// projection puts one whenever the ICP asks for more than the feet give
// there): with Gains::cop_on_edge the split is that bridge's ends, the same
// wherever the feet are; with exact comparisons (the default) L_CoP runs
// along the bridge and touches or misses each foot's corner by rounding.
TEST(DistributeCop, ADesiredCopOnABridgeSplitsTheSameWhereverTheFeetAre) {
  std::srand(5);
  int differs_exact = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Polygon f0, f1;
    const Vec2 c0 = 0.02 * Vec2::Random() + Vec2(0, 0.1), c1 = 0.02 * Vec2::Random() - Vec2(0, 0.1);
    const double a0 = 0.05 * Eigen::Matrix<double, 1, 1>::Random()(0),
                 a1 = 0.05 * Eigen::Matrix<double, 1, 1>::Random()(0);
    for (const Vec2& corner : {Vec2(0.15, 0.05), Vec2(0.15, -0.05), Vec2(-0.1, 0.05), Vec2(-0.1, -0.05)}) {
      f0.Add(c0 + Eigen::Rotation2Dd(a0) * corner);
      f1.Add(c1 + Eigen::Rotation2Dd(a1) * corner);
    }
    Polygon all;
    for (int k = 0; k < 4; ++k) {
      all.Add(f0[k]);
      all.Add(f1[k]);
    }
    // Asked for far ahead between the feet: the support polygon's projection puts it on the front bridge.
    const Vec2 desired = Project(ConvexHull(all), Vec2(0.5, 0.2 * Eigen::Matrix<double, 1, 1>::Random()(0)));
    for (const double on_edge : {1e-9, 0.0}) {
      const CopDistribution d = DistributeCop(ConvexHull(f0), ConvexHull(f1), desired, on_edge);
      for (const double shift : {2.0, 3.0, 8.0, 9.0, -9.0}) {
        Polygon g0, g1;
        const Vec2 s(shift, 0.5 * shift);
        for (int k = 0; k < 4; ++k) {
          g0.Add(f0[k] + s);
          g1.Add(f1[k] + s);
        }
        const CopDistribution e = DistributeCop(ConvexHull(g0), ConvexHull(g1), desired + s, on_edge);
        const double err = (e.cop0 - s - d.cop0).norm() + (e.cop1 - s - d.cop1).norm() + std::abs(e.w - d.w);
        if (on_edge > 0) {
          ASSERT_LT(err, 1e-9) << "trial " << trial << " shift " << shift;
          // The feet's CoPs reproduce the desired one (eq. 18), each on its foot.
          EXPECT_LT((e.w * e.cop0 + (1 - e.w) * e.cop1 - desired - s).norm(), 1e-9) << trial;
          EXPECT_TRUE(Contains(ConvexHull(g0), e.cop0, 1e-9)) << trial;
          EXPECT_TRUE(Contains(ConvexHull(g1), e.cop1, 1e-9)) << trial;
        } else if (err > 1e-6) {
          ++differs_exact;
        }
      }
    }
  }
  EXPECT_GT(differs_exact, 0) << "exact comparisons: some split follows the rounding of the position";
}

// The whole controller: random stances (joints within 0.05 rad of standing,
// random velocities) and the same stance with the robot and its references
// moved 2-9 m: with Gains::cop_on_edge the same torques to 1e-6 N m; with
// exact comparisons one of these stances does not get them.
TEST(MomentumController, WithCopOnEdgeTheSameStanceFarFromTheOriginGetsTheSameTorques) {
  const Model& m = Robot();
  std::srand(3);
  double worst[2] = {0, 0};  // {cop_on_edge, exact}
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q0 = Standing(0.4, 0.0);
    Eigen::VectorXd dq = 0.05 * Eigen::VectorXd::Random(m.nq());
    dq.head<3>().setZero();
    q0 += dq;
    q0.segment<4>(3).normalize();
    const Eigen::VectorXd v0 = 0.2 * Eigen::VectorXd::Random(m.nv());
    const Reference ref0 = HaltReference(Standing(0.4, 0.0));
    for (const bool on_edge : {true, false}) {
      Gains g;
      g.cop_on_edge = on_edge ? 1e-9 : 0.0;
      Eigen::VectorXd tau0;
      for (const double x : {0.0, 2.0, 3.0, 8.0, 9.0}) {
        Eigen::VectorXd q = q0, v = v0;
        q(0) += x;
        // The base twist is spatial at the world origin: the same motion there moved by x.
        v.segment<3>(3) -= v0.head<3>().cross(Vector3d(x, 0, 0));
        Reference ref = ref0;
        ref.icp_d.x() += x;
        for (int f = 0; f < 2; ++f) ref.feet[f].X_d.p.x() += x;
        MomentumController c(m, g);
        ASSERT_TRUE(c.Compute(q, v, ref)) << c.diagnostics().reason;
        if (x == 0.0) {
          tau0 = c.tau();
        } else {
          worst[on_edge ? 0 : 1] = std::max(worst[on_edge ? 0 : 1], (c.tau() - tau0).norm());
        }
      }
    }
  }
  EXPECT_LT(worst[0], 1e-6) << "N m";
  EXPECT_GT(worst[1], 1.0) << "N m: exact comparisons";
}

}  // namespace
}  // namespace toehold::controller
