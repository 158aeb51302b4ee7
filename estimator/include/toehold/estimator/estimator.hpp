// Floating-base state estimation from the robot's own sensors only (never
// ground truth): pelvis orientation from the IMU's reading fused with its
// gyro (EstimatorConfig::imu_orientation_noise), angular velocity from the gyro;
// pelvis position and velocity from the kinematics of the loaded contact
// points (each held where it was when it became loaded), fused with the IMU
// acceleration in a complementary filter; then CoM, CoM velocity, centroidal
// momentum (A v), foot poses, omega0 and the ICP r_ic = P (r + rdot / omega0)
// (paper eq. 13). No DDS, no allocation per tick.
#pragma once

#include <array>
#include <string>

#include "toehold/model/algorithms.hpp"

namespace toehold::estimator {

// What the estimator reads from a robot_state sample.
struct SensorInput {
  Eigen::VectorXd q, qd;                                                // joints, wire order
  Eigen::Quaterniond imu_orientation = Eigen::Quaterniond::Identity();  // IMU frame in world
  model::Vector3d imu_angular_velocity = model::Vector3d::Zero();       // IMU frame
  model::Vector3d imu_linear_acceleration = model::Vector3d::Zero();    // specific force, IMU frame
  std::array<std::array<double, 4>, 2> contact_normal_force{};          // per foot, per contact point
};

struct EstimatorConfig {
  // Contact from the foot's summed normal force, with hysteresis (N).
  double contact_on = 80.0, contact_off = 40.0;
  // A contact point counts as loaded (and anchored) above this force (N).
  double point_loaded = 15.0;
  // A newly loaded point is re-anchored to the estimate for this long (s)
  // before it counts, so a landing foot's impact does not shift the frame.
  double settle_time = 0.03;
  // s: when every settled point unloads (the stance foot bounced off by the
  // landing foot's impact) the settling points keep waiting this long, the
  // estimate dead-reckoning on the IMU, before they carry it themselves.
  // Anchored at once, the landing foot kept where its impact left it and
  // the world frame jumped 1-2 mm on stairs_steep's steps.
  // 0 (the default): a settling point counts as soon as no settled point is
  // left, as the stairs gait was tuned (see the README: the changes measured together).
  double settle_dead_reckoning = 0;
  // Integrate the accelerometer at the IMU's own point, 5 cm above the pelvis
  // origin, and move back by omega x r_PI: right, and 42 mm/s less drift over
  // a roll jolt with the leg kinematics off. false (the default, for now):
  // the reading is taken as the pelvis origin's acceleration, the stairs
  // gait's tuning (with it alone the stairs land 3.5-4.5 mm off; the README
  // gives what it takes with it).
  bool imu_at_its_point = false;
  // A point reloading within reanchor_distance (m) of its old anchor after
  // at most flicker_time (s) unloaded keeps it: a bounce at touchdown, not a
  // new foothold. A point off longer has been lifted, and the foot may have
  // turned about its other points meanwhile (stairs_paper's first
  // transfer: the left toes lifted 0.13 s came back 1.5 mm aside, kept their
  // anchors, and the estimate stood 1.2 mm off sideways from then on).
  double reanchor_distance = 0.003;
  double flicker_time = 0.1;
  // The contact points are the bottoms of spheres of this radius (m) on the
  // soles: the robot's toe and heel rounding (the ODE plant's contact.sphere_radius).
  double contact_radius = model::HumanoidLayout::kContactRadius;
  // N/m per contact point: the sole's compliance against the ground (a
  // loaded point sinks f_n / k). An anchor is kept as the unloaded sphere
  // centre, so a foot that sinks as it takes the load after touchdown does
  // not lift the estimate with it (0.3 mm a step on stairs without it).
  // 0: rigid (the default: see the README on stairs_steep's shin margin);
  // the ODE plant's contact.stiffness is 1e6 (toehold-estimator --sole-stiffness).
  double sole_stiffness = 0;
  // Attitude: the IMU's orientation reading fused with its gyro, a
  // steady-state Kalman filter on SO(3). Each tick the orientation is
  // carried by the gyro's rate (the trapezoid of the last and this reading)
  // and pulled toward the reading by the gain K that a random walk driven
  // by the gyro's noise (gyro_noise x dt per tick), observed through the
  // reading's (imu_orientation_noise), settles to: K = P / (P + r),
  // P = (q + sqrt(q^2 + 4 q r)) / 2 (AttitudeGain). White noise per
  // reading, standard deviations; the sensors' specification (toehold-sim
  // and toehold-estimator --scenario take the scenario's `sensors`).
  // Without orientation noise K = 1: the reading is taken as it is, as
  // before the filter (bit for bit). With the defaults' IMU values
  // (1e-3 rad, 5e-3 rad/s) K = 5e-3, a 0.2 s time constant, and the
  // orientation's error falls from 1e-3 to 7e-5 rad: a foot anchored at
  // touchdown 0.9 m from the pelvis is placed 0.9 mm off by one reading's
  // error, and the world frame walks by that, step after step.
  double imu_orientation_noise = 0;  // rad, about each axis
  double gyro_noise = 0;             // rad/s, each axis
  // The filter's slowest time constant (s): K >= dt / this, so a gyro with
  // no stated noise still has its integration error corrected.
  double attitude_time_constant_max = 1.0;
  // The filter's start: its first reading is all it knows, off by the
  // reading's noise (1e-3 rad), and at the steady gain K that error leaves
  // with a 1/K-tick time constant (0.2 s). The world frame is set on the
  // first loaded tick with that orientation: the contact points' anchors,
  // 0.9 m below the pelvis, land 1 mm off where the feet are, and the frame
  // keeps that offset for the whole run (stairs_noise, seed 1: the soles'
  // touchdowns 2.5 mm short, every step). So the filter starts as the
  // running mean of its readings (gain max(K, 1 / n), the Kalman gain from
  // a prior as wide as one reading), and once that gain has fallen to K
  // (1/K ticks after the frame was set) the frame is moved by what the
  // better orientation says the first one got wrong: each first anchor
  // a = p0 + R0 r0 becomes p0 + R0' r0, R0' the orientation now carried back
  // to the first tick by the gyro (horizontally; the ground stays at z = 0).
  // Without orientation noise (K = 1) neither applies: the reading as it is.
  bool attitude_settles_frame = true;
  // Complementary filter: crossover frequencies (rad/s) at which the leg
  // kinematics take over from integrating the IMU acceleration.
  double position_gain = 2 * M_PI * 5.0;
  double velocity_gain = 2 * M_PI * 10.0;
  // The world frame: where the pelvis is at the start, horizontally; the
  // ground under the first loaded contact points is z = 0.
  Eigen::Vector2d initial_pelvis_xy = Eigen::Vector2d::Zero();
  double dt = 1e-3;
  // A reading beyond these is refused as impossible (a glitch or a corrupt
  // sample), not integrated: one such value in the filter leaves the estimate
  // far off, or non-finite, for good. Far above what the robot does (the
  // URDF's joint speeds: 12 rad/s), so noise never trips them.
  double joint_limit_margin = 0.5;   // rad beyond a joint's URDF limits
  double max_joint_speed = 100;      // rad/s
  double max_angular_rate = 100;     // rad/s, IMU
  double max_specific_force = 1000;  // m/s^2, IMU (100 g)
  double max_contact_force = 1e5;    // N per contact point, either sign
};

struct EstimatorOutput {
  bool valid = false;
  Eigen::VectorXd q, v;  // model configuration and velocity
  model::Vector3d com = model::Vector3d::Zero(), com_velocity = model::Vector3d::Zero();
  model::Vector6d h_c = model::Vector6d::Zero();  // centroidal momentum (k; l)
  model::Vector3d icp = model::Vector3d::Zero();
  double omega0 = 0;
  std::array<model::Transform, 2> feet;
  std::array<bool, 2> foot_in_contact{};
  std::array<double, 2> foot_normal_force{};
  model::Vector6d V_WP = model::Vector6d::Zero();  // (omega; velocity of the pelvis origin), world axes
};

class Estimator {
 public:
  Estimator(const model::Model& model, EstimatorConfig config = {});

