#include "toehold/controller/controller.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace toehold::controller {

using model::Model;

namespace {

Vec2 P2(const Vector3d& v) { return v.head<2>(); }

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Classical acceleration (alpha; pddot at point p, world axes) of a body
// moving with (omega; pdot at p) -> the world-spatial acceleration Tdot^{w,w}
// (its linear part is d/dt of the velocity of the body point at the origin):
// a_O = pddot - alpha x p - omega x pdot.
Vector6d ClassicalToSpatial(const Vector6d& classical, const Vector3d& p, const Vector6d& V_at_p) {
  Vector6d a;
  a.head<3>() = classical.head<3>();
  a.tail<3>() = classical.tail<3>() - classical.head<3>().cross(p) - V_at_p.head<3>().cross(V_at_p.tail<3>());
  return a;
}

}  // namespace

Vector6d PoseFeedback(const Transform& X, const Vector6d& V, const FootReference& r, const Gains& g) {
  Vector6d a;
  // Orientation error on SO(3) (geodesic) and position error in world.
  a.head<3>() = g.kp_foot_rot * model::LogSO3(r.X_d.R * X.R.transpose()) +
                g.kd_foot_rot * (r.V_d.head<3>() - V.head<3>()) + r.A_ff.head<3>();
  a.tail<3>() = g.kp_foot * (r.X_d.p - X.p) + g.kd_foot * (r.V_d.tail<3>() - V.tail<3>()) + r.A_ff.tail<3>();
  return a;
}

MomentumController::MomentumController(const Model& model, Gains gains)
    : model_(model),
      gains_(gains),
      d_(model),
      tau_(Eigen::VectorXd::Zero(model.nj())),
      vdot_(Eigen::VectorXd::Zero(model.nv())),
      v_u_(Eigen::VectorXd::Zero(static_cast<int>(model.humanoid().upper_body_joints.size()))),
      q_pred_(Eigen::VectorXd::Zero(model.nq())),
      v_pred_(Eigen::VectorXd::Zero(model.nv())),
      v_mid_(Eigen::VectorXd::Zero(model.nv())) {
  for (int f = 0; f < 2; ++f) {
    if (model.humanoid().leg_joints[f].size() != 6) throw model::ModelError("controller: each leg needs 6 joints");
  }
}

bool MomentumController::Fail(const char* reason) {
  diag_.mode = Mode::kSafeDamping;
  diag_.reason = reason;
  tau_.setZero();
  have_vdot_ = false;  // the robot is damped: no commanded acceleration to predict with
  return false;
}

void MomentumController::DampedInverse(const Matrix6d& J, Matrix6d& J_pinv, double& sigma_min, Vector6d& v_min) {
  // Damped least squares: J+ = (J^T J + lambda^2 1)^-1 J^T, with lambda
  // growing from 0 as the smallest singular value falls below epsilon. The
  // singular values come from the eigen-decomposition of J^T J (cheaper than
  // an SVD at 6 x 6; sigma_i^2 = its eigenvalues, V = its eigenvectors).
  Matrix6d JtJ;
  JtJ.noalias() = J.transpose() * J;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(JtJ);
  const Vector6d s2 = eig.eigenvalues().cwiseMax(0.0);  // ascending
  sigma_min = std::sqrt(s2(0));
  v_min = eig.eigenvectors().col(0);
  const double eps = gains_.dls_epsilon;
  const double lambda2 =
      sigma_min >= eps ? 0.0
                       : gains_.dls_lambda_max * gains_.dls_lambda_max * (1.0 - (sigma_min / eps) * (sigma_min / eps));
  Vector6d inv;
  for (int i = 0; i < 6; ++i) inv(i) = 1.0 / (s2(i) + lambda2);
  Matrix6d VinvVt;
  VinvVt.noalias() = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  J_pinv.noalias() = VinvVt * J.transpose();
}

