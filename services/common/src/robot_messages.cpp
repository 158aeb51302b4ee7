#include "toehold/services/robot_messages.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

#include "toehold/services/wire_conversions.hpp"

namespace toehold::services {

namespace {
using wire::Put;

std::string Hex(uint64_t x) {
  std::ostringstream os;
  os << "0x" << std::hex << x;
  return os.str();
}
}  // namespace

void ToMessage(const plant::SensorReading& in, uint64_t joint_name_hash, toehold_msg_RobotState& out) {
  out.header.stamp_ns = in.stamp_ns;
  out.joint_name_hash = joint_name_hash;
  for (int j = 0; j < kNumJoints; ++j) {
    out.q[j] = in.q(j);
    out.qd[j] = in.qd(j);
    out.tau[j] = in.tau(j);
  }
  Put(in.imu.orientation, out.imu.orientation);
  Put(in.imu.angular_velocity, out.imu.angular_velocity);
  Put(in.imu.linear_acceleration, out.imu.linear_acceleration);
  for (int f = 0; f < 2; ++f) {
    for (int k = 0; k < 4; ++k) out.feet[f].contact_normal_force[k] = in.feet[f].contact_normal_force[k];
    Put(in.feet[f].sole_wrench, out.feet[f].sole_wrench);
  }
}

void ToMessage(const plant::GroundTruthState& in, toehold_msg_GroundTruth& out) {
  out.header.stamp_ns = in.stamp_ns;
  Put(in.X_WP, out.pelvis);
  Put(in.V_WP, out.pelvis_twist);
  Put(in.com, out.com);
  Put(in.com_velocity, out.com_velocity);
  for (int c = 0; c < 8; ++c) {
    Put(in.contacts[c].position, out.contacts[c].position);
    Put(in.contacts[c].force, out.contacts[c].force);
    out.contacts[c].in_contact = in.contacts[c].in_contact;
  }
  for (int f = 0; f < 2; ++f) {
    Put(in.soles[f], out.feet[f]);
  }
  out.non_foot_contact_count = in.non_foot_contact_count;
  out.non_foot_contact_links = in.non_foot_contact_links;
  out.non_foot_penetration = in.non_foot_penetration;
}

std::string CheckJointCommand(const toehold_msg_JointCommand& cmd, uint64_t expected_hash, uint64_t min_tick,
                              bool exact_tick) {
  if (cmd.joint_name_hash != expected_hash) {
    return "joint-name hash: expected " + Hex(expected_hash) + ", got " + Hex(cmd.joint_name_hash) +
           " (the sender's joint list differs from this robot's)";
  }
  if (exact_tick ? cmd.header.tick != min_tick : cmd.header.tick < min_tick) {
    return std::string("tick: expected ") + (exact_tick ? "" : ">= ") + std::to_string(min_tick) + ", got " +
           std::to_string(cmd.header.tick) +
           (cmd.header.tick < min_tick ? " (stale or out of order)" : " (from the future)");
  }
  if (cmd.mode != toehold_msg_COMMAND_OFF && cmd.mode != toehold_msg_COMMAND_TORQUE &&
      cmd.mode != toehold_msg_COMMAND_DAMPING) {
    return "mode: expected OFF, TORQUE or DAMPING, got " + std::to_string(static_cast<int>(cmd.mode));
  }
  for (int j = 0; j < kNumJoints; ++j) {
    if (!std::isfinite(cmd.tau[j]))
      return "tau[" + std::to_string(j) + "]: expected a finite torque, got " + std::to_string(cmd.tau[j]);
  }
  if (!std::isfinite(cmd.damping) || cmd.damping < 0 || cmd.damping > kMaxJointDamping) {
    return "damping: expected a finite value in [0, " + std::to_string(static_cast<long>(kMaxJointDamping)) +
           "] N m s/rad, got " + std::to_string(cmd.damping);
  }
  return {};
}

void FromMessage(const toehold_msg_JointCommand& cmd, plant::JointCommandIn& in) {
  in.mode = cmd.mode == toehold_msg_COMMAND_TORQUE    ? plant::CommandMode::kTorque
            : cmd.mode == toehold_msg_COMMAND_DAMPING ? plant::CommandMode::kDamping
                                                      : plant::CommandMode::kOff;
  in.tau = Eigen::Map<const Eigen::VectorXd>(cmd.tau, kNumJoints);  // no allocation once in.tau has kNumJoints
  in.damping = cmd.damping;
}

plant::JointCommandIn FromMessage(const toehold_msg_JointCommand& cmd) {
  plant::JointCommandIn in;
  FromMessage(cmd, in);
  return in;
}

void RateLimitedWarning::Report(const std::string& detail) {
  ++total_;
  ++since_last_;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ >= period_) {
    spdlog::warn("{}: {} (refused {} since the last report, {} in total)", what_, detail, since_last_, total_);
    last_ = now;
    since_last_ = 0;
  }
}

}  // namespace toehold::services
