// Instantaneous capture point dynamics (paper section III-B).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace toehold::controller {

// eq. (14): rdot_ic = omega0 (r_ic - P r_PCMP).
inline Eigen::Vector2d IcpVelocity(const Eigen::Vector2d& r_ic, const Eigen::Vector2d& r_pcmp, double omega0) {
  return omega0 * (r_ic - r_pcmp);
}

// eq. (15): the ICP after time t with constant omega0 and pseudo-CMP.
inline Eigen::Vector2d IcpAfter(const Eigen::Vector2d& r_ic0, const Eigen::Vector2d& r_pcmp, double omega0, double t) {
  return (r_ic0 - r_pcmp) * std::exp(omega0 * t) + r_pcmp;
}

}  // namespace toehold::controller