Vector6d MomentumController::FootAcceleration(int foot, const FootReference& r) {
  const auto& hl = model_.humanoid();
  const int sole = hl.sole_frame[foot];
  if (r.constraint == FootConstraint::kFlat) return Vector6d::Zero();  // no relative motion allowed
  const Transform X = model::FramePose(model_, d_, sole);
  const Vector6d V = model::FrameVelocity(model_, d_, sole, model::ReferenceFrame::kWorldAligned);
  const Vector6d tentative = PoseFeedback(X, V, r, gains_);
  if (r.constraint == FootConstraint::kFree) return ClassicalToSpatial(tentative, X.p, V);
  // Toes only: the foot may only rotate about its front edge (the toe line),
  // fixed in the world; project the tentative angular acceleration onto it.
  const Vector3d toe_l = contacts_[foot][0], toe_r = contacts_[foot][1];
  const Vector3d axis = (toe_l - toe_r).normalized();
  const Vector3d o = 0.5 * (toe_l + toe_r);
  const double theta_dd = axis.dot(tentative.head<3>());
  Vector6d a;
  a << axis * theta_dd, o.cross(axis) * theta_dd;  // S theta_dd with S = (a; o x a) constant in world
  // The line holds only while both toes touch: a foot that rolled onto one
  // toe turns back about that (the lower) toe, with the orientation PD's
  // roll part; on both toes the roll error is zero and this adds nothing.
  const Vector3d roll_axis = axis.cross(Vector3d::UnitZ()).normalized();
  const Vector3d pivot = toe_l.z() < toe_r.z() ? toe_l : toe_r;
  const double roll_dd = gains_.kp_foot_rot * roll_axis.dot(model::LogSO3(r.X_d.R * X.R.transpose())) -
                         gains_.kd_foot_rot * roll_axis.dot(V.head<3>());
  a.head<3>() += roll_axis * roll_dd;
  a.tail<3>() += pivot.cross(roll_axis) * roll_dd;
  return a;
}

// One tick in the paper's stages (section IV): the support the planner's
// constraints give, the total ground-reaction wrench and its distribution
// over the feet (IV-A, IV-B), joint accelerations compatible with it (IV-C),
// and the torques by inverse dynamics (IV-D).
bool MomentumController::Compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Reference& ref) {
  diag_ = Diagnostics{};
  if (q.size() != model_.nq() || v.size() != model_.nv()) return Fail("state of the wrong size");
  if (!q.allFinite() || !v.allFinite()) return Fail("non-finite estimated state");
  const double delay = gains_.actuation_delay;
  if (!(delay > 0) || !have_vdot_) return ComputeAt(q, v, ref);
  // The torques act `delay` after the state was read: control the state
  // then, carried forward under the accelerations the last tick commanded
  // (those act meanwhile). Base twist and joints: q (+) (v + a dt/2) dt.
  v_mid_ = v + (0.5 * delay) * vdot_;
  v_pred_ = v + delay * vdot_;
  model::Integrate(model_, q, v_mid_, delay, q_pred_);
  // The reference at the same instant, along its own rates.
  ref_pred_ = ref;
  ref_pred_.icp_d += delay * ref.icp_velocity_d;
  ref_pred_.q_u_d += delay * ref.v_u_d;
  for (FootReference& f : ref_pred_.feet) {
    const Vector3d w = f.V_d.head<3>();
    f.X_d.p += delay * f.V_d.tail<3>() + (0.5 * delay * delay) * f.A_ff.tail<3>();
    if (w.norm() > 0) f.X_d.R = Eigen::AngleAxisd(w.norm() * delay, w.normalized()).toRotationMatrix() * f.X_d.R;
    f.V_d += delay * f.A_ff;
  }
  return ComputeAt(q_pred_, v_pred_, ref_pred_);
}

bool MomentumController::ComputeAt(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Reference& ref) {
  // Kinematics once per tick, then A and Adot v (eq. 25).
  model::CalcForwardKinematics(model_, d_, q, v);
  model::CalcCentroidalMomentumMatrixFromKinematics(model_, d_, v);
  if (!FindSupport(ref)) return Fail("no foot in support: the wrench is infeasible");
  if (!GroundReactionWrench(q, v, ref)) return false;
  CompatibleAccelerations(q, v, ref);
  return InverseDynamics(v);
}

