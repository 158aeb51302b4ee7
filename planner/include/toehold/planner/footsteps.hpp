// Footsteps and swing-foot trajectories (paper section V-A): footsteps from
// the stairs' geometry (constant step width, tread and rise; the toes just
// past each step's nosing, so only they touch it) or for flat ground, and a
// swing position trajectory from the lift-off position through a waypoint to
// the target.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace toehold::planner {

struct Footstep {
  int foot = 0;                                    // 0 left, 1 right
  Eigen::Vector3d sole = Eigen::Vector3d::Zero();  // sole frame origin, world
  Eigen::Vector3d toe = Eigen::Vector3d::Zero();   // centre of the toe line, world
  bool toes_only = false;                          // stance on the toes (a stair's nosing)
  double yaw = 0;                                  // sole heading, rad
};

struct StairsGeometry {
  double tread = 0.15, rise = 0.35, start_x = 0.2;
  int count = 10;
};

// One footstep per step, alternating feet (the right foot first), toes
// `toe_margin` past step j's nosing at x = start_x + (j - 1) tread.
// `toe_ahead` is how far the toe line lies ahead of the sole origin.
std::vector<Footstep> StairFootsteps(const StairsGeometry& stairs, int steps, double step_width, double toe_ahead,
                                     double toe_margin = 0.02);
// The two steps that close a climb to the top of the stairs: the other foot
// onto the top landing, flat, its heel `toe_margin` past the top step's
// nosing (`heel_behind`: how far the heel lies behind the sole origin), then
// `last`'s foot (the climb's last footstep, on its toes at that nosing)
// beside it. The robot halts with both feet flat on the top, as on flat
// ground: no foot left on a toe line, no leg stretched down a step.
std::vector<Footstep> ClosingFootsteps(const StairsGeometry& stairs, const Footstep& last, double toe_ahead,
                                       double heel_behind, double toe_margin = 0.02);
// Flat ground: steps of `length`, alternating feet from the right.
std::vector<Footstep> FlatFootsteps(int steps, double length, double step_width, double toe_ahead,
                                    double start_x = 0.0);

// A polynomial per axis from p0 at rest (zero velocity and acceleration)
// through waypoints at given fractions of the duration to p1 at rest: degree
// 6 with one waypoint (at T/2), degree 5 + n with n.
class SwingTrajectory {
 public:
  struct Waypoint {
    double fraction;  // of T, in (0, 1)
    Eigen::Vector3d p;
  };
  SwingTrajectory(const Eigen::Vector3d& p0, const Eigen::Vector3d& waypoint, const Eigen::Vector3d& p1, double T)
      : SwingTrajectory(p0, std::vector<Waypoint>{{0.5, waypoint}}, p1, T) {}
  SwingTrajectory(const Eigen::Vector3d& p0, const std::vector<Waypoint>& waypoints, const Eigen::Vector3d& p1,
                  double T);
  double duration() const { return T_; }
  Eigen::Vector3d Position(double t) const;
  Eigen::Vector3d Velocity(double t) const;
  Eigen::Vector3d Acceleration(double t) const;

 private:
  double T_;
  std::array<Eigen::VectorXd, 3> c_;  // coefficients in tau = t / T
};

}  // namespace toehold::planner
