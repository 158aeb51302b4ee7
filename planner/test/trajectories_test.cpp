// The planner's trajectory pieces against independent computations:
// quintic joins continuous in f, f', f''; the orbital energy's closed form
// against quadrature and against its conservation along the
// variable-height inverted pendulum; the ICP ping-pong reaching its
// waypoint at t_f, consistent with (15).
#include "toehold/planner/trajectories.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace toehold::planner {
namespace {

TEST(Quintic, MatchesValueSlopeAndCurvatureAtBothEnds) {
  const Quintic q = Quintic::Fit(0.2, 0.5, 1.0, 0.3, -2.0, 1.35, -0.1, 4.0);
  EXPECT_NEAR(q.F(0.2), 1.0, 1e-12);
  EXPECT_NEAR(q.dF(0.2), 0.3, 1e-12);
  EXPECT_NEAR(q.ddF(0.2), -2.0, 1e-12);
  EXPECT_NEAR(q.F(0.5), 1.35, 1e-12);
  EXPECT_NEAR(q.dF(0.5), -0.1, 1e-10);
  EXPECT_NEAR(q.ddF(0.5), 4.0, 1e-9);
  // Derivatives agree with finite differences.
  const double h = 1e-6, x = 0.37;
  EXPECT_NEAR(q.dF(x), (q.F(x + h) - q.F(x - h)) / (2 * h), 1e-8);
  EXPECT_NEAR(q.ddF(x), (q.dF(x + h) - q.dF(x - h)) / (2 * h), 1e-6);
}

TEST(HeightTrajectory, JoinsAreContinuousInValueSlopeAndCurvature) {
  // The stair climb's shape: constant, rise by 35 cm, constant, rise again.
  HeightTrajectory z;
  z.Add(0.0, 0.10, 1.05);
  z.Add(0.25, 0.30, 1.40);
  z.Add(0.45, 0.60, 1.75);
  for (double knot : {0.10, 0.25, 0.30, 0.45}) {
    const double e = 1e-9;
    EXPECT_NEAR(z.F(knot - e), z.F(knot + e), 1e-8) << knot;
    EXPECT_NEAR(z.dF(knot - e), z.dF(knot + e), 1e-6) << knot;
    EXPECT_NEAR(z.ddF(knot - e), z.ddF(knot + e), 1e-4) << knot;
  }
  EXPECT_DOUBLE_EQ(z.F(0.05), 1.05);
  EXPECT_DOUBLE_EQ(z.F(0.27), 1.40);
  EXPECT_DOUBLE_EQ(z.F(2.0), 1.75);
  EXPECT_NEAR(z.F(0.175), 1.225, 1e-12) << "symmetric quintic: half way at the middle";
}

// f as a polynomial in s = x - x_toe for the quintic that joins two heights.
std::array<double, 6> Example(double x_toe) {
  const Quintic q = Quintic::Fit(0.0, 0.15, 1.00, 0, 0, 1.35, 0, 0);
  return ShiftPolynomial(q.a, q.x0 - x_toe);  // f(x) = q(x - x0) = q(s + x_toe - x0)
}

double Eval(const std::array<double, 6>& p, double s) {
  double v = 0;
  for (int i = 5; i >= 0; --i) v = v * s + p[static_cast<size_t>(i)];
  return v;
}

TEST(OrbitalEnergy, ClosedFormMatchesQuadratureOfEq31) {
  const auto p = Example(0.05);
  const double g = 9.81;
  for (double s : {-0.04, 0.01, 0.07, 0.1}) {
    const double sdot = 0.4;
    // Simpson's rule for int_0^s f(xi) xi dxi; f' by central differences.
    const int n = 2000;
    double integral = 0;
    for (int k = 0; k <= n; ++k) {
      const double xi = s * k / n, w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
      integral += w * Eval(p, xi) * xi;
    }
    integral *= s / n / 3;
    const double f = Eval(p, s), df = (Eval(p, s + 1e-6) - Eval(p, s - 1e-6)) / 2e-6;
    const double h = f - df * s;
    const double numeric = 0.5 * sdot * sdot * h * h + g * s * s * f - 3 * g * integral;
    EXPECT_NEAR(OrbitalEnergy(p, s, sdot, g), numeric, 1e-8 * std::max(1.0, std::abs(numeric))) << s;
  }
}

TEST(OrbitalEnergy, IsConservedAlongTheVariableHeightPendulum) {
  // CoM on z = f(s) over a point foot: sddot (f - s f') = s (g + f'' sdot^2).
  const auto p = Example(0.05);
  auto f = [&](double s) { return Eval(p, s); };
  auto df = [&](double s) { return (f(s + 1e-5) - f(s - 1e-5)) / 2e-5; };
  auto ddf = [&](double s) { return (f(s + 1e-4) - 2 * f(s) + f(s - 1e-4)) / 1e-8; };
  const double g = 9.81;
  auto acc = [&](double s, double v) { return s * (g + ddf(s) * v * v) / (f(s) - s * df(s)); };
  double s = -0.05, v = 0.6;
  const double e0 = OrbitalEnergy(p, s, v, g);
  const double dt = 1e-4;
  for (int k = 0; k < 1500; ++k) {
    const double k1s = v, k1v = acc(s, v);
    const double k2s = v + dt / 2 * k1v, k2v = acc(s + dt / 2 * k1s, v + dt / 2 * k1v);
    const double k3s = v + dt / 2 * k2v, k3v = acc(s + dt / 2 * k2s, v + dt / 2 * k2v);
    const double k4s = v + dt * k3v, k4v = acc(s + dt * k3s, v + dt * k3v);
    s += dt / 6 * (k1s + 2 * k2s + 2 * k3s + k4s);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  EXPECT_GT(s, 0.0) << "it should have passed over the toe";
  EXPECT_NEAR(OrbitalEnergy(p, s, v, g), e0, 1e-5 * std::abs(e0));
}

TEST(IcpPingPong, ReachesTheNextWaypointAtTf) {
  const Eigen::Vector2d r_j(0.10, 0.10), r_j1(0.25, -0.10);
  // A nominal pseudo-CMP on the line through both waypoints, behind r_j.
  const Eigen::Vector2d pcmp = r_j - 0.3 * (r_j1 - r_j);
  const IcpPingPong icp = IcpPingPong::Make(r_j, r_j1, pcmp, 3.2);
  EXPECT_LT((icp.Position(0) - r_j).norm(), 1e-12);
  EXPECT_LT((icp.Position(icp.t_f) - r_j1).norm(), 1e-12);
  // (15) with that constant pseudo-CMP lands on r_j1 at the same t_f.
  const Eigen::Vector2d via15 = (r_j - pcmp) * std::exp(icp.omega0 * icp.t_f) + pcmp;
  EXPECT_LT((via15 - r_j1).norm(), 1e-12);
  // Velocity is the derivative of position.
  const double t = 0.4 * icp.t_f, h = 1e-6;
  EXPECT_LT((icp.Velocity(t) - (icp.Position(t + h) - icp.Position(t - h)) / (2 * h)).norm(), 1e-7);
  EXPECT_THROW(IcpPingPong::Make(r_j1, r_j, pcmp, 3.2), std::invalid_argument);
}

// Past t_f: held at r_j1 by default; with diverge_past_end the ICP keeps
// diverging from the pseudo-CMP as xi = pcmp + e^(omega0 t) (r_j - pcmp) says
// (a toe line holds no ICP ahead of it), velocity omega0 (xi - pcmp).
TEST(IcpPingPong, PastItsEndHoldsOrKeepsDivergingFromThePseudoCmp) {
  const Eigen::Vector2d r_j(0.10, 0.05), pcmp(0.04, 0.08);
  const Eigen::Vector2d r_j1 = pcmp + 1.8 * (r_j - pcmp);
  IcpPingPong icp = IcpPingPong::Make(r_j, r_j1, pcmp, 3.3);
  const double t = icp.t_f + 0.12;
  EXPECT_LT((icp.Position(t) - r_j1).norm(), 1e-12);
  EXPECT_EQ(icp.Velocity(t).norm(), 0.0);
  icp.diverge_past_end = true;
  const Eigen::Vector2d xi = pcmp + std::exp(3.3 * t) * (r_j - pcmp);
  EXPECT_LT((icp.Position(t) - xi).norm(), 1e-12);
  EXPECT_LT((icp.Velocity(t) - 3.3 * (xi - pcmp)).norm(), 1e-10);
  EXPECT_LT((icp.Position(icp.t_f) - r_j1).norm(), 1e-12);  // the same up to t_f
}

}  // namespace
}  // namespace toehold::planner

