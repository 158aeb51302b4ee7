#include "toehold/estimator/estimator.hpp"

#include <algorithm>
#include <cmath>

namespace toehold::estimator {

using model::Model;
using model::Transform;
using model::Vector3d;

Estimator::Estimator(const Model& model, EstimatorConfig config)
    : model_(model),
      cfg_(config),
      d_(model),
      q_rel_(model.NeutralConfiguration()),
      v_rel_(Eigen::VectorXd::Zero(model.nv())),
      attitude_gain_(AttitudeGain(config)) {
  out_.q = model.NeutralConfiguration();
  out_.v = Eigen::VectorXd::Zero(model.nv());
  model.humanoid();  // throws if the model lacks the frames the estimator needs
}

// One tick: the input's checks, the pelvis attitude from the IMU, the leg
// kinematics to the contact spheres, the IMU prediction (or the world frame
// on the first loaded tick), the correction from the loaded contact points,
// and the output (configuration, CoM, momentum, feet, ICP).
bool Estimator::Update(const SensorInput& s) {
  if (!CheckInput(s)) return false;
  Attitude(s);
  LegKinematics(s);
  if (!PredictOrInitialize(s)) return false;
  CorrectFromContacts(s);
  Output(s);
  return true;
}

bool Estimator::CheckInput(const SensorInput& s) {
  const int nj = model_.nj();
  if (s.q.size() != nj || s.qd.size() != nj) {
    why_ = "joint arrays: expected " + std::to_string(nj) + ", got " + std::to_string(s.q.size());
    return false;
  }
  if (!s.q.allFinite() || !s.qd.allFinite() || !s.imu_orientation.coeffs().allFinite() ||
      !s.imu_angular_velocity.allFinite() || !s.imu_linear_acceleration.allFinite()) {
    why_ = "non-finite value in joint positions, velocities or IMU";
    return false;
  }
  for (const auto& f : s.contact_normal_force)
    for (double x : f)
      if (!std::isfinite(x)) {
        why_ = "non-finite foot force";
        return false;
      }
  const double qn = s.imu_orientation.norm();
  if (qn < 0.5 || qn > 1.5) {
    why_ = "IMU orientation: expected a unit quaternion, got norm " + std::to_string(qn);
    return false;
  }
  for (int j = 0; j < nj; ++j) {
    const model::JointInfo& joint = model_.joints()[j];
    const bool limited = joint.upper > joint.lower;
    if ((limited &&
         (s.q(j) < joint.lower - cfg_.joint_limit_margin || s.q(j) > joint.upper + cfg_.joint_limit_margin)) ||
        std::abs(s.qd(j)) > cfg_.max_joint_speed) {
      why_ = "joint " + joint.name + ": expected within its limits (+-" + std::to_string(cfg_.joint_limit_margin) +
             " rad) and " + std::to_string(cfg_.max_joint_speed) + " rad/s, got " + std::to_string(s.q(j)) + " rad, " +
             std::to_string(s.qd(j)) + " rad/s";
      return false;
    }
  }
  if (s.imu_angular_velocity.norm() > cfg_.max_angular_rate ||
      s.imu_linear_acceleration.norm() > cfg_.max_specific_force) {
    why_ = "IMU: expected at most " + std::to_string(cfg_.max_angular_rate) + " rad/s and " +
           std::to_string(cfg_.max_specific_force) + " m/s^2, got " + std::to_string(s.imu_angular_velocity.norm()) +
           " rad/s and " + std::to_string(s.imu_linear_acceleration.norm()) + " m/s^2";
    return false;
  }
  for (const auto& f : s.contact_normal_force)
    for (double x : f)
      if (std::abs(x) > cfg_.max_contact_force) {
        why_ =
            "foot force: expected at most " + std::to_string(cfg_.max_contact_force) + " N, got " + std::to_string(x);
        return false;
      }
  return true;
}

void Estimator::Attitude(const SensorInput& s) {
  const auto& hl = model_.humanoid();
  // Orientation and angular velocity of the pelvis from the IMU.
  // The IMU sits at r_PI on the pelvis: keep the last tick's lever arm and
  // rate, the accelerometer is integrated at the IMU's own point.
  const Transform& X_PI = model_.frames()[hl.imu_frame].X_body_frame;
  lever_prev_ = lever_;
  omega_prev_ = omega_W_;
  const Eigen::Quaterniond reading = s.imu_orientation.normalized();
  if (attitude_gain_ >= 1 || !have_attitude_) {
    q_WI_ = reading;
    attitude_ticks_ = 1;
  } else {
    // Carried by the gyro (IMU axes), then pulled toward the reading: at
    // first toward the running mean of the readings (see
    // EstimatorConfig::attitude_settles_frame), then at the steady gain.
    const Eigen::Quaterniond turn(model::ExpSO3(0.5 * (gyro_prev_ + s.imu_angular_velocity) * cfg_.dt));
    q_WI_ = (q_WI_ * turn).normalized();
    if (frame_settle_left_ > 0) turn_since_frame_ = (turn_since_frame_ * turn).normalized();
    ++attitude_ticks_;
    const double gain = cfg_.attitude_settles_frame
                            ? std::max(attitude_gain_, 1.0 / static_cast<double>(attitude_ticks_))
                            : attitude_gain_;
    const Vector3d error = model::LogSO3((q_WI_.conjugate() * reading).toRotationMatrix());
    q_WI_ = (q_WI_ * Eigen::Quaterniond(model::ExpSO3(gain * error))).normalized();
  }
  have_attitude_ = true;
  gyro_prev_ = s.imu_angular_velocity;
  R_WI_ = q_WI_.toRotationMatrix();
  R_WP_ = R_WI_ * X_PI.R.transpose();
  omega_W_ = R_WI_ * s.imu_angular_velocity;
  lever_ = R_WP_ * X_PI.p;
}

void Estimator::LegKinematics(const SensorInput& s) {
  const int nj = model_.nj();
  const auto& hl = model_.humanoid();
  // Leg kinematics with the pelvis at the origin (measured orientation):
  // contact points relative to the pelvis, and their velocities when the
  // pelvis does not translate.
  Transform X0;
  X0.R = R_WP_;
  model::SetBasePose(q_rel_, X0);
  q_rel_.tail(nj) = s.q;
  v_rel_.head<3>() = omega_W_;
  v_rel_.segment<3>(3).setZero();
  v_rel_.tail(nj) = s.qd;
  model::CalcForwardKinematics(model_, d_, q_rel_, v_rel_);

  // Each contact point is the bottom of a sphere of radius rho on the sole
  // (a rounded toe or heel): the kinematics hold the sphere's centre, which
  // rolls without slipping when the foot turns on it (toe-off): it moves by
  // omega x rho e_z while the point under it changes. r: the centre relative
  // to the base, u: its velocity from the joints with the base at rest,
  // roll: its velocity rolling on a horizontal surface.
  const double rho = cfg_.contact_radius;
  for (int f = 0; f < 2; ++f) {
    for (int c = 0; c < 4; ++c) {
      const int frame = hl.contact_frame[f][c];
      const Transform X = model::FramePose(model_, d_, frame);
      const model::Vector6d V = model::FrameVelocity(model_, d_, frame, model::ReferenceFrame::kWorldAligned);
      const Vector3d to_centre = rho * X.R.col(2);
      r_[f][c] = X.p + to_centre;
      u_[f][c] = V.tail<3>() + V.head<3>().cross(to_centre);
      roll_[f][c] = V.head<3>().cross(rho * Vector3d::UnitZ());
    }
  }
}

bool Estimator::PredictOrInitialize(const SensorInput& s) {
  const double rho = cfg_.contact_radius;
  const double dt = cfg_.dt;
  const Vector3d g = model_.gravity();
  if (!initialized_) {
    // The lowest loaded sphere centre, raised by how far its load sinks it.
    double lowest = INFINITY;
    bool any = false;
    for (int f = 0; f < 2; ++f)
      for (int c = 0; c < 4; ++c)
        if (s.contact_normal_force[f][c] > cfg_.point_loaded) {
          lowest = std::min(lowest, r_[f][c].z() + Sink(s.contact_normal_force[f][c]));
          any = true;
        }
    if (!any) {
      why_ = "no loaded contact point yet: the world frame is set on the ground under the feet";
      out_.valid = false;
      return false;
    }
    p_ = Vector3d(cfg_.initial_pelvis_xy.x(), cfg_.initial_pelvis_xy.y(), rho - lowest);
    const bool anchored_to_world = have_world_anchor_;  // the soles say where the frame is: no settling
    if (have_world_anchor_) {
      // Each loaded sphere centre of a supporting foot where its anchored sole
      // puts it (sunk by its load), minus where it is from the pelvis.
      Vector3d sum = Vector3d::Zero();
      double w = 0;
      const auto& hl = model_.humanoid();
      for (int f = 0; f < 2; ++f) {
        if (!anchor_supporting_[f]) continue;
        const Transform X_sole_inv = model::FramePose(model_, d_, hl.sole_frame[f]).Inverse();
        for (int c = 0; c < 4; ++c) {
          const double fn = s.contact_normal_force[f][c];
          if (!(fn > cfg_.point_loaded)) continue;
          const Vector3d centre = anchor_soles_[f].Apply(X_sole_inv.Apply(r_[f][c])) - Vector3d(0, 0, Sink(fn));
          sum += fn * (centre - r_[f][c]);
          w += fn;
        }
      }
      if (w > 0) p_ = sum / w;
      have_world_anchor_ = false;  // once: a Reset later starts from the configuration's frame
    }
    // Velocity: from the loaded points' kinematics (they are taken as still).
    // And the loaded points' mean lever from the pelvis, for the frame's settling.
    v_.setZero();
    Vector3d lever = Vector3d::Zero();
    double w0 = 0;
    for (int f = 0; f < 2; ++f)
      for (int c = 0; c < 4; ++c)
        if (s.contact_normal_force[f][c] > cfg_.point_loaded) {
          v_ += s.contact_normal_force[f][c] * (roll_[f][c] - u_[f][c]);
          lever += s.contact_normal_force[f][c] * r_[f][c];
          w0 += s.contact_normal_force[f][c];
        }
    v_ /= w0;
    // The frame's settling: once the filter's gain is down to K.
    frame_settle_left_ = 0;
    if (cfg_.attitude_settles_frame && attitude_gain_ < 1 && !anchored_to_world) {
      lever_at_frame_ = lever / w0;
      q_WI_at_frame_ = q_WI_;
      turn_since_frame_ = Eigen::Quaterniond::Identity();
      frame_settle_left_ = std::lround(std::ceil(1.0 / attitude_gain_));
    }
    for (auto& f : loaded_) f.fill(false);
    for (auto& f : has_anchor_) f.fill(false);
    unsettled_ticks_ = 1 << 20;  // the first loaded points count at once
    initialized_ = true;
  } else {
    // Predict with the IMU at its own point I: a_I = R f + g, then back to
    // the pelvis origin with this tick's lever arm (v_P = v_I - omega x r_PI).
    const Vector3d a = R_WI_ * s.imu_linear_acceleration + g;
    if (cfg_.imu_at_its_point) {
      Vector3d p_I = p_ + lever_prev_, v_I = v_ + omega_prev_.cross(lever_prev_);
      p_I += v_I * dt + 0.5 * a * dt * dt;
      v_I += a * dt;
      p_ = p_I - lever_;
      v_ = v_I - omega_W_.cross(lever_);
    } else {  // the IMU's reading taken as the pelvis origin's (see EstimatorConfig::imu_at_its_point)
      p_ += v_ * dt + 0.5 * a * dt * dt;
      v_ += a * dt;
    }
  }
  return true;
}

void Estimator::SettleFrame() {
  // R0' = R_now T^-1 (T the gyro's turn since the frame was set, IMU axes):
  // the first lever r0 = R0 r0_I turned by R0' instead.
  const Eigen::Quaterniond q_then = (q_WI_ * turn_since_frame_.conjugate()).normalized();
  const Vector3d r0_I = q_WI_at_frame_.conjugate() * lever_at_frame_;
  Vector3d shift = q_then * r0_I - lever_at_frame_;
  shift.z() = 0;  // the ground stays at z = 0
  p_ += shift;
  for (int f = 0; f < 2; ++f)
    for (int c = 0; c < 4; ++c) anchor_[f][c] += shift;
}

void Estimator::CorrectFromContacts(const SensorInput& s) {
  const double dt = cfg_.dt;
  if (frame_settle_left_ > 0 && --frame_settle_left_ == 0) SettleFrame();
  // Kinematic measurement from the loaded contact points, each held where it
  // was when it became loaded.
  // A newly loaded point (a foot touching down) settles first: for
  // `settle_time` its anchor follows the estimate (the impact may still move
  // it) and it does not count, as long as settled points carry the estimate
  // (or did until settle_dead_reckoning ago).
  Vector3d p_kin = Vector3d::Zero(), v_kin = Vector3d::Zero();
  double wsum = 0;
  auto sink = [&](double fn) { return Vector3d(0, 0, Sink(fn)); };
  const int settle_ticks = static_cast<int>(std::lround(cfg_.settle_time / dt));
  bool any_settled = false;
  for (int f = 0; f < 2; ++f) {
    for (int c = 0; c < 4; ++c) {
      const double fn = s.contact_normal_force[f][c];
      const bool was = loaded_[f][c];
      const bool now = was ? fn > 0.3 * cfg_.point_loaded : fn > cfg_.point_loaded;
      loaded_ticks_[f][c] = now ? (was ? loaded_ticks_[f][c] + 1 : 0) : 0;
      const bool flickered = unloaded_ticks_[f][c] * dt <= cfg_.flicker_time;
      unloaded_ticks_[f][c] = now ? 0 : std::min(unloaded_ticks_[f][c] + 1, 1 << 30);
      if (now && !was) {
        // A point that only flickered (reloads soon where it was anchored)
        // keeps its anchor; a new foothold gets one.
        const Vector3d here = p_ + r_[f][c] + sink(fn);
        if (has_anchor_[f][c] && flickered && (here - anchor_[f][c]).norm() < cfg_.reanchor_distance) {
          loaded_ticks_[f][c] = settle_ticks;
        } else {
          anchor_[f][c] = here;
        }
        has_anchor_[f][c] = true;
      }
      loaded_[f][c] = now;
      any_settled |= now && loaded_ticks_[f][c] >= settle_ticks;
    }
  }
  // A landing foot's impact can bounce the stance foot off for a few ticks:
  // its settling points keep waiting then, the estimate dead-reckoning on the
  // IMU, rather than anchoring where the impact leaves them.
  const int dead_reckoning_ticks = static_cast<int>(std::lround(cfg_.settle_dead_reckoning / dt));
  const bool carried = any_settled || unsettled_ticks_ < dead_reckoning_ticks;
  unsettled_ticks_ = any_settled ? 0 : unsettled_ticks_ + 1;
  auto settling = [&](int f, int c) { return carried && loaded_ticks_[f][c] < settle_ticks; };
  for (int f = 0; f < 2; ++f) {
    for (int c = 0; c < 4; ++c) {
      if (!loaded_[f][c] || settling(f, c)) continue;
      const double fn = s.contact_normal_force[f][c];
      anchor_[f][c] += roll_[f][c] * dt;
      p_kin += fn * (anchor_[f][c] - sink(fn) - r_[f][c]);
      v_kin += fn * (roll_[f][c] - u_[f][c]);
      wsum += fn;
    }
  }
  // A settling point's anchor follows the estimate.
  for (int f = 0; f < 2; ++f)
    for (int c = 0; c < 4; ++c)
      if (loaded_[f][c] && settling(f, c)) anchor_[f][c] = p_ + r_[f][c] + sink(s.contact_normal_force[f][c]);
  if (wsum > 0) {
    p_kin /= wsum;
    v_kin /= wsum;
    v_ += std::min(1.0, cfg_.velocity_gain * dt) * (v_kin - v_);
    p_ += std::min(1.0, cfg_.position_gain * dt) * (p_kin - p_);
  }
}

double AttitudeGain(const EstimatorConfig& c) {
  const double r = c.imu_orientation_noise * c.imu_orientation_noise;
  if (!(r > 0)) return 1.0;
  const double q = (c.gyro_noise * c.dt) * (c.gyro_noise * c.dt);
  const double p = 0.5 * (q + std::sqrt(q * q + 4 * q * r));  // the prediction's variance, stationary
  const double floor = c.attitude_time_constant_max > 0 ? c.dt / c.attitude_time_constant_max : 0.0;
  return std::clamp(p / (p + r), floor, 1.0);
}

// The sole's compliance: a point loaded with fn sinks fn / sole_stiffness (0: rigid).
double Estimator::Sink(double fn) const {
  return cfg_.sole_stiffness > 0 ? std::max(fn, 0.0) / cfg_.sole_stiffness : 0.0;
}

void Estimator::Output(const SensorInput& s) {
  const int nj = model_.nj();
  const auto& hl = model_.humanoid();
  const double rho = cfg_.contact_radius;
  const Vector3d g = model_.gravity();
  // The estimate in the model's terms, then CoM, momentum, feet.
  Transform X_WP;
  X_WP.R = R_WP_;
  X_WP.p = p_;
  model::SetBasePose(out_.q, X_WP);
  out_.q.tail(nj) = s.q;
  out_.v.head<3>() = omega_W_;
  out_.v.segment<3>(3) = v_ - omega_W_.cross(p_);  // twist linear part: velocity at the world origin
  out_.v.tail(nj) = s.qd;
  out_.V_WP << omega_W_, v_;
  model::CalcCentroidalMomentumMatrix(model_, d_, out_.q, out_.v);
  out_.com = d_.com;
  out_.com_velocity = d_.com_velocity;
  out_.h_c = d_.h_c;
  double support_z = 0, support_w = 0;
  for (int f = 0; f < 2; ++f) {
    out_.feet[f] = model::FramePose(model_, d_, hl.sole_frame[f]);
    double fz = 0;
    for (int c = 0; c < 4; ++c) {
      fz += s.contact_normal_force[f][c];
      if (loaded_[f][c]) {
        support_z += s.contact_normal_force[f][c] * (anchor_[f][c].z() - rho);
        support_w += s.contact_normal_force[f][c];
      }
    }
    out_.foot_normal_force[f] = fz;
    out_.foot_in_contact[f] = out_.foot_in_contact[f] ? fz > cfg_.contact_off : fz > cfg_.contact_on;
  }
  if (support_w > 0) {
    support_z /= support_w;
  } else {
    support_z = std::min(out_.feet[0].p.z(), out_.feet[1].p.z());
  }
  out_.omega0 = NominalOmega0(out_.com.z() - support_z, -g.z());
  out_.icp = out_.com + out_.com_velocity / out_.omega0;  // eq. (13)
  out_.icp.z() = 0;
  out_.valid = true;
  why_.clear();
}

}  // namespace toehold::estimator
