// The checks the robot side applies to joint_command before obeying it.
#include "toehold/services/robot_messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace toehold::services {
namespace {

toehold_msg_JointCommand Valid(uint64_t tick) {
  toehold_msg_JointCommand c;
  std::memset(&c, 0, sizeof c);
  c.header.tick = tick;
  c.joint_name_hash = 42;
  c.mode = toehold_msg_COMMAND_TORQUE;
  return c;
}

TEST(JointCommandCheck, AcceptsAValidCommand) { EXPECT_EQ(CheckJointCommand(Valid(5), 42, 5, true), ""); }

TEST(JointCommandCheck, RefusesEachMalformedField) {
  auto c = Valid(5);
  c.joint_name_hash = 43;
  EXPECT_NE(CheckJointCommand(c, 42, 5, true).find("joint-name hash: expected 0x2a, got 0x2b"), std::string::npos);
  c = Valid(4);
  EXPECT_EQ(CheckJointCommand(c, 42, 5, true), "tick: expected 5, got 4 (stale or out of order)");
  c = Valid(6);
  EXPECT_EQ(CheckJointCommand(c, 42, 5, true), "tick: expected 5, got 6 (from the future)");
  EXPECT_EQ(CheckJointCommand(c, 42, 5, false), "");
  c = Valid(5);
  c.tau[7] = std::nan("");
  EXPECT_NE(CheckJointCommand(c, 42, 5, true).find("tau[7]: expected a finite torque"), std::string::npos);
  c = Valid(5);
  c.tau[0] = INFINITY;
  EXPECT_NE(CheckJointCommand(c, 42, 5, true).find("tau[0]"), std::string::npos);
  c = Valid(5);
  c.damping = -1;
  EXPECT_NE(CheckJointCommand(c, 42, 5, true).find("damping"), std::string::npos);
  c.damping = 1e4;
  EXPECT_NE(CheckJointCommand(c, 42, 5, true).find("damping: expected a finite value in [0, 200"), std::string::npos)
      << CheckJointCommand(c, 42, 5, true);
  c.damping = kMaxJointDamping;
  EXPECT_EQ(CheckJointCommand(c, 42, 5, true), "");
  c = Valid(5);
  c.mode = static_cast<toehold_msg_CommandMode>(9);
  EXPECT_NE(CheckJointCommand(c, 42, 5, true).find("mode: expected OFF, TORQUE or DAMPING, got 9"), std::string::npos);
}

}  // namespace
}  // namespace toehold::services
