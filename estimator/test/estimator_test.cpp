// The estimator against the ODE plant's ground truth: noise-free sensors
// give the CoM within 1 mm while standing and swaying; with sensor noise the
// error is reported; untrustworthy readings are refused.
#include "toehold/estimator/estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <utility>

#include "robot_fixtures.hpp"
#include "standing_controller.hpp"
#include "toehold/plant/ode_plant.hpp"

namespace toehold::estimator {
namespace {

using model::Model;

using testkit::Robot;

struct Errors {
  double com_max = 0, com_rms = 0, com_vel_max = 0, icp_max = 0;
};

// 2 s standing, swaying after a 30 N sideways push at 0.5 s (both feet stay
// flat: a harder push makes the joint-PD stand-in rock on its foot edges,
// which is not standing): estimate vs truth after 0.2 s.
Errors RunStanding(const plant::SensorNoiseConfig& noise) {
  const Model& m = Robot();
  plant::PlantConfig cfg;
  const Eigen::VectorXd q = testkit::StandingPose(m, 0.4, testkit::StaticPenetration(m));
  cfg.initial_q = q;
  cfg.noise = noise;
  cfg.perturbations.push_back(
      {"pelvis", 0.5, 0.1, (model::Vector6d() << 0, 0, 0, 0, 30, 0).finished()});  // sways, feet stay flat
  plant::OdePlant sim(m, cfg);
  const testkit::StandingController standing(m, q);
  Estimator est(m);
  plant::SensorReading s;
  Errors e;
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    sim.ReadSensors(s);
    est.Update(testkit::ToSensorInput(s));
    const auto& g = sim.ground_truth();
    if (k >= 200 && est.output().valid) {
      const double err = (est.output().com - g.com).norm();
      e.com_max = std::max(e.com_max, err);
      e.com_rms += err * err;
      e.com_vel_max = std::max(e.com_vel_max, (est.output().com_velocity - g.com_velocity).norm());
      const model::Vector3d icp_true = g.com + g.com_velocity / est.output().omega0;
      e.icp_max = std::max(e.icp_max, (est.output().icp - icp_true).head<2>().norm());
      ++n;
    }
    sim.WriteCommand({plant::CommandMode::kTorque, standing.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    sim.Step();
  }
  e.com_rms = std::sqrt(e.com_rms / n);
  return e;
}

// Standing while pressed down (1000 N on the pelvis from 0.5 s): every
// loaded point sinks another 1000 / 8 / k into the ground after it was
// anchored. How much the pelvis height error grew from before the press to
// once it has settled (t = 1.4 s), the estimator's sole compliance set to
// `sole_stiffness`.
double PressedPelvisHeightError(double sole_stiffness) {
  const Model& m = Robot();
  plant::PlantConfig cfg;
  const Eigen::VectorXd q = testkit::StandingPose(m, 0.4, testkit::StaticPenetration(m));
  cfg.initial_q = q;
  cfg.perturbations.push_back({"pelvis", 0.5, 1.0, (model::Vector6d() << 0, 0, 0, 0, 0, -1000).finished()});
  plant::OdePlant sim(m, cfg);
  const testkit::StandingController standing(m, q);
  EstimatorConfig ec;
  ec.sole_stiffness = sole_stiffness;
  Estimator est(m, ec);
  plant::SensorReading s;
  double err = 0, before = 0;
  for (int k = 0; k <= 1400; ++k) {
    sim.ReadSensors(s);
    est.Update(testkit::ToSensorInput(s));
    const auto& g = sim.ground_truth();
    err = est.output().q(2) - g.X_WP.p.z();
    if (k == 490) before = err;
    sim.WriteCommand({plant::CommandMode::kTorque, standing.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    sim.Step();
  }
  std::printf("  sole stiffness %g: height error before the press %+.4f mm, pressed %+.4f mm\n", sole_stiffness,
              before * 1e3, err * 1e3);
  return err - before;
}

TEST(Estimator, SoleComplianceKeepsTheHeightWhenTheFeetSink) {
  const double sink = 1000.0 / 8 / plant::PlantConfig{}.contact.stiffness;  // 0.125 mm
  const double rigid = PressedPelvisHeightError(0),
               compliant = PressedPelvisHeightError(plant::PlantConfig{}.contact.stiffness);
  std::printf("pelvis height error pressed: rigid soles %+.4f mm, compliant %+.4f mm (sink %.4f mm)\n", rigid * 1e3,
              compliant * 1e3, sink * 1e3);
  EXPECT_GT(rigid, 0.6 * sink) << "a rigid-sole estimate stays up by what the feet sank";
  EXPECT_LT(std::abs(compliant), 0.25 * sink);
}

// An estimator started again mid-run takes its world frame from where the
// feet are (the planner's reference soles): standing 3 m from the plant's
// origin, the soles given 0.2 m ahead, 0.1 m left and 0.35 m up of where
// they truly are (another world's frame, as up a staircase), the estimated
// pelvis is the true one moved by the same, within 1 mm; without the anchor
// it is the configuration's frame, metres off.
TEST(Estimator, AWorldAnchorPlacesTheFrameWhereTheSolesAre) {
  const Model& m = Robot();
  plant::PlantConfig cfg;
  Eigen::VectorXd q = testkit::StandingPose(m, 0.4, testkit::StaticPenetration(m));
  q(0) = 3.0;
  q(1) = -1.0;
  cfg.initial_q = q;
  const model::Vector3d shift(0.2, 0.1, 0.35);
  for (const bool anchored : {true, false}) {
    plant::OdePlant sim(m, cfg);
    const testkit::StandingController standing(m, q);
    Estimator est(m);
    model::Data d(m);
    model::CalcForwardKinematics(m, d, sim.ground_truth().q, sim.ground_truth().v);
    std::array<model::Transform, 2> soles;
    for (int f = 0; f < 2; ++f) {
      soles[static_cast<size_t>(f)] = model::FramePose(m, d, m.humanoid().sole_frame[f]);
      soles[static_cast<size_t>(f)].p += shift;
    }
    if (anchored) est.SetWorldAnchor(soles, {true, true});
    plant::SensorReading s;
    for (int k = 0; k < 300; ++k) {
      sim.ReadSensors(s);
      est.Update(testkit::ToSensorInput(s));
      const auto& g = sim.ground_truth();
      sim.WriteCommand({plant::CommandMode::kTorque, standing.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
      sim.Step();
    }
    ASSERT_TRUE(est.output().valid);
    const model::Vector3d err = est.output().q.head<3>() - (sim.ground_truth().X_WP.p + shift);
    std::printf("%s: pelvis estimate - (truth + shift) = (%+.4f, %+.4f, %+.4f) mm\n",
                anchored ? "anchored" : "not anchored", err.x() * 1e3, err.y() * 1e3, err.z() * 1e3);
    if (anchored) {
      EXPECT_LT(err.norm(), 1e-3);
    } else {
      EXPECT_GT(err.head<2>().norm(), 3.0) << "the configuration's frame: the pelvis at (0, 0)";
    }
  }
}

TEST(Estimator, NoiseFreeCoMWithinOneMillimetre) {
  const Errors e = RunStanding({});
  std::printf("noise-free: CoM error max %.3f mm rms %.3f mm, CoM velocity %.2f mm/s, ICP %.3f mm\n", e.com_max * 1e3,
              e.com_rms * 1e3, e.com_vel_max * 1e3, e.icp_max * 1e3);
  EXPECT_LT(e.com_max, 1e-3);
}

TEST(Estimator, ReportsErrorsUnderSensorNoise) {
  plant::SensorNoiseConfig n;
  n.seed = 3;
  n.joint_position.stddev = 2e-4;           // rad (a 16-bit absolute encoder, roughly)
  n.joint_velocity.stddev = 0.02;           // rad/s
  n.imu_orientation.stddev = 1e-3;          // rad
  n.imu_angular_velocity.stddev = 5e-3;     // rad/s
  n.imu_linear_acceleration.stddev = 0.05;  // m/s^2
  n.foot_force.stddev = 2.0;                // N
  const Errors e = RunStanding(n);
  std::printf("with noise: CoM error max %.2f mm rms %.2f mm, CoM velocity %.1f mm/s, ICP %.2f mm\n", e.com_max * 1e3,
              e.com_rms * 1e3, e.com_vel_max * 1e3, e.icp_max * 1e3);
  EXPECT_LT(e.com_max, 0.02) << "still usable for balance";
}

// The world frame is set on the first loaded tick, with the attitude
// filter's first orientation: one IMU reading, 1e-3 rad off. The contact
// points' anchors, 0.9 m below the pelvis, then sit about 1 mm off where the
// feet are and the whole estimate keeps that offset. Standing still 1.5 s,
// IMU orientation (1e-3 rad) and gyro (5e-3 rad/s) noise, six noise seeds:
// the horizontal CoM error at the end (mean over the last 0.5 s) with the
// frame settled once the filter has (EstimatorConfig::attitude_settles_frame)
// against the frame kept as first set.
double StandingFrameOffset(int seed, bool settle) {
  const Model& m = Robot();
  plant::PlantConfig cfg;
  const Eigen::VectorXd q = testkit::StandingPose(m, 0.4, testkit::StaticPenetration(m));
  cfg.initial_q = q;
  cfg.noise.seed = seed;
  cfg.noise.imu_orientation.stddev = 1e-3;
  cfg.noise.imu_angular_velocity.stddev = 5e-3;
  plant::OdePlant sim(m, cfg);
  const testkit::StandingController standing(m, q);
  EstimatorConfig ec;
  ec.imu_orientation_noise = 1e-3;
  ec.gyro_noise = 5e-3;
  ec.attitude_settles_frame = settle;
  Estimator est(m, ec);
  plant::SensorReading s;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (int k = 0; k < 1500; ++k) {
    sim.ReadSensors(s);
    est.Update(testkit::ToSensorInput(s));
    const auto& g = sim.ground_truth();
    if (k >= 1000 && est.output().valid) {
      sum += (est.output().com - g.com).head<2>();
      ++n;
    }
    sim.WriteCommand({plant::CommandMode::kTorque, standing.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    sim.Step();
  }
  return (sum / n).norm();
}

TEST(Estimator, TheWorldFrameSettlesWithTheAttitudeFilter) {
  double kept = 0, settled = 0, settled_max = 0;
  for (int seed = 1; seed <= 6; ++seed) {
    const double a = StandingFrameOffset(seed, false), b = StandingFrameOffset(seed, true);
    std::printf("seed %d: horizontal CoM offset %.3f mm as first set, %.3f mm settled\n", seed, a * 1e3, b * 1e3);
    kept += a / 6;
    settled += b / 6;
    settled_max = std::max(settled_max, b);
  }
  std::printf("mean: %.3f mm as first set, %.3f mm settled\n", kept * 1e3, settled * 1e3);
  EXPECT_LT(settled, kept / 3);
  EXPECT_LT(settled_max, 0.3e-3);
}

// The IMU is 5 cm above the pelvis origin: while the pelvis turns, the
// accelerometer measures the IMU point's acceleration, not the origin's.
// Dead reckoning alone (contact gains 0) through a 150 N m roll jolt keeps
// the pelvis velocity with the plant's (finite-difference) accelerometer
// only if it integrates the IMU point and moves back by omega x r_PI.
TEST(Estimator, TheImuIsIntegratedAtItsOwnPointOnTheTurningPelvis) {
  const Model& m = Robot();
  ASSERT_GT(m.frames()[m.humanoid().imu_frame].X_body_frame.p.norm(), 0.01) << "the test needs a lever arm";
  plant::PlantConfig cfg;
  const Eigen::VectorXd q = testkit::StandingPose(m, 0.4, testkit::StaticPenetration(m));
  cfg.initial_q = q;
  cfg.perturbations.push_back({"pelvis", 0.2, 0.1, (model::Vector6d() << 150, 0, 0, 0, 0, 0).finished()});
  plant::OdePlant sim(m, cfg);
  const testkit::StandingController standing(m, q);
  EstimatorConfig ec;
  ec.position_gain = 0;
  ec.velocity_gain = 0;
  ec.imu_at_its_point = true;
  Estimator est(m, ec);
  plant::SensorReading s;
  double v_err = 0, omega_max = 0, v0_err = -1;
  for (int k = 0; k < 500; ++k) {
    sim.ReadSensors(s);
    est.Update(testkit::ToSensorInput(s));
    const auto& g = sim.ground_truth();
    if (est.output().valid) {  // from the first tick with loaded contacts on
      const double e = (est.output().V_WP.tail<3>() - g.V_WP.tail<3>()).norm();
      if (v0_err < 0) v0_err = e;
      v_err = std::max(v_err, e - v0_err);
      omega_max = std::max(omega_max, g.V_WP.head<3>().norm());
    } else {
      ASSERT_LT(k, 5) << est.why();
    }
    sim.WriteCommand({plant::CommandMode::kTorque, standing.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    sim.Step();
  }
  std::printf("roll jolt: pelvis rate up to %.2f rad/s, dead-reckoned velocity drift %.3g m/s (initial error %.3g)\n",
              omega_max, v_err, v0_err);
  EXPECT_GT(omega_max, 0.3) << "the jolt must turn the pelvis";
  EXPECT_LT(v_err, 1e-6);
}

// The pelvis orientation's error against the truth over 2 s of standing
// swaying after a 30 N sideways push (RunStanding), rms and max (rad), with
// the IMU's orientation and gyro noise `orientation`, `gyro` in the plant and
// `ec` in the estimator.
std::pair<double, double> AttitudeError(double orientation, double gyro, const EstimatorConfig& ec) {
  const Model& m = Robot();
  plant::PlantConfig cfg;
  const Eigen::VectorXd q = testkit::StandingPose(m, 0.4, testkit::StaticPenetration(m));
  cfg.initial_q = q;
  cfg.noise.seed = 7;
  cfg.noise.imu_orientation.stddev = orientation;
  cfg.noise.imu_angular_velocity.stddev = gyro;
  cfg.perturbations.push_back({"pelvis", 0.5, 0.1, (model::Vector6d() << 0, 0, 0, 0, 30, 0).finished()});
  plant::OdePlant sim(m, cfg);
  const testkit::StandingController standing(m, q);
  Estimator est(m, ec);
  plant::SensorReading s;
  double sum = 0, max = 0, rate = 0;
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    sim.ReadSensors(s);
    est.Update(testkit::ToSensorInput(s));
    const auto& g = sim.ground_truth();
    if (est.output().valid && k >= 100) {
      const double e = model::LogSO3(model::BasePose(est.output().q).R.transpose() * g.X_WP.R).norm();
      sum += e * e;
      max = std::max(max, e);
      rate = std::max(rate, g.V_WP.head<3>().norm());
      ++n;
    }
    sim.WriteCommand({plant::CommandMode::kTorque, standing.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    sim.Step();
  }
  std::printf("  pelvis rate up to %.3f rad/s\n", rate);
  return {std::sqrt(sum / n), max};
}

// The attitude filter's gain is the stationary Kalman gain of the gyro's
// random walk seen through the orientation's noise: for small ratios
// K ~ gyro dt / orientation.
TEST(Estimator, TheAttitudeGainFollowsTheImusNoise) {
  EstimatorConfig c;
  EXPECT_EQ(AttitudeGain(c), 1.0) << "no orientation noise: the reading as it is";
  c.imu_orientation_noise = 1e-3;
  c.gyro_noise = 5e-3;
  EXPECT_NEAR(AttitudeGain(c), 5e-3, 5e-3 * 0.01);
  // The stationary variance P solves P = (1 - K) (P + q), K = (P + q) / (P + q + r).
  const double q = std::pow(5e-3 * 1e-3, 2), r = 1e-6, K = AttitudeGain(c);
  const double P = r * K;  // (1 - K)(P + q) with P + q = K r / (1 - K)
  EXPECT_NEAR(P, (1 - K) * (P + q), 1e-6 * P);
  c.gyro_noise = 0;
  EXPECT_DOUBLE_EQ(AttitudeGain(c), c.dt / c.attitude_time_constant_max) << "a perfect gyro still gets corrected";
}

// With the IMU's noise in its config the estimator fuses the gyro into the
// orientation: the error falls by more than 5x against the raw reading's
// (1e-3 rad per axis: 1.7e-3 rad); noise-free readings with the same config
// stay within 2e-5 rad of the truth while the pelvis sways (the gyro's
// trapezoid integration), and without the noise in the config the reading is
// taken bit for bit. (The gyro samples the rate at the tick: under a hard
// jolt the test's joint-PD stand-in chatters within a tick and the sampled
// rate is not the tick's mean; walking with the momentum controller the
// trapezoid of the samples matches the orientation's change to 1.3e-3 rad/s
// rms, stairs_paper.)
TEST(Estimator, TheAttitudeFilterTakesTheImuOrientationsNoiseOut) {
  EstimatorConfig raw, filtered;
  filtered.imu_orientation_noise = 1e-3;
  filtered.gyro_noise = 5e-3;
  const auto [raw_rms, raw_max] = AttitudeError(1e-3, 5e-3, raw);
  const auto [f_rms, f_max] = AttitudeError(1e-3, 5e-3, filtered);
  const auto [clean_rms, clean_max] = AttitudeError(0, 0, filtered);
  const auto [exact_rms, exact_max] = AttitudeError(0, 0, raw);
  std::printf(
      "pelvis orientation error rms / max: raw reading %.2e / %.2e rad, filtered %.2e / %.2e rad, "
      "noise-free readings filtered %.2e / %.2e rad, taken as read %.2e\n",
      raw_rms, raw_max, f_rms, f_max, clean_rms, clean_max, exact_max);
  EXPECT_GT(raw_rms, 1.2e-3);
  EXPECT_LT(f_rms, raw_rms / 5);
  EXPECT_LT(clean_max, 2e-5);
  EXPECT_LT(exact_max, 1e-12);
}

// The filter's gyro integration on a pelvis tumbling at up to 1.4 rad/s
// (body rates 0.8 sin 3t, 0.5 cos 2t, 1.0; the truth integrated in 100
// steps a tick): with exact readings the filtered orientation stays within
// 1e-6 rad of the truth, so the filter adds no error of its own where the
// readings are right.
TEST(Estimator, TheAttitudeFiltersGyroIntegrationFollowsATumblingPelvis) {
  const Model& m = Robot();
  EstimatorConfig ec;
  ec.imu_orientation_noise = 1e-3;
  ec.gyro_noise = 5e-3;
  Estimator est(m, ec);
  SensorInput in;
  in.q = Eigen::VectorXd::Zero(m.nj());
  in.qd = Eigen::VectorXd::Zero(m.nj());
  for (auto& f : in.contact_normal_force) f.fill(200);
  const Eigen::Matrix3d R_PI = m.frames()[m.humanoid().imu_frame].X_body_frame.R;
  auto rate = [](double t) { return model::Vector3d(0.8 * std::sin(3 * t), 0.5 * std::cos(2 * t), 1.0); };
  Eigen::Matrix3d R_WI = Eigen::Matrix3d::Identity();
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * ec.dt;
    in.imu_orientation = Eigen::Quaterniond(R_WI);
    in.imu_angular_velocity = rate(t);
    ASSERT_TRUE(est.Update(in)) << est.why();
    const Eigen::Matrix3d R_WP = model::BasePose(est.output().q).R;
    worst = std::max(worst, model::LogSO3((R_WI * R_PI.transpose()).transpose() * R_WP).norm());
    for (int i = 0; i < 100; ++i) R_WI = R_WI * model::ExpSO3(rate(t + (i + 0.5) * ec.dt / 100) * ec.dt / 100);
  }
  std::printf("tumbling: filtered orientation within %.2e rad of the truth\n", worst);
  EXPECT_LT(worst, 1e-6);
}

TEST(Estimator, RefusesUntrustworthyReadings) {
  const Model& m = Robot();
  Estimator est(m);
  SensorInput in;
  in.q = Eigen::VectorXd::Zero(m.nj());
  in.qd = Eigen::VectorXd::Zero(m.nj());
  in.contact_normal_force[0].fill(200);
  in.q(3) = std::nan("");
  EXPECT_FALSE(est.Update(in));
  EXPECT_NE(est.why().find("non-finite"), std::string::npos);
  in.q = Eigen::VectorXd::Zero(12);
  EXPECT_FALSE(est.Update(in));
  EXPECT_NE(est.why().find("expected 26, got 12"), std::string::npos);
  in.q = Eigen::VectorXd::Zero(m.nj());
  in.imu_orientation.coeffs().setZero();
  EXPECT_FALSE(est.Update(in));
  EXPECT_NE(est.why().find("unit quaternion"), std::string::npos);
}

}  // namespace
}  // namespace toehold::estimator