namespace {

// A stair-like z_d = f(x): constant, a 35 cm climb, constant, a second climb.
toehold::planner::HeightTrajectory StairHeight() {
  toehold::planner::HeightTrajectory h;
  h.Add(-1e6, 0.075, 1.05);
  h.Add(0.12, 0.225, 1.40);
  h.Add(0.27, 1e6, 1.75);
  return h;
}

// eq. (31) for h about the pivot (x_toe, z_toe), the integral by Simpson's
// rule on the C2 piecewise f.
double NumericOrbitalEnergy(const toehold::planner::HeightTrajectory& h, double x_toe, double z_toe, double x,
                            double xdot, double g) {
  const double s = x - x_toe;
  const int n = 20000;
  double integral = 0;
  for (int k = 0; k <= n; ++k) {
    const double xi = s * k / n, w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    integral += w * (h.F(x_toe + xi) - z_toe) * xi;
  }
  integral *= s / n / 3;
  const double f = h.F(x) - z_toe, hh = f - h.dF(x) * s;
  return 0.5 * xdot * xdot * hh * hh + g * s * s * f - 3 * g * integral;
}

}  // namespace

TEST(OrbitalEnergy, PiecewiseClosedFormMatchesQuadratureAcrossThePieces) {
  const auto h = StairHeight();
  const double g = 9.81, x_toe = 0.05, z_toe = 0.35;  // heights count above the pivot
  for (double x : {-0.1, 0.02, 0.09, 0.1, 0.2, 0.25, 0.3}) {
    const double xdot = 0.3;
    const double numeric = NumericOrbitalEnergy(h, x_toe, z_toe, x, xdot, g);
    EXPECT_NEAR(h.OrbitalEnergy(x_toe, z_toe, x, xdot, g), numeric, 1e-7 * std::max(1.0, std::abs(numeric))) << x;
  }
}

