#include "toehold/plant/mock_robot.hpp"

#include <cmath>
#include <stdexcept>

#include "toehold/model/algorithms.hpp"

namespace toehold::plant {

MockRobot::MockRobot(const model::Model& model, double period_s, double joint_friction)
    : period_(period_s), friction_(joint_friction), weight_(model.total_mass() * 9.81) {
  model::Data d(model);
  model::CalcMassMatrix(model, d, model.NeutralConfiguration());
  inertia_ = d.M.diagonal().tail(model.nj());
  effort_.resize(model.nj());
  for (int j = 0; j < model.nj(); ++j) effort_(j) = model.joints()[static_cast<size_t>(j)].effort;
  q_ = qd_ = tau_ = Eigen::VectorXd::Zero(model.nj());
  command_.tau = Eigen::VectorXd::Zero(model.nj());
}

void MockRobot::ReadSensors(SensorReading& out) {
  out.stamp_ns = stamp_ns_;
  out.q = q_;
  out.qd = qd_;
  out.tau = tau_;
  out.imu = ImuReading{};
  out.imu.linear_acceleration = Eigen::Vector3d(0, 0, 9.81);
  for (auto& f : out.feet) {
    f.contact_normal_force.fill(weight_ / 8);
    f.sole_wrench.setZero();
    f.sole_wrench(5) = weight_ / 2;
  }
}

void MockRobot::WriteCommand(const JointCommandIn& cmd) {
  if (cmd.mode == CommandMode::kTorque && (cmd.tau.size() != q_.size() || !cmd.tau.allFinite())) {
    throw std::invalid_argument("mock robot: expected " + std::to_string(q_.size()) + " finite torques");
  }
  command_ = cmd;
}

int64_t MockRobot::Step() {
  switch (command_.mode) {
    case CommandMode::kTorque:
      tau_ = command_.tau;
      break;
    case CommandMode::kDamping:
      tau_ = -command_.damping * qd_;
      break;
    case CommandMode::kOff:
      tau_.setZero();
      break;
  }
  for (int j = 0; j < tau_.size(); ++j) {
    if (std::abs(tau_(j)) > effort_(j)) {
      tau_(j) = std::copysign(effort_(j), tau_(j));
      ++torque_clamps_;
    }
  }
  // Semi-implicit Euler with the friction term implicit (stable for any b).
  const Eigen::ArrayXd denom = inertia_.array() + friction_ * period_;
  qd_ = ((inertia_.array() * qd_.array() + period_ * tau_.array()) / denom).matrix();
  q_ += period_ * qd_;
  stamp_ns_ += static_cast<int64_t>(std::llround(period_ * 1e9));
  return stamp_ns_;
}

}  // namespace toehold::plant