bool MomentumController::FindSupport(const Reference& ref) {
  const auto& hl = model_.humanoid();
  const Gains& G = gains_;
  Polygon all;
  support_ = Support{};
  for (int f = 0; f < 2; ++f) {
    // Each contact point is the bottom of a sphere of contact_radius whose
    // bottom is the URDF point when the sole is flat: on a pitched foot (toes
    // only) the ground touches it r sin(pitch) ahead of the URDF point.
    const Vector3d centre_up = G.contact_radius * model::FramePose(model_, d_, hl.sole_frame[f]).R.col(2);
    for (int c = 0; c < 4; ++c) {
      contacts_[f][c] =
          model::FramePose(model_, d_, hl.contact_frame[f][c]).p + centre_up - Vector3d(0, 0, G.contact_radius);
    }
    diag_.support[f] = ref.feet[f].constraint != FootConstraint::kFree;
    if (!diag_.support[f]) continue;
    const bool toe_line = ref.feet[f].constraint == FootConstraint::kToeLine;
    const int n = toe_line ? 2 : 4;  // toes are contacts 0, 1
    Polygon pts, raw;
    for (int c = 0; c < n; ++c) {
      raw.Add(P2(contacts_[f][c]));
      // A toe line's ends move in by a margin: a CoP at one toe leaves the
      // other unloaded, and the foot rolls onto the loaded one.
      Vec2 p = P2(contacts_[f][c]);
      if (toe_line) p += G.toe_line_margin * (P2(contacts_[f][1 - c]) - p).normalized();
      if (!toe_line && G.flat_corner_margin > 0 && ref.feet[1 - f].constraint == FootConstraint::kFree) {
        // In across the foot (contacts 0, 1 the toes, 2, 3 the heels; 0, 2 on the left).
        p += G.flat_corner_margin * (P2(contacts_[f][c ^ 1]) - p).normalized();
      }
      pts.Add(p);
      all.Add(p);
      support_.foot_z[f] += contacts_[f][c].z() / n;
    }
    support_.foot[f] = ConvexHull(pts);
    if (G.friction_coefficient > 0) support_.contact[f] = ConvexHull(raw);  // the friction levers' polygon
  }
  if (!diag_.support[0] && !diag_.support[1]) return false;
  support_.hull = ConvexHull(all);
  return true;
}

MomentumController::PseudoCmp MomentumController::DesiredPseudoCmp(const Reference& ref, const Vector3d& r,
                                                                   const Vector3d& rd, double omega0, double height,
                                                                   const Vec2& kdot_tilt) const {
  const Gains& G = gains_;
  const double m = model_.total_mass();
  Vector3d r_ic = r + rd / omega0;  // eq. (13)
  r_ic.z() = 0;
  // ICP feedback, then (14) inverted: P r_PCMP = r_ic - rdot_ic,des / omega0.
  const Vec2 ric_dot_des = P2(ref.icp_velocity_d) + G.k_ic * (P2(ref.icp_d) - P2(r_ic));
  const Vec2 r_pcmp_des = P2(r_ic) - ric_dot_des / omega0;
  Vec2 delta_tilt(kdot_tilt.y() / (m * omega0 * omega0 * height), -kdot_tilt.x() / (m * omega0 * omega0 * height));
  if (delta_tilt.norm() > G.max_cmp_offset) delta_tilt *= G.max_cmp_offset / delta_tilt.norm();
  // Pseudo-CoP inside the support polygon; the rest is the CMP offset (19).
  PseudoCmp out;
  out.pcop = Project(support_.hull, r_pcmp_des - delta_tilt);
  out.delta = r_pcmp_des - out.pcop;
  if (out.delta.norm() > G.max_cmp_offset) out.delta *= G.max_cmp_offset / out.delta.norm();
  return out;
}

MomentumController::CopSplit MomentumController::DistributeOverFeet(const Vec2& r_pcop_2d) const {
  // Fig. 3, eq. (12), (18).
  Vec2 cop[2];
  CopSplit out;
  if (diag_.support[0] && diag_.support[1]) {
    const CopDistribution dist = DistributeCop(support_.foot[0], support_.foot[1], r_pcop_2d, gains_.cop_on_edge);
    cop[0] = dist.cop0;
    cop[1] = dist.cop1;
    out.w = dist.w;
  } else {
    const int s = diag_.support[0] ? 0 : 1;
    cop[s] = r_pcop_2d;
    cop[1 - s] = P2(contacts_[1 - s][0]);
    out.w = s == 0 ? 1.0 : 0.0;
  }
  for (int f = 0; f < 2; ++f) out.r_cop[f] << cop[f], support_.foot_z[f];
  out.r_pcop = out.w * out.r_cop[0] + (1 - out.w) * out.r_cop[1];  // eq. (18)
  return out;
}