  // One tick; false (with why()) when the reading is refused: NaN or
  // infinite values, values beyond the config's limits, wrong joint count.
  // The state is then left as it was.
  bool Update(const SensorInput& s);
  const EstimatorOutput& output() const { return out_; }
  const std::string& why() const { return why_; }
  void Reset() {
    initialized_ = false;
    have_attitude_ = false;
  }
  // The world frame from where the feet are known to be instead of
  // EstimatorConfig::initial_pelvis_xy and the ground at z = 0: `soles` the
  // feet's sole poses in world (an estimator started again mid-run takes
  // the planner's reference, whose footsteps are in the world it had), the
  // feet `supporting` the robot there. Used at the next initialization: the
  // pelvis is placed so that the loaded contact points of the supporting
  // feet sit where those soles put them (their load's sink below).
  void SetWorldAnchor(const std::array<model::Transform, 2>& soles, const std::array<bool, 2>& supporting) {
    anchor_soles_ = soles;
    anchor_supporting_ = supporting;
    have_world_anchor_ = supporting[0] || supporting[1];
  }

 private:
  bool CheckInput(const SensorInput& s);           // sizes, finite and possible values, a unit quaternion (why_)
  void Attitude(const SensorInput& s);             // R_WI_, R_WP_, omega_W_ from the IMU
  void LegKinematics(const SensorInput& s);        // contact sphere centres r_, u_, roll_ (pelvis at the origin)
  bool PredictOrInitialize(const SensorInput& s);  // IMU prediction, or the world frame on the first loaded tick
  void CorrectFromContacts(const SensorInput& s);  // loaded points, anchors, the kinematic correction
  void Output(const SensorInput& s);               // out_: q, v, CoM, momentum, feet, omega0, ICP
  double Sink(double fn) const;                    // m a point loaded with fn sits below its unloaded height

