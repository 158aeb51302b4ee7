#include "toehold/planner/trajectories.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace toehold::planner {

Quintic Quintic::Fit(double x0, double x1, double f0, double df0, double ddf0, double f1, double df1, double ddf1) {
  if (!(x1 > x0)) throw std::invalid_argument("Quintic::Fit: expected x1 > x0");
  Quintic q;
  q.x0 = x0;
  q.x1 = x1;
  const double L = x1 - x0;
  // In u = x - x0: a0..a2 from the start conditions, a3..a5 from the end.
  q.a[0] = f0;
  q.a[1] = df0;
  q.a[2] = ddf0 / 2;
  Eigen::Matrix3d A;
  A << L * L * L, L * L * L * L, L * L * L * L * L, 3 * L * L, 4 * L * L * L, 5 * L * L * L * L, 6 * L, 12 * L * L,
      20 * L * L * L;
  const Eigen::Vector3d b(f1 - (q.a[0] + q.a[1] * L + q.a[2] * L * L), df1 - (q.a[1] + 2 * q.a[2] * L),
                          ddf1 - 2 * q.a[2]);
  const Eigen::Vector3d c = A.partialPivLu().solve(b);
  q.a[3] = c(0);
  q.a[4] = c(1);
  q.a[5] = c(2);
  return q;
}

double Quintic::F(double x) const {
  const double u = x - x0;
  double v = 0;
  for (int i = 5; i >= 0; --i) v = v * u + a[static_cast<size_t>(i)];
  return v;
}

double Quintic::dF(double x) const {
  const double u = x - x0;
  double v = 0;
  for (int i = 5; i >= 1; --i) v = v * u + i * a[static_cast<size_t>(i)];
  return v;
}

double Quintic::ddF(double x) const {
  const double u = x - x0;
  double v = 0;
  for (int i = 5; i >= 2; --i) v = v * u + i * (i - 1) * a[static_cast<size_t>(i)];
  return v;
}

void HeightTrajectory::AddLine(double start, double end, double x_ref, double z_ref, double slope) {
  if (!(end >= start)) throw std::invalid_argument("HeightTrajectory::Add: expected end >= start");
  if (!std::isfinite(x_ref) || !std::isfinite(z_ref) || !std::isfinite(slope)) {
    throw std::invalid_argument("HeightTrajectory::AddLine: expected a finite line");
  }
  const Part part{start, end, x_ref, z_ref, slope};
  if (!parts_.empty()) {
    const Part& prev = parts_.back();
    if (!(start > prev.end)) throw std::invalid_argument("HeightTrajectory::Add: parts must be increasing and apart");
    // The paper: initial and final heights match the straight parts, so do
    // the slopes (zero on its constant parts), second derivatives are zero.
    joins_.push_back(Quintic::Fit(prev.end, start, prev.At(prev.end), prev.slope, 0, part.At(start), slope, 0));
  }
  parts_.push_back(part);
}

const Quintic* HeightTrajectory::QuinticAt(double x, const Part** line) const {
  if (parts_.empty()) throw std::logic_error("HeightTrajectory: empty");
  *line = &parts_.front();
  if (x < parts_.front().end) return nullptr;
  for (size_t j = 0; j + 1 < parts_.size(); ++j) {
    if (x < parts_[j + 1].start) return &joins_[j];
    if (x < parts_[j + 1].end) {
      *line = &parts_[j + 1];
      return nullptr;
    }
  }
  *line = &parts_.back();
  return nullptr;
}

double HeightTrajectory::F(double x) const {
  const Part* line = nullptr;
  const Quintic* q = QuinticAt(x, &line);
  return q ? q->F(x) : line->At(x);
}

double HeightTrajectory::dF(double x) const {
  const Part* line = nullptr;
  const Quintic* q = QuinticAt(x, &line);
  return q ? q->dF(x) : line->slope;
}

double HeightTrajectory::ddF(double x) const {
  const Part* line = nullptr;
  const Quintic* q = QuinticAt(x, &line);
  return q ? q->ddF(x) : 0.0;
}

std::array<double, 6> ShiftPolynomial(const std::array<double, 6>& p, double shift) {
  // q(y) = p(y + shift): binomial expansion.
  std::array<double, 6> q{};
  for (int i = 0; i < 6; ++i) {
    double binom = 1, power = 1;  // C(i, k) shift^(i-k), k from i down
    for (int k = i; k >= 0; --k) {
      q[static_cast<size_t>(k)] += p[static_cast<size_t>(i)] * binom * power;
      // next k-1: C(i, k-1) = C(i, k) * k / (i - k + 1)
      binom = binom * k / (i - k + 1);
      power *= shift;
    }
  }
  return q;
}

