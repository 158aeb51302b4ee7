// Rigid-body algorithms against independent computations: CRBA vs RNEA,
// momentum body by body, finite differences of kinematics and momentum,
// forward/inverse dynamics consistency, momentum conservation in free flight.
#include <gtest/gtest.h>

#include "test_util.hpp"

namespace toehold::model {
namespace {

using test::MakeRandomState;
using test::RandomState;
using test::RelativeError;
using test::Robot;

constexpr int kStates = 100;

TEST(Dynamics, RneaDifferenceIsMassMatrixTimesAcceleration) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(1);
  for (int s = 0; s < kStates; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    Eigen::VectorXd full(m.nv()), bias(m.nv());
    CalcInverseDynamics(m, d, st.q, st.v, st.vdot);
    full << d.base_wrench, d.tau;
    CalcInverseDynamics(m, d, st.q, st.v, Eigen::VectorXd::Zero(m.nv()));
    bias << d.base_wrench, d.tau;
    CalcMassMatrix(m, d, st.q);
    const Eigen::VectorXd Mv = d.M * st.vdot;
    EXPECT_LT((full - bias - Mv).norm() / Mv.norm(), 1e-9) << "state " << s;
    EXPECT_LT((d.M - d.M.transpose()).norm(), 1e-12);
  }
}

TEST(Dynamics, MassMatrixIsPositiveDefiniteAndCarriesTotalMass) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(2);
  for (int s = 0; s < 20; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    CalcMassMatrix(m, d, st.q);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(d.M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0);
    EXPECT_NEAR(d.M(3, 3), 100.51, 1e-9);
  }
}

// Kinematics at q - h v, q and q + h v (for central differences along v).
struct KinematicsAround {
  Data dm, d0, dp;
  KinematicsAround(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v, double h) : dm(m), d0(m), dp(m) {
    Eigen::VectorXd qp(m.nq()), qm(m.nq());
    Integrate(m, q, v, h, qp);
    Integrate(m, q, v, -h, qm);
    CalcForwardKinematics(m, dp, qp);
    CalcForwardKinematics(m, dm, qm);
    CalcForwardKinematics(m, d0, q);
  }
};

// Body by body, from finite differences of each link's CoM position and
// orientation only (no twists from the model).
Vector6d CentroidalMomentumByFiniteDifferences(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  const double h = 1e-6;
  const KinematicsAround k(m, q, v, h);
  const Data &dp = k.dp, &dm = k.dm, &d0 = k.d0;
  Vector3d r = Vector3d::Zero();
  for (int b = 0; b < m.nb(); ++b) r += m.bodies()[b].inertia.m * d0.X_WB[b].Apply(m.bodies()[b].inertia.Com());
  r /= m.total_mass();
  Vector6d hc = Vector6d::Zero();
  for (int b = 0; b < m.nb(); ++b) {
    const SpatialInertia& I = m.bodies()[b].inertia;
    const Vector3d c = d0.X_WB[b].Apply(I.Com());
    const Vector3d cdot = (dp.X_WB[b].Apply(I.Com()) - dm.X_WB[b].Apply(I.Com())) / (2 * h);
    const Vector3d omega = LogSO3(dp.X_WB[b].R * dm.X_WB[b].R.transpose()) / (2 * h);
    const Matrix3d R = d0.X_WB[b].R;
    hc.head<3>() += R * I.RotationalInertiaAboutCom() * R.transpose() * omega + (c - r).cross(I.m * cdot);
    hc.tail<3>() += I.m * cdot;
  }
  return hc;
}

TEST(Dynamics, CentroidalMomentumMatrixMatchesMomentumBodyByBody) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(3);
  for (int s = 0; s < 20; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    CalcCentroidalMomentumMatrix(m, d, st.q, st.v);
    const Vector6d expected = CentroidalMomentumByFiniteDifferences(m, st.q, st.v);
    EXPECT_LT(RelativeError(d.Ag * st.v, expected), 1e-6) << (d.Ag * st.v).transpose() << "\n" << expected.transpose();
    // The same through the twist-based total momentum about the world origin.
    Vector6d hw = CalcWorldMomentum(m, d, st.q, st.v);
    hw.head<3>() -= d.com.cross(hw.tail<3>());
    EXPECT_LT(RelativeError(hw, d.Ag * st.v), 1e-12);
  }
}

