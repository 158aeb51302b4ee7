// Random robot states for the dynamics tests.
#pragma once

#include <random>

#include "toehold/model/algorithms.hpp"

namespace toehold::model::test {

inline const Model& Robot() {
  static const Model model = Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  return model;
}

struct RandomState {
  Eigen::VectorXd q, v, vdot;
};

// Joint positions uniform within their limits, the pelvis anywhere within
// 1 m of the origin in any orientation, velocities up to 2 rad/s (m/s),
// accelerations up to 5 rad/s^2.
inline RandomState MakeRandomState(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RandomState s;
  s.q = model.NeutralConfiguration();
  for (int j = 0; j < model.nj(); ++j) {
    const auto& info = model.joints()[j];
    const double lo = std::isfinite(info.lower) ? info.lower : -M_PI;
    const double hi = std::isfinite(info.upper) ? info.upper : M_PI;
    s.q(Model::PositionIndex(j)) = lo + (hi - lo) * 0.5 * (u(rng) + 1.0);
  }
  Eigen::Quaterniond quat(u(rng), u(rng), u(rng), u(rng));
  quat.normalize();
  s.q.head<3>() = Eigen::Vector3d(u(rng), u(rng), 1.0 + 0.5 * u(rng));
  s.q(3) = quat.x();
  s.q(4) = quat.y();
  s.q(5) = quat.z();
  s.q(6) = quat.w();
  s.v = Eigen::VectorXd::NullaryExpr(model.nv(), [&] { return 2.0 * u(rng); });
  s.vdot = Eigen::VectorXd::NullaryExpr(model.nv(), [&] { return 5.0 * u(rng); });
  return s;
}

inline double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

}  // namespace toehold::model::test
