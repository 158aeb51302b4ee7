// A stand-in robot for exercising the real-robot seam without physics
// engines: every joint is an independent rotor, q'' = (tau - b q') / I_j,
// with I_j the mass matrix diagonal at the neutral pose; the pelvis is held
// upright, the IMU reads gravity, each foot carries half the weight. Its
// drives saturate as a robot's do: each joint's torque (commanded, or the
// damping's) is clamped to the URDF effort limit, and the joint-ticks that
// were are counted.
#pragma once

#include "toehold/model/model.hpp"
#include "toehold/plant/robot_interface.hpp"

namespace toehold::plant {

class MockRobot final : public RobotInterface {
 public:
  MockRobot(const model::Model& model, double period_s = 1e-3, double joint_friction = 0.5);
  int num_joints() const override { return static_cast<int>(q_.size()); }
  void ReadSensors(SensorReading& out) override;
  void WriteCommand(const JointCommandIn& cmd) override;
  int64_t Step() override;
  int64_t Now() const override { return stamp_ns_; }
  const Eigen::VectorXd& q() const { return q_; }
  uint64_t torque_clamps() const { return torque_clamps_; }  // joint-ticks with |tau| above the effort limit

 private:
  double period_, friction_, weight_;
  Eigen::VectorXd inertia_, effort_, q_, qd_, tau_;
  JointCommandIn command_;
  int64_t stamp_ns_ = 0;
  uint64_t torque_clamps_ = 0;
};

}  // namespace toehold::plant