bool MomentumController::GroundReactionWrench(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                              const Reference& ref) {
  const Gains& G = gains_;
  const double m = model_.total_mass();
  const double g = -model_.gravity().z();
  const Vector3d r = d_.com, rd = d_.com_velocity;
  const double* foot_z = support_.foot_z;
  // Height: z_d = f(x), zdot_d = f' xdot, and the variable-height pendulum's
  // zddot_d = f' xddot + f'' xdot^2 with xddot = omega0^2 (x - x_PCMP) (the
  // horizontal row of (17)); its vertical row m (zddot_d + g + PD) =
  // m omega0^2 (z - z_PCoP) then gives omega0^2 = (g + f'' xdot^2 + PD) / D,
  // D = (z - z_PCoP) - f' (x - x_PCMP) (STAIRS-NOTES.md section 2; D > 0 is
  // the unilateral-contact condition). On a straight f with the CoP on it
  // omega0 stays sqrt(g / height above the line).
  const double zd_dot = ref.dz_dx * rd.x();
  const double zdd_free = g + ref.d2z_dx2 * rd.x() * rd.x() + G.k_z * (ref.z_d - r.z()) + G.b_z * (zd_dot - rd.z());
  // Pelvis roll/pitch (low gain): the horizontal angular-momentum rate it
  // asks for is produced by a CMP offset, i.e. by moving the CoP (eq. 16).
  const Transform X_WP = model::BasePose(q);
  const double yaw = model::Yaw(X_WP.R);
  const Eigen::Matrix3d R_d = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  const Vector3d tilt = model::LogSO3(R_d * X_WP.R.transpose());
  const Vector3d k_c = d_.h_c.head<3>();
  // The composite inertia about the CoM (Gains::k_tilt, k_yaw).
  const Eigen::Matrix3d I_c = d_.Ic_W[0].RotationalInertiaAboutCom();
  const Vec2 kdot_tilt = I_c.topLeftCorner<2, 2>() * (G.k_tilt * tilt.head<2>()) - G.b_tilt * k_c.head<2>();
  if (!have_prev_) {
    z_pcop_prev_ = diag_.support[0] && diag_.support[1] ? 0.5 * (foot_z[0] + foot_z[1])
                                                        : (diag_.support[0] ? foot_z[0] : foot_z[1]);
    omega_prev_ = std::sqrt(g / std::max(r.z() - z_pcop_prev_, G.min_com_height));
  }
  // The ICP, the desired pseudo-CMP and z_PCoP depend on omega0 and omega0 on
  // them: two passes, the first with last tick's omega0.
  double omega0 = omega_prev_, height = r.z() - z_pcop_prev_, f_z = 0, w = 0.5;
  Vec2 delta;
  Vector3d r_cop[2], r_pcop;
  for (int pass = 0; pass < 2; ++pass) {
    if (height < G.min_com_height) return Fail("CoM too low above the support");
    // (A) The desired CMP from the ICP (13), (14), (19).
    const PseudoCmp cmp = DesiredPseudoCmp(ref, r, rd, omega0, height, kdot_tilt);
    delta = cmp.delta;
    // (B) Its distribution over the feet.
    const CopSplit split = DistributeOverFeet(cmp.pcop);
    w = split.w;
    r_cop[0] = split.r_cop[0];
    r_cop[1] = split.r_cop[1];
    r_pcop = split.r_pcop;
    height = r.z() - r_pcop.z();
    if (height < G.min_com_height) return Fail("CoM too low above the support");
    const double D = std::max(height - ref.dz_dx * (r.x() - (r_pcop.x() + delta.x())), G.min_pendulum_length);
    f_z = std::clamp(m * height * std::max(zdd_free, 0.0) / D, G.f_z_min_fraction * m * g, G.f_z_max_fraction * m * g);
    omega0 = std::sqrt(f_z / (m * height));  // with this tick's z_PCoP: the wrench below sums exactly
  }
  omega_prev_ = omega0;
  const double k_total = f_z / height;
  const double k_i[2] = {w * k_total, (1 - w) * k_total};  // eq. (12)
  const Vector3d delta3(delta.x(), delta.y(), 0);
  // Normal torque: PD on pelvis yaw.
  const double tau_n = I_c(2, 2) * (G.k_yaw * WrapAngle(ref.pelvis_yaw_d - yaw) - G.b_yaw * v(2));
  // Split by w (CONTROL-NOTES: (11), (12), (18)), each share within the
  // friction torque about that foot's CoP; the total is what the feet pass.
  double tau_n_sum = 0;
  const bool friction_limited = G.friction_coefficient > 0;
  for (int f = 0; f < 2; ++f) {
    Vector6d& W = diag_.foot_wrench[f];
    W.setZero();
    if (!diag_.support[f]) continue;
    diag_.foot_cop[f] = r_cop[f];
    const Vector3d force = k_i[f] * (r - r_cop[f] - delta3);  // eq. (7)
    const double share = (f == 0 ? w : 1 - w) * tau_n;
    double tau_n_i = share;
    if (friction_limited) {
      const double tau_max =
          G.friction_coefficient * std::max(force.z(), 0.0) * DepthInside(support_.contact[f], P2(r_cop[f]));
      tau_n_i = std::clamp(share, -tau_max, tau_max);
    }
    tau_n_sum += tau_n_i;
    W << 0, 0, tau_n_i, force;
  }
  const double mw2 = m * omega0 * omega0;
  diag_.W_gr << mw2 * (r - r_pcop).cross(delta3) + Vector3d(0, 0, friction_limited ? tau_n_sum : tau_n),
      mw2 * (r - r_pcop - delta3);  // eq. (17)
  diag_.pseudo_cop = r_pcop;
  diag_.cmp_offset = delta3;
  diag_.pseudo_cmp = r_pcop + delta3;  // eq. (19)
  diag_.w = w;
  diag_.omega0 = omega0;
  diag_.icp = r + rd / omega0;
  diag_.icp.z() = 0;
  z_pcop_prev_ = r_pcop.z();
  have_prev_ = true;
  return true;
}

