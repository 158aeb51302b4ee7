// The real-robot seam: what a robot (simulated or real) gives and takes,
// in plain C++ types (no DDS). The plant service talks only to this; the ODE
// world is one implementation, the mock bridge another, a hardware bridge a
// third. Units SI, joint order = the URDF's (wire order).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace toehold::plant {

struct ImuReading {
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // IMU frame in world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();       // IMU frame
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();    // specific force, IMU frame
};

struct FootReading {
  std::array<double, 4> contact_normal_force{};  // toe left, toe right, heel left, heel right
  Eigen::Matrix<double, 6, 1> sole_wrench = Eigen::Matrix<double, 6, 1>::Zero();  // (tau; f) at the sole, sole axes
};

struct SensorReading {
  int64_t stamp_ns = 0;
  Eigen::VectorXd q, qd, tau;  // nj each
  ImuReading imu;
  std::array<FootReading, 2> feet;  // 0 = left, 1 = right
};

enum class CommandMode { kOff, kTorque, kDamping };

struct JointCommandIn {
  CommandMode mode = CommandMode::kDamping;
  Eigen::VectorXd tau;  // nj, used in kTorque
  double damping = 0;   // N m s/rad, used in kDamping
};

class RobotInterface {
 public:
  virtual ~RobotInterface() = default;
  virtual int num_joints() const = 0;
  // Reads every sensor of the current instant into `out` (sized by the caller).
  virtual void ReadSensors(SensorReading& out) = 0;
  // Holds `cmd` until the next WriteCommand.
  virtual void WriteCommand(const JointCommandIn& cmd) = 0;
  // Advances by one control period (simulation) or waits for the next
  // (hardware); returns the new time stamp.
  virtual int64_t Step() = 0;
  virtual int64_t Now() const = 0;
};

}  // namespace toehold::plant
