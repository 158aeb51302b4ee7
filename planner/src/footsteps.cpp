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

std::vector<Footstep> ClosingFootsteps(const StairsGeometry& s, const Footstep& last, double toe_ahead,
                                       double heel_behind, double toe_margin) {
  if (!(heel_behind >= 0) || !(toe_ahead > 0)) {
    throw std::invalid_argument("ClosingFootsteps: expected the heel behind and the toe ahead of the sole");
  }
  std::vector<Footstep> out(2);
  for (int i = 0; i < 2; ++i) {
    Footstep& f = out[static_cast<size_t>(i)];
    f.foot = i == 0 ? 1 - last.foot : last.foot;
    f.yaw = last.yaw;
    const double y = i == 0 ? -last.sole.y() : last.sole.y();
    f.sole = Eigen::Vector3d(s.start_x + (s.count - 1) * s.tread + toe_margin + heel_behind, y, s.count * s.rise);
    f.toe = f.sole + Eigen::Vector3d(toe_ahead, 0, 0);
    f.toes_only = false;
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

SwingTrajectory::SwingTrajectory(const Eigen::Vector3d& p0, const std::vector<Waypoint>& waypoints,
                                 const Eigen::Vector3d& p1, double T)
    : T_(T) {
  if (!(T > 0)) throw std::invalid_argument("SwingTrajectory: duration must be positive");
  if (waypoints.empty() || waypoints.size() > 4)
    throw std::invalid_argument("SwingTrajectory: expected 1 to 4 waypoints");
  for (const Waypoint& w : waypoints) {
    if (!(w.fraction > 0 && w.fraction < 1))
      throw std::invalid_argument("SwingTrajectory: waypoint fractions must lie in (0, 1)");
  }
  // Conditions in tau in [0, 1]: value, first and second derivative at 0
  // and 1, value at each waypoint.
  const int n = 6 + static_cast<int>(waypoints.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  A(0, 0) = 1;  // p(0)
  A(1, 1) = 1;  // p'(0)
  A(2, 2) = 2;  // p''(0)
  for (int i = 0; i < n; ++i) {
    A(3, i) = 1;            // p(1)
    A(4, i) = i;            // p'(1)
    A(5, i) = i * (i - 1);  // p''(1)
    for (size_t k = 0; k < waypoints.size(); ++k) A(6 + static_cast<int>(k), i) = std::pow(waypoints[k].fraction, i);
  }
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::VectorXd b(n);
    b.head<6>() << p0(axis), 0, 0, p1(axis), 0, 0;
    for (size_t k = 0; k < waypoints.size(); ++k) b(6 + static_cast<int>(k)) = waypoints[k].p(axis);
    c_[static_cast<size_t>(axis)] = lu.solve(b);
  }
}

Eigen::Vector3d SwingTrajectory::Position(double t) const {
  const double u = std::clamp(t / T_, 0.0, 1.0);
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    double v = 0;
    for (int i = static_cast<int>(c_[0].size()) - 1; i >= 0; --i) v = v * u + c_[static_cast<size_t>(k)](i);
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
    for (int i = static_cast<int>(c_[0].size()) - 1; i >= 1; --i) v = v * u + i * c_[static_cast<size_t>(k)](i);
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
    for (int i = static_cast<int>(c_[0].size()) - 1; i >= 2; --i)
      v = v * u + i * (i - 1) * c_[static_cast<size_t>(k)](i);
    p(k) = v / (T_ * T_);
  }
  return p;
}

}  // namespace toehold::planner