void MomentumController::CompatibleAccelerations(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                                 const Reference& ref) {
  const auto& hl = model_.humanoid();
  const Gains& G = gains_;
  const double m = model_.total_mass();
  const double g = -model_.gravity().z();
  // (3) Compatible accelerations: A vdot = b = hdot_d - Adot v (25).
  Vector6d hdot_d = diag_.W_gr;
  hdot_d(5) -= m * g;  // + W_g (5)
  const Vector6d b = hdot_d - d_.Agdot_v;
  // Joint j's limit bounds at (qj, vj), from its URDF range.
  const auto LimitBounds = [&](int j, double qj, double vj, double& lo, double& hi) {
    const model::JointInfo& info = model_.joints()[static_cast<size_t>(j)];
    JointLimitAccelerationBounds(G, info.lower, info.upper, qj, vj, lo, hi);
  };
  // Upper body PD (27), each joint's acceleration within its limit bounds (Gains::limit_upper_body).
  const auto& upper = hl.upper_body_joints;
  for (size_t k = 0; k < upper.size(); ++k) {
    const int j = upper[k];
    const double qd_d = ref.v_u_d.size() ? ref.v_u_d(static_cast<int>(k)) : 0.0;
    const double q_d = ref.q_u_d.size() ? ref.q_u_d(static_cast<int>(k)) : 0.0;
    const double qj = q(Model::PositionIndex(j)), vj = v(Model::VelocityIndex(j));
    double lo = -INFINITY, hi = INFINITY;
    if (G.limit_upper_body) LimitBounds(j, qj, vj, lo, hi);
    v_u_(static_cast<int>(k)) = std::clamp(G.k_u * (q_d - qj) + G.b_u * (qd_d - vj), lo, hi);
  }
  // Legs (29): vdot_l,i = J_i+ c_i - J_i+ vdot_p, c_i = Tdot_i - Jdot_i v_l,i.
  // P[f] is the map from vdot_p (J_i+ until a swing joint is clamped at its limit bound).
  // J[f] holds spatial motions at the world origin, whose linear parts grow
  // with the robot's distance from it. With Gains::dls_at_sole the inverse
  // is that of the leg's Jacobian at its sole, T[f] J[f] with T[f] the
  // motion transform from the origin to the sole (the same motions, measured
  // there): P[f] = (T J)+ T, its singular values and damping the leg's own
  // wherever the robot stands.
  Matrix6d J[2], P[2], T[2];
  Vector6d c_task[2], c_leg[2];
  for (int f = 0; f < 2; ++f) {
    model::CalcLegJacobian(model_, d_, f, J[f]);
    double sigma_min;
    Vector6d v_min;
    if (G.dls_at_sole) {
      T[f] = model::Transform{Eigen::Matrix3d::Identity(), -model::FramePose(model_, d_, hl.sole_frame[f]).p}
                 .MotionMatrix();
      Matrix6d P_sole;
      DampedInverse(T[f] * J[f], P_sole, sigma_min, v_min);
      P[f].noalias() = P_sole * T[f];
    } else {
      DampedInverse(J[f], P[f], sigma_min, v_min);
    }
    c_task[f] = FootAcceleration(f, ref.feet[f]) - model::CalcLegJacobianDotTimesV(model_, d_, f, v);
    c_leg[f].noalias() = P[f] * c_task[f];
    // Singularity escape for a swing leg with a stretched knee: accelerate
    // along the right-singular vector of the smallest singular value, signed to bend the knee.
    const double knee = q(Model::PositionIndex(hl.leg_joints[f][model::HumanoidLayout::kKneeInLeg]));
    if (ref.feet[f].constraint == FootConstraint::kFree && sigma_min < G.dls_epsilon && knee < G.escape_knee_angle) {
      c_leg[f] += G.escape_gain * (1.0 - sigma_min / G.dls_epsilon) * (v_min(3) >= 0 ? 1.0 : -1.0) * v_min;
    }
  }
  // Pelvis (30): vdot_p = (A_p - A_l J)^-1 (b - A_u vdot_u - A_l c); then
  // a swing leg's joint past its limit bound is fixed there and (30) solved
  // again, one joint more each pass.
  for (int f = 0; f < 2; ++f) clamped_[f].fill(false);
  Vector6d a_fixed[2] = {Vector6d::Zero(), Vector6d::Zero()};
  Vector6d vdot_p;
  for (int pass = 0;; ++pass) {
    Matrix6d M6 = d_.Ag.leftCols<6>();
    Vector6d rhs = b;
    for (int f = 0; f < 2; ++f) {
      for (int k = 0; k < 6; ++k) {
        const int col = Model::VelocityIndex(hl.leg_joints[f][k]);
        M6.noalias() -= d_.Ag.col(col) * P[f].row(k);
        rhs.noalias() -= d_.Ag.col(col) * c_leg[f](k);
      }
    }
    for (size_t k = 0; k < upper.size(); ++k)
      rhs.noalias() -= d_.Ag.col(Model::VelocityIndex(upper[k])) * v_u_(static_cast<int>(k));
    const Eigen::PartialPivLU<Matrix6d> lu(M6);
    vdot_p = lu.solve(rhs);
    if (pass == kMaxClampPasses || !(G.limit_deceleration > 0)) break;
    // The swing-leg joint farthest past its bound (hips and knees; the ankles with Gains::limit_swing_ankles).
    int worst_f = -1, worst_k = -1;
    double worst = 0, worst_bound = 0;
    for (int f = 0; f < 2; ++f) {
      if (ref.feet[f].constraint != FootConstraint::kFree) continue;
      const Vector6d vdot_l = c_leg[f] - P[f] * vdot_p;
      for (int k = 0; k < 6; ++k) {
        if (clamped_[f][static_cast<size_t>(k)]) continue;
        if (!G.limit_swing_ankles && k > model::HumanoidLayout::kKneeInLeg) continue;
        const int j = hl.leg_joints[f][k];
        double lo, hi;
        LimitBounds(j, q(Model::PositionIndex(j)), v(Model::VelocityIndex(j)), lo, hi);
        const double over = std::max(vdot_l(k) - hi, lo - vdot_l(k));
        if (over > worst) {
          worst = over;
          worst_f = f;
          worst_k = k;
          worst_bound = vdot_l(k) > hi ? hi : lo;
        }
      }
    }
    if (worst_f < 0) break;
    const int f = worst_f;
    clamped_[f][static_cast<size_t>(worst_k)] = true;
    a_fixed[f](worst_k) = worst_bound;
    // The free joints solve J_F vdot_F = c - J_S a_S - vdot_p in least squares
    // (that leg's singularity escape, a joint-space term, is dropped).
    Matrix6d Jz = J[f];
    for (int k = 0; k < 6; ++k) {
      if (clamped_[f][static_cast<size_t>(k)]) Jz.col(k).setZero();
    }
    const Matrix6d Jz_ls = G.dls_at_sole ? Matrix6d(T[f] * Jz) : Jz;  // where the inverse above was taken
    Matrix6d A;
    A.noalias() = Jz_ls.transpose() * Jz_ls;
    A.diagonal().array() += kClampedRegularization;
    P[f].noalias() = A.ldlt().solve(Jz_ls.transpose());
    if (G.dls_at_sole) P[f] = P[f] * T[f];
    c_leg[f].noalias() = P[f] * (c_task[f] - (J[f] - Jz) * a_fixed[f]);
    c_leg[f] += a_fixed[f];
  }
  vdot_.head<6>() = vdot_p;
  for (size_t k = 0; k < upper.size(); ++k) vdot_(Model::VelocityIndex(upper[k])) = v_u_(static_cast<int>(k));
  for (int f = 0; f < 2; ++f) {
    const Vector6d vdot_l = c_leg[f] - P[f] * vdot_p;
    for (int k = 0; k < 6; ++k) vdot_(Model::VelocityIndex(hl.leg_joints[f][k])) = vdot_l(k);
  }
}

