// Trajectory pieces of the paper's section V, as plain functions:
// fifth-order height segments, the CoM height z_d = f(x) alternating
// constant and quintic parts (V-B), the orbital energy (31) in closed form
// for a polynomial, and the ICP "ping-pong" trajectory (32) with its t_f.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace toehold::planner {

// f(x) = sum a_i (x - x0)^i on [x0, x1], i = 0..5.
struct Quintic {
  double x0 = 0, x1 = 1;
  std::array<double, 6> a{};
  // Matches value, slope and second derivative at both ends (the paper uses
  // slopes and second derivatives of zero: the neighbouring constant parts).
  static Quintic Fit(double x0, double x1, double f0, double df0, double ddf0, double f1, double df1, double ddf1);
  double F(double x) const;
  double dF(double x) const;
  double ddF(double x) const;
};

// z_d = f(x): straight parts (the paper's constant z_j, or a line of slope
// k_j) on [start_j, end_j), joined by quintics that match value, slope and
// second derivative (zero) at both ends.
class HeightTrajectory {
 public:
  // Knots: each constant part is [start_j, end_j) at height z_j; the quintic
  // joins end_j to start_j+1. Starts must increase; x beyond the ends
  // continues the first and the last part.
  void Add(double start, double end, double z) { AddLine(start, end, start, z, 0.0); }
  // A straight part f(x) = z_ref + slope (x - x_ref) on [start, end) (the
  // pitch line of a staircase: every toe on one line).
  void AddLine(double start, double end, double x_ref, double z_ref, double slope);
  double F(double x) const;
  double dF(double x) const;
  double ddF(double x) const;
  size_t constant_parts() const { return parts_.size(); }
  // The quintic that starts where constant part j ends (j + 1 must exist).
  const Quintic& Join(size_t j) const { return joins_.at(j); }
  // eq. (31) for this piecewise f about the pivot (x_toe, z_toe), s = x - x_toe
  // and heights above the pivot (f - z_toe), at the CoM's x and xdot: the
  // integral runs over the constant and quintic pieces between the pivot and
  // x, each in closed form. It is the quantity the variable-height pendulum
  // on f conserves; > 0 means enough momentum to carry the CoM past the pivot.
  double OrbitalEnergy(double x_toe, double z_toe, double x, double xdot, double g = 9.81) const;

 private:
  struct Part {
    double start, end, x_ref, z_ref, slope;
    double At(double x) const { return z_ref + slope * (x - x_ref); }
  };
  const Quintic* QuinticAt(double x, const Part** line) const;
  std::vector<Part> parts_;
  std::vector<Quintic> joins_;
};

// eq. (31) for the polynomial part of the height trajectory, with s = x - x_toe
// and sdot the CoM's horizontal velocity: 1/2 sdot^2 h(s)^2 + g s^2 f(s)
// - 3 g int_0^s f(xi) xi dxi, h(s) = f(s) - f'(s) s. `p` holds f's
// coefficients in s (f(s) = sum p_i s^i), so the integral is closed form.
double OrbitalEnergy(const std::array<double, 6>& p, double s, double sdot, double g = 9.81);
// int_0^s f(xi) xi dxi for f(s) = sum p_i s^i.
double MomentIntegral(const std::array<double, 6>& p, double s);
// The same polynomial re-expanded about another origin: f(x) = q(x - shift).
std::array<double, 6> ShiftPolynomial(const std::array<double, 6>& p, double shift);

// eq. (32): the desired ICP from waypoint r_j to r_j1 for t in [0, t_f].
struct IcpPingPong {
  Eigen::Vector2d r_j = Eigen::Vector2d::Zero(), r_j1 = Eigen::Vector2d::Zero();
  double omega0 = 3.0, t_f = 0.5;
  // Past t_f: hold r_j1 (a CoP can hold the ICP there), or keep diverging
  // from the pseudo-CMP as (32) does (on a toe line nothing can hold an ICP
  // ahead of it: a reference that stops is one the robot cannot follow).
  bool diverge_past_end = false;
  // t_f from (15) with a constant nominal pseudo-CMP:
  // t_f = ln(|r_j1 - P r_PCMP| / |r_j - P r_PCMP|) / omega0.
  static IcpPingPong Make(const Eigen::Vector2d& r_j, const Eigen::Vector2d& r_j1, const Eigen::Vector2d& pcmp,
                          double omega0);
  Eigen::Vector2d Position(double t) const;
  Eigen::Vector2d Velocity(double t) const;
};

}  // namespace toehold::planner