TEST(Dynamics, CentroidalMomentumRateMatchesFiniteDifferences) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(4);
  const double h = 1e-5;
  for (int s = 0; s < 20; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    CalcCentroidalMomentumMatrix(m, d, st.q, st.v);
    const Vector6d predicted = d.Ag * st.vdot + d.Agdot_v;
    // q(t), v(t) = v + vdot t to second order; h(t) = A(q(t)) v(t).
    Vector6d hpm[2];
    for (int k = 0; k < 2; ++k) {
      const double t = k == 0 ? h : -h;
      Eigen::VectorXd q_t(m.nq());
      Integrate(m, st.q, st.v + 0.5 * t * st.vdot, t, q_t);
      const Eigen::VectorXd v_t = st.v + t * st.vdot;
      CalcCentroidalMomentumMatrix(m, d, q_t, v_t);
      hpm[k] = d.Ag * v_t;
    }
    const Vector6d fd = (hpm[0] - hpm[1]) / (2 * h);
    EXPECT_LT(RelativeError(fd, predicted), 1e-6) << fd.transpose() << "\n" << predicted.transpose();
  }
}

TEST(Dynamics, CenterOfMassJacobianMatchesFiniteDifferences) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(5);
  for (int s = 0; s < 20; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    CalcCenterOfMass(m, d, st.q, st.v);
    const Vector3d rdot = d.com_velocity;
    EXPECT_LT((d.J_com * st.v - rdot).norm(), 1e-12);
    const double h = 1e-6;
    Eigen::VectorXd qp(m.nq()), qm(m.nq());
    Integrate(m, st.q, st.v, h, qp);
    Integrate(m, st.q, st.v, -h, qm);
    CalcCenterOfMass(m, d, qp, st.v);
    const Vector3d rp = d.com;
    CalcCenterOfMass(m, d, qm, st.v);
    EXPECT_LT(RelativeError((rp - d.com) / (2 * h), rdot), 1e-7);
  }
}

// Twist of a frame from finite differences of its pose, in the three conventions.
Vector6d FrameTwistFd(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v, int frame, ReferenceFrame ref,
                      double h) {
  const KinematicsAround k(m, q, v, h);
  const Data &dp = k.dp, &dm = k.dm, &d0 = k.d0;
  const Transform Xp = FramePose(m, dp, frame), Xm = FramePose(m, dm, frame), X0 = FramePose(m, d0, frame);
  const Vector3d omega = LogSO3(Xp.R * Xm.R.transpose()) / (2 * h);
  const Vector3d pdot = (Xp.p - Xm.p) / (2 * h);
  Vector6d out;
  switch (ref) {
    case ReferenceFrame::kWorldAligned:
      out << omega, pdot;
      break;
    case ReferenceFrame::kWorld:
      out << omega, pdot - omega.cross(X0.p);
      break;
    case ReferenceFrame::kBody:
      out << X0.R.transpose() * omega, X0.R.transpose() * pdot;
      break;
  }
  return out;
}

TEST(Kinematics, FrameJacobiansMatchFiniteDifferencesOfForwardKinematics) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(6);
  Eigen::MatrixXd J(6, m.nv());
  const HumanoidLayout& hl = m.humanoid();
  const int frames[] = {hl.sole_frame[0], hl.sole_frame[1],         hl.contact_frame[0][1],
                        hl.imu_frame,     m.FindFrame("l_forearm"), m.FindFrame("head")};
  for (int s = 0; s < 10; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    CalcForwardKinematics(m, d, st.q, st.v);
    for (int f : frames) {
      for (ReferenceFrame ref : {ReferenceFrame::kWorld, ReferenceFrame::kWorldAligned, ReferenceFrame::kBody}) {
        CalcFrameJacobian(m, d, f, ref, J);
        const Vector6d fd = FrameTwistFd(m, st.q, st.v, f, ref, 1e-6);
        EXPECT_LT(RelativeError(J * st.v, fd), 1e-7) << m.frames()[f].name << " ref " << static_cast<int>(ref);
        EXPECT_LT(RelativeError(FrameVelocity(m, d, f, ref), J * st.v), 1e-12);
      }
    }
  }
}

