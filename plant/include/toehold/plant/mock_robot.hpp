// A stand-in robot for exercising the real-robot seam without physics
// engines: every joint is an independent rotor, q'' = (tau - b q') / I_j,
// with I_j the mass matrix diagonal at the neutral pose; the pelvis is held
// upright, the IMU reads gravity, each foot carries half the weight.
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

 private:
  double period_, friction_, weight_;
  Eigen::VectorXd inertia_, q_, qd_, tau_;
  JointCommandIn command_;
  int64_t stamp_ns_ = 0;
};

}  // namespace toehold::plant