TEST(OrbitalEnergy, PiecewiseIsConservedAlongThePendulumOverTheClimb) {
  // The variable-height pendulum on f about the pivot, integrated with RK4
  // from behind the pivot over a climb (gentle enough that h(s) = f - s f'
  // stays positive): (31) stays constant across the pieces.
  toehold::planner::HeightTrajectory h;
  h.Add(-1e6, 0.0, 1.0);
  h.Add(0.2, 0.3, 1.1);
  h.Add(0.4, 1e6, 1.15);
  const double g = 9.81, x_toe = 0.05, z_toe = 0.1;
  auto acc = [&](double x, double v) {
    const double s = x - x_toe;
    return s * (g + h.ddF(x) * v * v) / (h.F(x) - z_toe - s * h.dF(x));
  };
  double x = -0.1, v = 1.0;
  const double e0 = h.OrbitalEnergy(x_toe, z_toe, x, v, g);
  const double dt = 1e-5;
  double worst = 0;
  while (x < 0.45) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * dt * k1v, k2v = acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v);
    const double k3x = v + 0.5 * dt * k2v, k3v = acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v);
    const double k4x = v + dt * k3v, k4v = acc(x + dt * k3x, v + dt * k3v);
    x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    ASSERT_GT(v, 0) << "the test's initial speed must carry it over the climb";
    worst = std::max(worst, std::abs(h.OrbitalEnergy(x_toe, z_toe, x, v, g) - e0));
  }
  EXPECT_LT(worst, 1e-5 * std::max(1.0, std::abs(e0)));
}

TEST(HeightTrajectory, PitchLineJoinsAreContinuousAndItsEnergyMatchesQuadrature) {
  // Flat, a blend, the pitch line of slope 2.33 through the toes, a blend, flat.
  toehold::planner::HeightTrajectory h;
  const double k = 0.35 / 0.15;
  h.Add(-1e6, 0.0, 1.05);
  h.AddLine(0.3, 1.6, 0.22, 1.25, k);
  h.Add(1.9, 1e6, 1.25 + k * (1.6 - 0.22) + k * 0.15);
  EXPECT_NEAR(h.F(1.0), 1.25 + k * (1.0 - 0.22), 1e-12);
  EXPECT_NEAR(h.dF(1.0), k, 1e-12);
  EXPECT_EQ(h.ddF(1.0), 0.0);
  for (double x : {0.0, 0.3, 1.6, 1.9}) {
    const double e = 1e-7;
    EXPECT_NEAR(h.F(x - e), h.F(x + e), 1e-5) << x;
    EXPECT_NEAR(h.dF(x - e), h.dF(x + e), 1e-4) << x;
    EXPECT_NEAR(h.ddF(x - e), h.ddF(x + e), 1e-2) << x;
  }
  // On the line, (31) about a toe on it is z_c^2 (xdot^2 - omega0^2 s^2) / 2 (STAIRS-NOTES.md 3).
  const double g = 9.81, z_c = 0.9, x_toe = 0.8, z_toe = h.F(x_toe) - z_c, w2 = g / z_c;
  for (double x : {0.7, 0.78, 0.85, 1.0}) {
    const double s = x - x_toe, xdot = 0.25;
    EXPECT_NEAR(h.OrbitalEnergy(x_toe, z_toe, x, xdot, g), 0.5 * z_c * z_c * (xdot * xdot - w2 * s * s), 1e-9) << x;
  }
  // Across the blend, against Simpson quadrature of (31).
  for (double x : {0.1, 0.25, 0.4}) {
    const double x0 = 0.35, z0 = h.F(x0) - z_c, xdot = 0.3;
    const double numeric = NumericOrbitalEnergy(h, x0, z0, x, xdot, g);
    EXPECT_NEAR(h.OrbitalEnergy(x0, z0, x, xdot, g), numeric, 1e-7 * std::max(1.0, std::abs(numeric))) << x;
  }
}