  const model::Model& model_;
  EstimatorConfig cfg_;
  model::Data d_;
  EstimatorOutput out_;
  std::string why_;
  bool initialized_ = false;
  bool have_world_anchor_ = false;  // SetWorldAnchor
  std::array<model::Transform, 2> anchor_soles_{};
  std::array<bool, 2> anchor_supporting_{};
  model::Vector3d p_ = model::Vector3d::Zero(), v_ = model::Vector3d::Zero();  // pelvis origin, world
  std::array<std::array<bool, 4>, 2> loaded_{};
  std::array<std::array<int, 4>, 2> loaded_ticks_{};
  std::array<std::array<int, 4>, 2> unloaded_ticks_{};  // since the point last unloaded
  std::array<std::array<bool, 4>, 2> has_anchor_{};
  int unsettled_ticks_ = 0;  // ticks since a settled point last carried the estimate
  std::array<std::array<model::Vector3d, 4>, 2> anchor_{};
  Eigen::VectorXd q_rel_, v_rel_;  // pelvis at the origin with the measured orientation
  // This tick's attitude and contact kinematics (see LegKinematics).
  Eigen::Matrix3d R_WI_ = Eigen::Matrix3d::Identity(), R_WP_ = Eigen::Matrix3d::Identity();
  model::Vector3d omega_W_ = model::Vector3d::Zero();
  model::Vector3d lever_ = model::Vector3d::Zero();  // pelvis origin -> IMU, world axes
  model::Vector3d lever_prev_ = model::Vector3d::Zero(), omega_prev_ = model::Vector3d::Zero();  // last tick's
  std::array<std::array<model::Vector3d, 4>, 2> r_{}, u_{}, roll_{};
  // The attitude filter's state (EstimatorConfig::imu_orientation_noise).
  double attitude_gain_ = 1;
  bool have_attitude_ = false;
  Eigen::Quaterniond q_WI_ = Eigen::Quaterniond::Identity();
  model::Vector3d gyro_prev_ = model::Vector3d::Zero();
  long attitude_ticks_ = 0;  // readings fused since the filter started
  // The frame's settling (EstimatorConfig::attitude_settles_frame): ticks
  // left until it, the orientation the frame was set with, the gyro's turn
  // since (IMU axes) and the first anchors' mean lever from the pelvis
  // (world axes, as set).
  long frame_settle_left_ = 0;
  Eigen::Quaterniond q_WI_at_frame_ = Eigen::Quaterniond::Identity(),
                     turn_since_frame_ = Eigen::Quaterniond::Identity();
  model::Vector3d lever_at_frame_ = model::Vector3d::Zero();
  void SettleFrame();  // moves p_ and every anchor by the first orientation's error (see above)
};

// The attitude filter's steady-state gain per tick (EstimatorConfig): 1
// without orientation noise, else the stationary Kalman gain of a random walk
// with per-tick stddev gyro_noise x dt observed in imu_orientation_noise,
// and at least dt / attitude_time_constant_max.
double AttitudeGain(const EstimatorConfig& config);

// The paper's omega0 for a given CoM height above the support (eq. 10 with k0 + k1 = m g / (z - z_CoP)).
inline double NominalOmega0(double height, double g = 9.81) { return std::sqrt(g / std::max(height, 0.05)); }

}  // namespace toehold::estimator