double MomentIntegral(const std::array<double, 6>& p, double s) {
  double integral = 0, s_i2 = s * s;  // s^(i+2)
  for (int i = 0; i < 6; ++i) {
    integral += p[static_cast<size_t>(i)] * s_i2 / (i + 2);  // int_0^s a xi^i xi dxi = a s^(i+2) / (i+2)
    s_i2 *= s;
  }
  return integral;
}

double HeightTrajectory::OrbitalEnergy(double x_toe, double z_toe, double x, double xdot, double g) const {
  if (parts_.empty()) throw std::logic_error("HeightTrajectory: empty");
  // Pieces in x: lines [.., end_0), quintic [end_0, start_1), line
  // [start_1, end_1), ... ; each contributes int f(x') (x' - x_toe) dx' over
  // its overlap with [x_toe, x] (signed when x < x_toe).
  const double lo = std::min(x_toe, x), hi = std::max(x_toe, x);
  double integral = 0;
  auto piece = [&](double a, double b, const std::array<double, 6>& p_in_s) {
    a = std::max(a, lo);
    b = std::min(b, hi);
    if (b > a) integral += MomentIntegral(p_in_s, b - x_toe) - MomentIntegral(p_in_s, a - x_toe);
  };
  const double inf = std::numeric_limits<double>::infinity();
  for (size_t j = 0; j < parts_.size(); ++j) {
    const Part& l = parts_[j];  // in s: f - z_toe = (f(x_toe) - z_toe) + slope s
    const std::array<double, 6> c{l.At(x_toe) - z_toe, l.slope, 0, 0, 0, 0};
    piece(j == 0 ? -inf : parts_[j].start, j + 1 == parts_.size() ? inf : parts_[j].end, c);
    if (j + 1 < parts_.size()) {
      std::array<double, 6> q = ShiftPolynomial(joins_[j].a, x_toe - joins_[j].x0);
      q[0] -= z_toe;
      piece(joins_[j].x0, joins_[j].x1, q);
    }
  }
  if (x < x_toe) integral = -integral;
  const double s = x - x_toe, f = F(x) - z_toe, h = f - dF(x) * s;
  return 0.5 * xdot * xdot * h * h + g * s * s * f - 3 * g * integral;  // eq. (31)
}

double OrbitalEnergy(const std::array<double, 6>& p, double s, double sdot, double g) {
  double f = 0, df = 0, integral = 0, s_i = 1;  // s_i = s^i
  for (int i = 0; i < 6; ++i) {
    const double a = p[static_cast<size_t>(i)];
    f += a * s_i;
    if (i + 1 < 6) df += (i + 1) * p[static_cast<size_t>(i + 1)] * s_i;
    integral += a * s_i * s * s / (i + 2);  // int_0^s a xi^i xi dxi = a s^(i+2) / (i+2)
    s_i *= s;
  }
  const double h = f - df * s;
  return 0.5 * sdot * sdot * h * h + g * s * s * f - 3 * g * integral;  // eq. (31)
}

IcpPingPong IcpPingPong::Make(const Eigen::Vector2d& r_j, const Eigen::Vector2d& r_j1, const Eigen::Vector2d& pcmp,
                              double omega0) {
  IcpPingPong p;
  p.r_j = r_j;
  p.r_j1 = r_j1;
  p.omega0 = omega0;
  const double d0 = (r_j - pcmp).norm(), d1 = (r_j1 - pcmp).norm();
  if (!(d0 > 0) || !(d1 > d0))
    throw std::invalid_argument("IcpPingPong: the next waypoint must be farther from the pseudo-CMP");
  p.t_f = std::log(d1 / d0) / omega0;
  return p;
}

Eigen::Vector2d IcpPingPong::Position(double t) const {
  t = std::max(t, 0.0);
  if (!diverge_past_end) t = std::min(t, t_f);
  return (std::exp(omega0 * t) - 1) / (std::exp(omega0 * t_f) - 1) * (r_j1 - r_j) + r_j;  // eq. (32)
}

Eigen::Vector2d IcpPingPong::Velocity(double t) const {
  if (t < 0 || (t > t_f && !diverge_past_end)) return Eigen::Vector2d::Zero();
  return omega0 * std::exp(omega0 * t) / (std::exp(omega0 * t_f) - 1) * (r_j1 - r_j);
}

}  // namespace toehold::planner
