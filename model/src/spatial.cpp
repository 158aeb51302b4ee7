#include "toehold/model/spatial.hpp"

#include <cmath>

namespace toehold::model {

Matrix3d ExpSO3(const Vector3d& omega) {
  const double theta = omega.norm();
  if (theta < 1e-12) return Matrix3d::Identity() + Skew(omega);
  return Eigen::AngleAxisd(theta, omega / theta).toRotationMatrix();
}

Vector3d LogSO3(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  double angle = aa.angle();
  Vector3d axis = aa.axis();
  if (angle > M_PI) {  // keep the angle in [0, pi]
    angle = 2 * M_PI - angle;
    axis = -axis;
  }
  return axis * angle;
}

Transform IntegrateTwist(const Transform& X_AB, const Vector6d& T_A, double dt) {
  const Vector3d phi = T_A.head<3>() * dt;
  const Vector3d rho = T_A.tail<3>() * dt;
  const double theta = phi.norm();
  Matrix3d V;
  if (theta < 1e-8) {
    V = Matrix3d::Identity() + 0.5 * Skew(phi) + Skew(phi) * Skew(phi) / 6.0;
  } else {
    const Matrix3d K = Skew(phi);
    V = Matrix3d::Identity() + (1 - std::cos(theta)) / (theta * theta) * K +
        (theta - std::sin(theta)) / (theta * theta * theta) * K * K;
  }
  Transform E;
  E.R = ExpSO3(phi);
  E.p = V * rho;
  return E * X_AB;
}

}  // namespace toehold::model
