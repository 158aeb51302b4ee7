// Conversions between the robot seam's plain types and the wire types, and
// the checks a consumer applies before it trusts a sample.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "toehold.h"
#include "toehold/plant/robot_interface.hpp"
#include "toehold/plant/simulation.hpp"

namespace toehold::services {

constexpr int kNumJoints = 26;  // the IDL's fixed joint arrays
static_assert(sizeof(toehold_msg_RobotState::q) == kNumJoints * sizeof(double));
// The planner's upper-body reference (spine 3, neck 3, arms 2 x 4).
constexpr int kNumUpperBodyJoints = sizeof(toehold_msg_PlannerReference::upper_body_q) / sizeof(double);
// An operator footstep plan's longest (the IDL's footsteps[] bound).
constexpr uint32_t kMaxFootsteps = sizeof(toehold_msg_OperatorCommand::footsteps) / sizeof(toehold_msg_Footstep);

void ToMessage(const plant::SensorReading& in, uint64_t joint_name_hash, toehold_msg_RobotState& out);
void ToMessage(const plant::GroundTruthState& in, toehold_msg_GroundTruth& out);

// N m s/rad: the most joint damping a command may ask for. A joint damped
// harder than this at 1 kHz is no longer a damper but a stiff lock
// (b dt / I > 1 on the lightest joints); the controller's safe damping is 8.
constexpr double kMaxJointDamping = 200.0;

// Why a joint_command was refused; empty when it is acceptable.
// `expected_tick` is the tick the receiver is waiting for (lockstep) or the
// lowest tick it still accepts (realtime: anything newer than the last one).
std::string CheckJointCommand(const toehold_msg_JointCommand& cmd, uint64_t expected_hash, uint64_t min_tick,
                              bool exact_tick);
plant::JointCommandIn FromMessage(const toehold_msg_JointCommand& cmd);
// Into `in` (the hot path's: no allocation once in.tau has the joint count).
void FromMessage(const toehold_msg_JointCommand& cmd, plant::JointCommandIn& in);

// Logs a recurring problem at most once per period, with how many happened since.
class RateLimitedWarning {
 public:
  explicit RateLimitedWarning(std::string what, std::chrono::milliseconds period = std::chrono::seconds(1))
      : what_(std::move(what)), period_(period) {}
  void Report(const std::string& detail);
  uint64_t total() const { return total_; }

 private:
  std::string what_;
  std::chrono::milliseconds period_;
  std::chrono::steady_clock::time_point last_{};
  uint64_t total_ = 0, since_last_ = 0;
};

}  // namespace toehold::services