constexpr double kMinLimitTimeConstant = 1e-4;  // s: a limit_time_constant of 0 bounds as this (no 0 / 0)

void JointLimitAccelerationBounds(const Gains& G, double lower, double upper, double q, double v, double& lo,
                                  double& hi) {
  lo = -INFINITY;
  hi = INFINITY;
  if (!(G.limit_deceleration > 0) || !(upper > lower)) return;
  // The speed from which decelerating at limit_deceleration stops at the
  // margin, toward each limit (within the margin: none, the joint holds).
  const auto braking_speed = [&](double d) {
    return std::sqrt(G.limit_touch_speed * G.limit_touch_speed + 2.0 * G.limit_deceleration * std::max(d, 0.0));
  };
  const double tau = std::max(G.limit_time_constant, kMinLimitTimeConstant);
  hi = (braking_speed(upper - G.limit_margin - q) - v) / tau;
  lo = (-braking_speed(q - lower - G.limit_margin) - v) / tau;
  if (lo > hi) lo = hi = 0.5 * (lo + hi);  // a range narrower than both margins
}

bool MomentumController::InverseDynamics(const Eigen::VectorXd& v) {
  const auto& hl = model_.humanoid();
  const Vector3d r = d_.com;
  // (4) Inverse dynamics with the distributed foot wrenches (section IV-D).
  int n_ext = 0;
  for (int f = 0; f < 2; ++f) {
    if (!diag_.support[f]) continue;
    f_ext_[static_cast<size_t>(n_ext++)] = {hl.foot_body[f],
                                            model::WrenchAtPointToWorld(diag_.foot_cop[f], diag_.foot_wrench[f])};
  }
  model::CalcInverseDynamicsFromKinematics(
      model_, d_, v, vdot_, std::span<const model::ExternalWrench>(f_ext_.data(), static_cast<size_t>(n_ext)));
  // The residual, moved to the CoM like the momenta.
  diag_.residual = d_.base_wrench;
  diag_.residual.head<3>() -= r.cross(d_.base_wrench.tail<3>());
  tau_ = d_.tau;
  if (!tau_.allFinite() || !vdot_.allFinite()) return Fail("non-finite torques");
  have_vdot_ = true;
  diag_.mode = Mode::kTorque;
  return true;
}

}  // namespace toehold::controller
