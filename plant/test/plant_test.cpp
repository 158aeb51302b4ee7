// The ODE plant against model/: joint trajectories in the air (catches the
// hinge sign trap), joint stops at the URDF limits, standing under RNEA
// gravity compensation, a passive fall, momentum in free flight, determinism.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "robot_fixtures.hpp"
#include "standing_controller.hpp"
#include "toehold/plant/mock_robot.hpp"
#include "toehold/plant/ode_plant.hpp"

namespace toehold::plant {
namespace {

using model::Model;
using model::Vector3d;
using model::Vector6d;

using testkit::Robot;

Eigen::VectorXd StandingPose(const Model& m, double knee = 0.4, double sink = 0.0) {
  Eigen::VectorXd q = testkit::StandingPose(m, knee, sink);
  for (const char* side : {"l_elbow", "r_elbow"}) q(Model::PositionIndex(m.FindJoint(side))) = -0.3;
  return q;
}

// Joint PD torques towards q_d (held over one tick, like a controller's command).
Eigen::VectorXd Pd(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& q_d,
                   double kp, double kd) {
  return kp * (q_d.tail(m.nj()) - q.tail(m.nj())) - kd * v.tail(m.nj());
}

void Rk4Step(const Model& m, model::Data& d, Eigen::VectorXd& q, Eigen::VectorXd& v, const Eigen::VectorXd& tau,
             double dt) {
  Eigen::VectorXd qt(m.nq());
  auto acc = [&](const Eigen::VectorXd& qq, const Eigen::VectorXd& vv) {
    model::CalcForwardDynamics(m, d, qq, vv, tau);
    return Eigen::VectorXd(d.vdot);
  };
  const Eigen::VectorXd a1 = acc(q, v);
  const Eigen::VectorXd v1 = v, v2 = v + dt / 2 * a1;
  model::Integrate(m, q, v2, dt / 2, qt);
  const Eigen::VectorXd a2 = acc(qt, v2);
  const Eigen::VectorXd v3 = v + dt / 2 * a2;
  model::Integrate(m, q, v3, dt / 2, qt);
  const Eigen::VectorXd a3 = acc(qt, v3);
  const Eigen::VectorXd v4 = v + dt * a3;
  model::Integrate(m, q, v4, dt, qt);
  const Eigen::VectorXd a4 = acc(qt, v4);
  model::Integrate(m, q, (v1 + 2 * v2 + 2 * v3 + v4) / 6, dt, qt);
  q = qt;
  v += dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
}

// From a perturbed pose in the air, the same joint PD torques (zero-order
// hold per 1 ms tick) for 50 ms: ODE's joint trajectories must match model/'s
// forward dynamics integrated with RK4 at 0.05 ms. ODE's stepper is
// symplectic Euler, whose position error is about h/2 times the velocity
// change (measured: 4.6e-7 rad with zero torque, 2.4e-4 rad with kp = 30 on
// the light hip-yaw links, scaling with h), so the PD is kept gentle; a sign
// error at a hinge shows up as 0.1 rad.
void ExpectTrajectoryAgreement(bool gravity) {
  Model m = Robot();
  if (!gravity) m.set_gravity(Vector3d::Zero());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd q = StandingPose(m, 0.8);
  q(2) = 2.0;
  for (int j = 0; j < m.nj(); ++j) {
    const auto& info = m.joints()[j];
    double& qj = q(Model::PositionIndex(j));
    qj = std::clamp(qj + 0.2 * u(rng), info.lower + 0.2, info.upper - 0.2);
  }
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  for (int i = 0; i < m.nv(); ++i) v(i) = 0.3 * u(rng);
  const Eigen::VectorXd q_d = StandingPose(m, 0.8);

  PlantConfig cfg;
  cfg.ground = false;
  cfg.gravity = gravity;
  cfg.initial_q = q;
  cfg.initial_v = v;
  OdePlant plant(m, cfg);
  model::Data d(m);
  double worst = 0;
  for (int tick = 0; tick < 50; ++tick) {
    const GroundTruthState& g = plant.ground_truth();
    const double err = (g.q.tail(m.nj()) - q.tail(m.nj())).cwiseAbs().maxCoeff();
    worst = std::max(worst, err);
    // Same command to both, computed from the model's own state.
    const Eigen::VectorXd tau = Pd(m, q, v, q_d, 10.0, 1.0);
    plant.WriteCommand({CommandMode::kTorque, tau, 0});
    plant.Step();
    for (int k = 0; k < 20; ++k) Rk4Step(m, d, q, v, tau, 5e-5);
  }
  const GroundTruthState& g = plant.ground_truth();
  worst = std::max(worst, (g.q.tail(m.nj()) - q.tail(m.nj())).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-4) << "max joint error over 50 ms (rad), gravity " << gravity;
  // The robot really moved.
  EXPECT_GT((q.tail(m.nj()) - cfg.initial_q.tail(m.nj())).cwiseAbs().maxCoeff(), 0.01);
  std::printf("trajectory agreement (gravity %d): max joint error %.3g rad\n", gravity, worst);
}

TEST(PlantVsModel, JointTrajectoriesAgreeWithoutGravity) { ExpectTrajectoryAgreement(false); }
TEST(PlantVsModel, JointTrajectoriesAgreeWithGravityInTheAir) { ExpectTrajectoryAgreement(true); }

TEST(PlantVsModel, EveryJointStopSitsAtItsUrdfLimit) {
  const Model& m = Robot();
  Eigen::VectorXd q = m.NeutralConfiguration();
  q(2) = 2.0;
  model::Data d(m);
  model::CalcMassMatrix(m, d, q);
  const Eigen::VectorXd inertia = d.M.diagonal().tail(m.nj());
  for (int j = 0; j < m.nj(); ++j) {
    for (double sign : {1.0, -1.0}) {
      PlantConfig cfg;
      cfg.ground = false;
      cfg.gravity = false;
      cfg.initial_q = q;
      OdePlant plant(m, cfg);
      Eigen::VectorXd tau(m.nj());
      // A PD (20 rad/s, critically damped for the joint's own inertia) aims
      // 0.3 rad beyond one limit; the other joints are damped.
      const double limit = sign > 0 ? m.joints()[j].upper : m.joints()[j].lower;
      const double w = 20.0;
      for (int tick = 0; tick < 300; ++tick) {
        const GroundTruthState& g = plant.ground_truth();
        tau = -5.0 * g.v.tail(m.nj());
        tau(j) = inertia(j) *
                 (w * w * (limit + 0.3 * sign - g.q(Model::PositionIndex(j))) - 2 * w * g.v(Model::VelocityIndex(j)));
        plant.WriteCommand({CommandMode::kTorque, tau, 0});
        plant.Step();
      }
      EXPECT_NEAR(plant.ground_truth().q(Model::PositionIndex(j)), limit, 2e-3)
          << m.joints()[j].name << (sign > 0 ? " upper" : " lower");
    }
  }
}

// Standing on flat ground under the gravity-compensation torques model/'s
// RNEA gives with the support force split between the feet: the robot stays
// put and the contact forces carry m g. Feed-forward alone is an unstable
// equilibrium (the upper body is an inverted pendulum on the hips: measured
// divergence time constant about 40 ms from numerical noise), so a joint PD
// about the start pose stabilises it; that it holds the pose with the PD's
// torque a small fraction of the gravity torques proves the RNEA torques
// are what the plant needs (a wrong torque would show as PD effort). Gains:
// see tests/fixtures/standing_controller.hpp.
TEST(PlantVsModel, GravityCompensationFromRneaHoldsTheRobotStill) {
  const Model& m = Robot();
  PlantConfig cfg;
  const double k = cfg.contact.stiffness;
  // Start at the static penetration (weight / 8 points / k).
  cfg.initial_q = StandingPose(m, 0.3, m.total_mass() * 9.81 / (8 * k));
  OdePlant plant(m, cfg);
  const testkit::StandingController controller(m, cfg.initial_q);
  ASSERT_LT(controller.base_residual(), 1e-6);
  const Eigen::VectorXd& tau_g = controller.gravity_torque();
  const GroundTruthState start = plant.ground_truth();
  Eigen::VectorXd tau_pd = Eigen::VectorXd::Zero(m.nj());
  double pd_effort_max = 0;
  SensorReading s;
  Vector3d imu_mean = Vector3d::Zero();
  for (int tick = 0; tick < 1000; ++tick) {
    const GroundTruthState& g = plant.ground_truth();
    tau_pd = controller.Pd(g.q.tail(m.nj()), g.v.tail(m.nj()));
    if (tick >= 900) pd_effort_max = std::max(pd_effort_max, tau_pd.norm());  // settled: last 0.1 s
    plant.WriteCommand({CommandMode::kTorque, tau_g + tau_pd, 0});
    plant.Step();
    plant.ReadSensors(s);
    if (tick >= 900) imu_mean += s.imu.linear_acceleration / 100;
  }
  const GroundTruthState& g = plant.ground_truth();
  const double pelvis_drift = (g.X_WP.p - start.X_WP.p).norm();
  const double joint_drift = (g.q.tail(m.nj()) - start.q.tail(m.nj())).cwiseAbs().maxCoeff();
  Vector3d total = Vector3d::Zero();
  for (const auto& c : g.contacts) total += c.force;
  std::printf(
      "standing 1 s: pelvis drift %.3f mm, joint drift %.4f rad, |PD torque| %.2f N m vs |gravity torque| "
      "%.1f N m, contact force %.2f N (m g = %.2f N), anchor separation %.2g m\n",
      pelvis_drift * 1e3, joint_drift, pd_effort_max, tau_g.norm(), total.z(), m.total_mass() * 9.81,
      plant.stats().max_anchor_separation);
  EXPECT_LT(pelvis_drift, 2e-3);
  EXPECT_LT(joint_drift, 0.01);
  // The PD only absorbs how the plant splits the load among the 8 points
  // (statically indeterminate; RNEA assumed a split): a few percent.
  EXPECT_LT(pd_effort_max, 0.05 * tau_g.norm());
  EXPECT_NEAR(total.z(), m.total_mass() * 9.81, 0.01 * m.total_mass() * 9.81);
  EXPECT_EQ(g.non_foot_contact_count, 0u);
  EXPECT_LE(plant.stats().max_anchor_separation, 50e-6);
  // The foot sensor sees the same load.
  EXPECT_NEAR(s.feet[0].sole_wrench(5) + s.feet[1].sole_wrench(5), total.z(), 1e-6 * total.z());
  double normal = 0;
  for (const auto& foot : s.feet)
    for (double fn : foot.contact_normal_force) normal += fn;
  EXPECT_NEAR(normal, total.z(), 1e-3 * total.z());
  // At rest the IMU reads +g up in its own frame (mean of the last 0.1 s).
  EXPECT_NEAR(imu_mean.z(), 9.81, 0.02);
  EXPECT_LT(imu_mean.head<2>().norm(), 0.05);
}

TEST(PlantVsModel, PassiveRobotFallsAndReportsANonFootContact) {
  const Model& m = Robot();
  PlantConfig cfg;
  cfg.initial_q = StandingPose(m, 0.4);
  OdePlant plant(m, cfg);
  int first = -1;
  for (int tick = 0; tick < 2000 && first < 0; ++tick) {
    plant.WriteCommand({CommandMode::kOff, {}, 0});
    plant.Step();
    if (plant.ground_truth().non_foot_contact_count > 0) first = tick;
  }
  ASSERT_GE(first, 0) << "no non-foot contact within 2 s";

  EXPECT_LT(plant.ground_truth().com.z(), 0.7);
  std::printf("passive fall: first non-foot contact after %d ms; max joint-anchor separation %.2f um\n", first,
              plant.stats().max_anchor_separation * 1e6);
}

// Landing on both feet from 2 cm (a hard touchdown) under the standing
// controller: QuickStep's joint error stays within 50 um.
TEST(Plant, FootImpactKeepsJointAnchorsTogether) {
  const Model& m = Robot();
  PlantConfig cfg;
  cfg.initial_q = StandingPose(m, 0.4, -0.02);
  OdePlant plant(m, cfg);
  const testkit::StandingController controller(m, StandingPose(m, 0.4));
  double peak_force = 0;
  for (int tick = 0; tick < 500; ++tick) {
    const GroundTruthState& g = plant.ground_truth();
    plant.WriteCommand({CommandMode::kTorque, controller.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    plant.Step();
    double fz = 0;
    for (const auto& c : plant.ground_truth().contacts) fz += c.force.z();
    peak_force = std::max(peak_force, fz);
  }
  std::printf("2 cm drop: peak contact force %.0f N, max joint-anchor separation %.2f um\n", peak_force,
              plant.stats().max_anchor_separation * 1e6);
  EXPECT_GT(peak_force, 1.5 * m.total_mass() * 9.81) << "it should have been an impact";
  EXPECT_LE(plant.stats().max_anchor_separation, 50e-6);
  EXPECT_EQ(plant.ground_truth().non_foot_contact_count, 0u);
}

TEST(PlantVsModel, FreeFloatingRobotConservesMomentum) {
  Model m = Robot();
  m.set_gravity(Vector3d::Zero());
  PlantConfig cfg;
  cfg.ground = false;
  cfg.gravity = false;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd q = StandingPose(m, 0.6);
  q(2) = 2;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  for (int i = 0; i < m.nv(); ++i) v(i) = 0.5 * u(rng);
  cfg.initial_q = q;
  cfg.initial_v = v;
  OdePlant plant(m, cfg);
  model::Data d(m);
  const Vector6d h0 = model::CalcWorldMomentum(m, d, plant.ground_truth().q, plant.ground_truth().v);
  const Eigen::VectorXd q_d = StandingPose(m, 1.2);
  for (int tick = 0; tick < 1000; ++tick) {
    const GroundTruthState& g = plant.ground_truth();
    plant.WriteCommand({CommandMode::kTorque, Pd(m, g.q, g.v, q_d, 50.0, 2.0), 0});
    plant.Step();
  }
  const Vector6d h1 = model::CalcWorldMomentum(m, d, plant.ground_truth().q, plant.ground_truth().v);
  const double drift = (h1 - h0).norm() / h0.norm();
  std::printf("free flight 1 s: relative momentum drift %.3g\n", drift);
  EXPECT_LT(drift, 1e-3);
}

TEST(Plant, SameConfigAndCommandsGiveIdenticalSensorStreams) {
  const Model& m = Robot();
  auto run = [&] {
    PlantConfig cfg;
    cfg.initial_q = StandingPose(m, 0.4);
    cfg.noise.seed = 7;
    cfg.noise.joint_position.stddev = 1e-4;
    cfg.noise.imu_linear_acceleration.stddev = 0.05;
    OdePlant plant(m, cfg);
    std::vector<double> stream;
    SensorReading s;
    for (int tick = 0; tick < 300; ++tick) {
      plant.ReadSensors(s);
      stream.insert(stream.end(), s.q.data(), s.q.data() + s.q.size());
      stream.insert(stream.end(), s.imu.linear_acceleration.data(), s.imu.linear_acceleration.data() + 3);
      const GroundTruthState& g = plant.ground_truth();
      plant.WriteCommand({CommandMode::kTorque, Pd(m, g.q, g.v, StandingPose(m, 0.4), 300, 10), 0});
      plant.Step();
    }
    return stream;
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
}

TEST(Plant, ClampsTorquesToTheEffortLimitAndCountsIt) {
  const Model& m = Robot();
  PlantConfig cfg;
  cfg.ground = false;
  cfg.gravity = false;
  OdePlant plant(m, cfg);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nj());
  tau(m.FindJoint("l_knee")) = 1e4;
  plant.WriteCommand({CommandMode::kTorque, tau, 0});
  plant.Step();
  EXPECT_EQ(plant.stats().torque_clamps, 1u);
  SensorReading s;
  plant.ReadSensors(s);
  EXPECT_DOUBLE_EQ(s.tau(m.FindJoint("l_knee")), m.joints()[m.FindJoint("l_knee")].effort);
}

TEST(Plant, RefusesBadConfiguration) {
  const Model& m = Robot();
  PlantConfig cfg;
  cfg.contact.stiffness = -1;
  EXPECT_THROW(OdePlant(m, cfg), std::invalid_argument);
  PlantConfig mismatch;
  mismatch.mass_scale.push_back({"no_such_link", 1.1});
  EXPECT_THROW(OdePlant(m, mismatch), std::invalid_argument);
  PlantConfig nan_push;
  nan_push.perturbations.push_back({"pelvis", 0.1, 0.1, Vector6d::Constant(std::nan(""))});
  EXPECT_THROW(OdePlant(m, nan_push), std::invalid_argument);
}

TEST(Plant, ModelMismatchScalesOnlyThePlantsCopy) {
  const Model& m = Robot();
  PlantConfig cfg;
  cfg.mass_scale.push_back({"torso", 1.2});
  OdePlant plant(m, cfg);
  EXPECT_NEAR(plant.model().total_mass(), m.total_mass() + 0.2 * 29.01, 1e-9);
  EXPECT_NEAR(m.total_mass(), 100.51, 1e-9);
}

// The contact offset moves the plant's contact spheres, not the model's
// frames: in free space (nothing moves: no gravity, no ground) each true
// contact point is the URDF's plus the foot's offset in foot axes.
TEST(Plant, ModelMismatchMovesTheFootContactSpheres) {
  const Model& m = Robot();
  PlantConfig nominal_cfg;
  nominal_cfg.ground = false;
  nominal_cfg.gravity = false;
  PlantConfig cfg = nominal_cfg;
  cfg.contact_offset = {Vector3d(-0.005, 0, 0), Vector3d(0, 0.005, 0)};
  OdePlant nominal(m, nominal_cfg), moved(m, cfg);
  for (int f = 0; f < 2; ++f) {
    const Eigen::Matrix3d R = nominal.ground_truth().soles[static_cast<size_t>(f)].R;
    for (int c = 0; c < 4; ++c) {
      const size_t k = static_cast<size_t>(4 * f + c);
      const Vector3d d = moved.ground_truth().contacts[k].position - nominal.ground_truth().contacts[k].position;
      EXPECT_NEAR((d - R * cfg.contact_offset[static_cast<size_t>(f)]).norm(), 0, 1e-12) << "contact " << k;
    }
  }
  EXPECT_NEAR(moved.model().total_mass(), m.total_mass(), 1e-12);
}

TEST(MockRobot, IntegratesJointTorques) {
  const Model& m = Robot();
  MockRobot robot(m);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nj());
  tau(0) = 1.0;
  robot.WriteCommand({CommandMode::kTorque, tau, 0});
  for (int i = 0; i < 100; ++i) robot.Step();
  EXPECT_GT(robot.q()(0), 0);
  EXPECT_EQ(robot.Now(), 100'000'000);
}

// Its drives saturate: a knee torque of 1e4 N m is applied as the URDF's
// effort limit (and its damping torque too), and each clamped joint-tick is counted.
TEST(MockRobot, ClampsTorquesToTheEffortLimitAndCountsIt) {
  const Model& m = Robot();
  const int knee = m.FindJoint("l_knee");
  const double effort = m.joints()[static_cast<size_t>(knee)].effort;
  MockRobot robot(m), reference(m);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nj());
  tau(knee) = 1e4;
  robot.WriteCommand({CommandMode::kTorque, tau, 0});
  tau(knee) = effort;
  reference.WriteCommand({CommandMode::kTorque, tau, 0});
  robot.Step();
  reference.Step();
  EXPECT_EQ(robot.torque_clamps(), 1u);
  EXPECT_EQ(reference.torque_clamps(), 0u);
  SensorReading s;
  robot.ReadSensors(s);
  EXPECT_DOUBLE_EQ(s.tau(knee), effort);
  EXPECT_DOUBLE_EQ(robot.q()(knee), reference.q()(knee));
  // Damping at the wire's largest value on a joint spinning fast: clamped as well.
  for (int i = 0; i < 200; ++i) robot.Step();
  robot.WriteCommand({CommandMode::kDamping, Eigen::VectorXd::Zero(m.nj()), 1e4});
  robot.Step();
  robot.ReadSensors(s);
  EXPECT_DOUBLE_EQ(s.tau(knee), -effort);
  EXPECT_GE(robot.torque_clamps(), 202u);
}

}  // namespace
}  // namespace toehold::plant