TEST(Kinematics, JacobianDotTimesVMatchesFiniteDifferences) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(7);
  Eigen::MatrixXd Jp(6, m.nv()), Jm(6, m.nv());
  const HumanoidLayout& hl = m.humanoid();
  const double h = 1e-6;
  for (int s = 0; s < 10; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    Eigen::VectorXd qp(m.nq()), qm(m.nq());
    Integrate(m, st.q, st.v, h, qp);
    Integrate(m, st.q, st.v, -h, qm);
    for (int f : {hl.sole_frame[0], hl.contact_frame[1][2], m.FindFrame("r_forearm")}) {
      for (ReferenceFrame ref : {ReferenceFrame::kWorld, ReferenceFrame::kWorldAligned, ReferenceFrame::kBody}) {
        // With v constant along the path, d/dt (J v) = Jdot v.
        CalcForwardKinematics(m, d, qp, st.v);
        CalcFrameJacobian(m, d, f, ref, Jp);
        CalcForwardKinematics(m, d, qm, st.v);
        CalcFrameJacobian(m, d, f, ref, Jm);
        const Vector6d fd = (Jp - Jm) * st.v / (2 * h);
        CalcForwardKinematics(m, d, st.q, st.v);
        EXPECT_LT(RelativeError(CalcFrameJacobianDotTimesV(m, d, f, ref), fd), 1e-6)
            << m.frames()[f].name << " ref " << static_cast<int>(ref);
      }
    }
  }
}

// The paper's J_i^{w,p}: foot twist relative to the pelvis (eq. 28) from the
// leg joints alone, and its Jdot v.
TEST(Kinematics, LegJacobianGivesFootTwistRelativeToPelvis) {
  const Model& m = Robot();
  Data d(m);
  std::mt19937 rng(8);
  const HumanoidLayout& hl = m.humanoid();
  Eigen::MatrixXd J(6, m.nv()), Jp(6, m.nv()), Jm(6, m.nv());
  Matrix6d Jl, Jlp, Jlm;
  const double h = 1e-6;
  for (int s = 0; s < 10; ++s) {
    const RandomState st = MakeRandomState(m, rng);
    for (int foot = 0; foot < 2; ++foot) {
      Vector6d vl;
      for (int k = 0; k < 6; ++k) vl(k) = st.v(Model::VelocityIndex(hl.leg_joints[foot][k]));
      CalcForwardKinematics(m, d, st.q, st.v);
      CalcLegJacobian(m, d, foot, Jl);
      CalcFrameJacobian(m, d, hl.sole_frame[foot], ReferenceFrame::kWorld, J);
      const Vector6d T_foot = J * st.v;
      EXPECT_LT(RelativeError(Jl * vl, T_foot - st.v.head<6>()), 1e-12);  // eq. (28)
      const Vector6d jdv = CalcLegJacobianDotTimesV(m, d, foot, st.v);
      Eigen::VectorXd qp(m.nq()), qm(m.nq());
      Integrate(m, st.q, st.v, h, qp);
      Integrate(m, st.q, st.v, -h, qm);
      CalcForwardKinematics(m, d, qp, st.v);
      CalcLegJacobian(m, d, foot, Jlp);
      CalcForwardKinematics(m, d, qm, st.v);
      CalcLegJacobian(m, d, foot, Jlm);
      EXPECT_LT(RelativeError(jdv, (Jlp - Jlm) * vl / (2 * h)), 1e-6);
    }
  }
}

TEST(Dynamics, ForwardThenInverseDynamicsReturnsTheTorques) {
  Model m = Robot();
  for (const Vector3d& g : {Vector3d(0, 0, 0), Vector3d(0, 0, -9.81)}) {
    m.set_gravity(g);
    Data d(m);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-50, 50);
    for (int s = 0; s < kStates; ++s) {
      const RandomState st = MakeRandomState(m, rng);
      const Eigen::VectorXd tau = Eigen::VectorXd::NullaryExpr(m.nj(), [&] { return u(rng); });
      ExternalWrench push{m.FindBody("torso"), Vector6d::Zero()};
      if (g.norm() > 0) push.W << 1, -2, 3, 40, -50, 60;
      CalcForwardDynamics(m, d, st.q, st.v, tau, {&push, 1});
      const Eigen::VectorXd vdot = d.vdot;
      CalcInverseDynamics(m, d, st.q, st.v, vdot, {&push, 1});
      EXPECT_LT((d.tau - tau).norm() / tau.norm(), 1e-9);
      EXPECT_LT(d.base_wrench.norm(), 1e-8 * std::max(1.0, tau.norm()));
    }
  }
}

