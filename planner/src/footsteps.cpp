#include "toehold/planner/footsteps.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toehold::planner {

std::vector<Footstep> StairFootsteps(const StairsGeometry& s, int steps, double step_width, double toe_ahead,
                                     double toe_margin) {
  if (steps > s.count) throw std::invalid_argument("StairFootsteps: more steps than the stairs have");
  std::vector<Footstep> out;
  for (int j = 1; j <= steps; ++j) {
    Footstep f;
    f.foot = j % 2 == 1 ? 1 : 0;
    const double y = f.foot == 0 ? step_width / 2 : -step_width / 2;
    f.toe = Eigen::Vector3d(s.start_x + (j - 1) * s.tread + toe_margin, y, j * s.rise);
    f.sole = f.toe - Eigen::Vector3d(toe_ahead, 0, 0);
    out.push_back(f);
  }
  return out;
}

std::vector<Footstep> FlatFootsteps(int steps, double length, double step_width, double toe_ahead, double start_x) {
  std::vector<Footstep> out;
  for (int j = 1; j <= steps; ++j) {
    Footstep f;
    f.foot = j % 2 == 1 ? 1 : 0;
    const double y = f.foot == 0 ? step_width / 2 : -step_width / 2;
    f.sole = Eigen::Vector3d(start_x + j * length, y, 0);
    f.toe = f.sole + Eigen::Vector3d(toe_ahead, 0, 0);
    out.push_back(f);
  }
  return out;
}

SwingTrajectory::SwingTrajectory(const Eigen::Vector3d& p0, const Eigen::Vector3d& w, const Eigen::Vector3d& p1, double T)
    : T_(T) {
  if (!(T > 0)) throw std::invalid_argument("SwingTrajectory: duration must be positive");
  // Conditions in tau in [0, 1]: value, first and second derivative at 0
  // and 1, value at 1/2.
  Eigen::Matrix<double, 7, 7> A = Eigen::Matrix<double, 7, 7>::Zero();
  A(0, 0) = 1;                      // p(0)
  A(1, 1) = 1;                      // p'(0)
  A(2, 2) = 2;                      // p''(0)
  for (int i = 0; i < 7; ++i) {
    A(3, i) = 1;                    // p(1)
    A(4, i) = i;                    // p'(1)
    A(5, i) = i * (i - 1);          // p''(1)
    A(6, i) = std::pow(0.5, i);     // p(1/2) = waypoint
  }
  const Eigen::PartialPivLU<Eigen::Matrix<double, 7, 7>> lu(A);
  for (int k = 0; k < 3; ++k) {
    Eigen::Matrix<double, 7, 1> b;
    b << p0(k), 0, 0, p1(k), 0, 0, w(k);
    c_[static_cast<size_t>(k)] = lu.solve(b);
  }
}

Eigen::Vector3d SwingTrajectory::Position(double t) const {
  const double u = std::clamp(t / T_, 0.0, 1.0);
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    double v = 0;
    for (int i = 6; i >= 0; --i) v = v * u + c_[static_cast<size_t>(k)](i);
    p(k) = v;
  }
  return p;
}

Eigen::Vector3d SwingTrajectory::Velocity(double t) const {
  if (t <= 0 || t >= T_) return Eigen::Vector3d::Zero();
  const double u = t / T_;
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    double v = 0;
    for (int i = 6; i >= 1; --i) v = v * u + i * c_[static_cast<size_t>(k)](i);
    p(k) = v / T_;
  }
  return p;
}

Eigen::Vector3d SwingTrajectory::Acceleration(double t) const {
  if (t <= 0 || t >= T_) return Eigen::Vector3d::Zero();
  const double u = t / T_;
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    double v = 0;
    for (int i = 6; i >= 2; --i) v = v * u + i * (i - 1) * c_[static_cast<size_t>(k)](i);
    p(k) = v / (T_ * T_);
  }
  return p;
}

}  // namespace toehold::planner