// With external wrenches only at the feet equal to the gravity load, RNEA's
// base residual vanishes: the paper's compatibility condition (section IV-D).
TEST(Dynamics, ExternalWrenchesEnterTheBaseResidual) {
  const Model& m = Robot();
  Data d(m);
  Eigen::VectorXd q = m.NeutralConfiguration();
  q(2) = 1.08;
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  CalcInverseDynamics(m, d, q, v, v);
  const Vector6d W_gravity_support = d.base_wrench;  // what the base would have to supply
  CalcCenterOfMass(m, d, q, v);
  // Two vertical forces under the soles that support m g about the CoM.
  const HumanoidLayout& hl = m.humanoid();
  ExternalWrench f[2];
  for (int i = 0; i < 2; ++i) {
    const Transform sole = FramePose(m, d, hl.sole_frame[i]);
    Vector6d W_at = Vector6d::Zero();
    W_at(5) = 0.5 * m.total_mass() * 9.81;
    // Put the CoP under the CoM in x so the moments balance.
    f[i] = {hl.foot_body[i], WrenchAtPointToWorld(Vector3d(d.com.x(), sole.p.y(), sole.p.z()), W_at)};
  }
  CalcInverseDynamics(m, d, q, v, v, f);
  EXPECT_LT(d.base_wrench.norm(), 1e-9 * W_gravity_support.norm());
}

// Free flight, no gravity: momentum about the world origin is constant under
// any internal torques. RK4 with 0.1 ms steps for 1 s.
TEST(Dynamics, FreeFloatingMomentumIsConserved) {
  Model m = Robot();
  m.set_gravity(Vector3d::Zero());
  Data d(m);
  std::mt19937 rng(10);
  RandomState st = MakeRandomState(m, rng);
  st.v *= 0.5;
  const Eigen::VectorXd q_target = MakeRandomState(m, rng).q;
  auto torque = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    // Joint PD towards another pose: internal torques only.
    return Eigen::VectorXd(50.0 * (q_target.tail(m.nj()) - q.tail(m.nj())) - 5.0 * v.tail(m.nj()));
  };
  auto accel = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    CalcForwardDynamics(m, d, q, v, torque(q, v));
    return Eigen::VectorXd(d.vdot);
  };
  const Vector6d h0 = CalcWorldMomentum(m, d, st.q, st.v);
  const double dt = 1e-4;
  Eigen::VectorXd q = st.q, v = st.v, qt(m.nq());
  for (int k = 0; k < 10000; ++k) {
    const Eigen::VectorXd a1 = accel(q, v);
    const Eigen::VectorXd v1 = v;
    Integrate(m, q, v1, dt / 2, qt);
    const Eigen::VectorXd v2 = v + dt / 2 * a1;
    const Eigen::VectorXd a2 = accel(qt, v2);
    Integrate(m, q, v2, dt / 2, qt);
    const Eigen::VectorXd v3 = v + dt / 2 * a2;
    const Eigen::VectorXd a3 = accel(qt, v3);
    Integrate(m, q, v3, dt, qt);
    const Eigen::VectorXd v4 = v + dt * a3;
    const Eigen::VectorXd a4 = accel(qt, v4);
    Integrate(m, q, (v1 + 2 * v2 + 2 * v3 + v4) / 6, dt, qt);
    q = qt;
    v += dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
  }
  const Vector6d h1 = CalcWorldMomentum(m, d, q, v);
  EXPECT_LT((h1 - h0).norm() / h0.norm(), 1e-6) << h0.transpose() << "\n" << h1.transpose();
  // The robot really moved internally.
  EXPECT_GT((q.tail(m.nj()) - st.q.tail(m.nj())).norm(), 0.1);
}

}  // namespace
}  // namespace toehold::model
