// The momentum-based controller of the paper (section IV), one tick at a time:
//  (1) desired total ground-reaction wrench from ICP dynamics (eq. 10-19),
//  (2) its distribution over the feet (Fig. 3, eq. 11, 12, 18),
//  (3) joint accelerations compatible with it (eq. 25-30),
//  (4) inverse dynamics with the distributed foot wrenches (section IV-D).
// Everything is preallocated: a tick allocates nothing. No DDS.
#pragma once

#include <array>
#include <cstdint>

#include "toehold/controller/support.hpp"
#include "toehold/model/algorithms.hpp"

namespace toehold::controller {

using model::Matrix6d;
using model::Transform;
using model::Vector3d;
using model::Vector6d;

enum class FootConstraint { kFree, kFlat, kToeLine };
enum class WalkingState { kHalt, kTransfer, kSingleSupport, kFallen };  // kFallen: the caller damps instead

// One foot's reference from the planner (world frame).
struct FootReference {
  FootConstraint constraint = FootConstraint::kFlat;
  Transform X_d;                     // desired sole pose
  Vector6d V_d = Vector6d::Zero();   // desired (omega; pdot of the sole origin)
  Vector6d A_ff = Vector6d::Zero();  // feed-forward (alpha; pddot of the sole origin)
};

struct Reference {
  WalkingState state = WalkingState::kHalt;
  std::array<FootReference, 2> feet;
  double z_d = 1.0, dz_dx = 0, d2z_dx2 = 0;  // z_d = f(x) and its derivatives
  Vector3d icp_d = Vector3d::Zero(), icp_velocity_d = Vector3d::Zero();
  Vector3d pcmp_nominal = Vector3d::Zero();
  Eigen::VectorXd q_u_d, v_u_d;  // upper body (spine, neck, arms), HumanoidLayout order
  double pelvis_yaw_d = 0;
};

struct Gains {
  double k_ic = 4.0;                                      // ICP feedback, 1/s
  double k_z = 100.0, b_z = 20.0;                         // CoM height PD
  double f_z_min_fraction = 0.1, f_z_max_fraction = 2.5;  // of m g
  double min_pendulum_length = 0.2;                       // m, lower bound of D = (z - z_PCoP) - f' (x - x_PCMP)
  double min_com_height = 0.2;     // m, CoM above the pseudo-CoP below which the tick damps (fallen)
  double max_cmp_offset = 0.05;    // m
  double toe_line_margin = 0.015;  // m, a toe line's CoP stays this far inside its ends
  // m: a flat foot standing alone (single support) keeps its CoP this far
  // inside its sides (across the foot). A CoP on a corner puts the whole load on one contact
  // point, which has no friction torque against yaw: a 150 N push at 45 deg
  // (forward and toward the swing foot) spins the stance foot 0.5 rad about
  // its inner toe, and the estimate's world frame with it. 0.02 takes that
  // push, but 0.35 m steps on flat ground then fall at step 4, and 0.01
  // costs them 4 of 10 steps (not landed): off by default, a
  // knob (toehold-sim --gain) until the foot's yaw torque is limited by the
  // friction torque its CoP leaves.
  double flat_corner_margin = 0.0;
  // m: the toe and heel rounding; contact points are the bottoms of spheres of
  // this radius (the estimator's contact_radius, the ODE plant's sphere_radius).
  double contact_radius = model::HumanoidLayout::kContactRadius;
  // Pelvis yaw -> normal torque, tau_n = I_zz (k_yaw (yaw_d - yaw) - b_yaw
  // yaw_rate), I_zz the robot's composite (locked) inertia about the
  // vertical through its CoM, computed each tick (2.4 kg m^2 standing, up to
  // 4 with a leg swung out): a loop of 5 rad/s, damping ratio 1.
  double k_yaw = 25.0, b_yaw = 10.0;  // 1/s^2, 1/s
  // The ground friction coefficient the controller counts on (the plant's
  // is 1.0). Each foot's share of the normal torque is limited to the
  // friction torque its CoP leaves, friction_coefficient x its normal force
  // x how far its CoP lies inside its contact points (DepthInside): beyond
  // it the foot spins. On a toe line with one toe unloaded that is zero.
  // 0 (the default, as the gait was tuned): no limit; 0.7 is what the
  // README's measured changes use (a toe stance on one toe was asked
  // 116 N m and spun 7.6 deg).
  double friction_coefficient = 0.0;
  // Pelvis roll/pitch -> CMP offset (low gain, paper VI-C): the horizontal
  // angular-momentum rate asked is I_c (k_tilt tilt) - b_tilt k_c, I_c the
  // horizontal block of the composite inertia about the CoM, computed each
  // tick (21-22 kg m^2 standing, 12 with the legs folded on 35 cm stairs),
  // k_c the centroidal angular momentum: a loop of 3.2 rad/s, damping ratio
  // 0.95, whatever the posture. Until 2026-12-24 both loops used fixed
  // stand-ins (12 kg m^2 for tilt, 8 for yaw): on flat ground the tilt loop
  // was 1.8x softer than designed and the yaw loop 3x stiffer. Measured with
  // the composite inertia (toehold-sim, README "Control"):
  // stairs_steep within the paper's bounds for solver seeds 1-5 (two of five
  // were past them), and 30/35 under the paper's ground model climbs.
  double k_tilt = 10.0, b_tilt = 6.0;                                               // 1/s^2, 1/s
  double k_u = 100.0, b_u = 20.0;                                                   // upper body PD (27)
  double kp_foot = 400.0, kd_foot = 40.0, kp_foot_rot = 300.0, kd_foot_rot = 35.0;  // SE(3) PD
  double dls_epsilon = 0.04, dls_lambda_max = 0.05;  // damped least squares (smallest singular value)
  // The damped least squares of a leg's Jacobian taken at its sole (true,
  // the default since 2026-12-24) or at the world origin (false, as the gait
  // was first tuned), where the linear rows grow with the robot's distance
  // from it: 4 m up a staircase the damping band holds legs the sole's would
  // not (a swing leg folded on a 35 cm rise: smallest singular value 0.018
  // there, 0.075 at its sole), and the swing feet land up to 12 mm off, more
  // with every step; a 30-step walk of 0.30 m steps lands its last step
  // 24.5 mm off (1.4 mm at the sole), and walk_flat started 22 m from the
  // origin falls at its first step (README, "Walking and the stair climb").
  bool dls_at_sole = true;
  // m: the double-support CoP distribution (DistributeCop, Fig. 3) takes a
  // desired CoP this close to a bridge between the feet as on it (the
  // bridge's ends are the feet's CoPs) and this close to a foot's edge as on
  // that foot. 0 (the default, as the gait was tuned): exact comparisons, and
  // a desired CoP that the support polygon's projection put on such an edge
  // goes one way or the other with the rounding of the robot's distance from
  // the world origin: the same stance 9 m away asks 30 N m more of an ankle
  // in its first tick, and stairs_steep moved 9 m climbs 2.30 / 1.84 mm
  // against 1.38 / 2.18 mm at the origin. At 1e-9 both climbs are the same to
  // the last digit of metrics.json, but stairs_mismatch falls in its first
  // footstep (its foot contact points 5 mm off: the first transfer's CoP at a
  // bridge's corner tips the foot), so it is not yet the default.
  double cop_on_edge = 0.0;
  double escape_gain = 20.0, escape_knee_angle = 0.25;  // singularity escape, rad/s^2 and rad
  // Joint-limit avoidance (the paper lists it as missing): a swing leg's hip
  // and knee joints' accelerations (and, when asked, its ankles' and the
  // upper body's) are bounded so that, decelerating at limit_deceleration,
  // each stops limit_margin short of its URDF limit:
  // qdd <= (sqrt(v_t^2 + 2 a d) - qd) / limit_time_constant, d the distance
  // left, v_t limit_touch_speed (and the mirror bound toward the lower
  // limit; JointLimitAccelerationBounds). A swing leg whose joint meets its
  // bound gives up that much of its foot task: the joint's acceleration is
  // held at the bound and the other five solve the foot's acceleration in
  // least squares (the pelvis solve (30) sees the clamped leg, so the
  // accelerations stay compatible with the momentum rate).
  // Measured (toehold-sim, walk_flat at 0.30 m / 0.35 s swing, with
  // walking.toe_off_at_reach): without it the trailing hip reaches its
  // 0.6 rad extension stop at 3.9 rad/s just after lift-off and the jolt
  // slips the stance foot (touchdown 6.5 mm); with 300 rad/s^2 no joint
  // reaches a limit and every flat step length of 0.15-0.35 m lands within
  // 1.6 mm. 300 rad/s^2 is what a hip's 500 N m effort gives a swinging leg
  // (about 1.6 kg m^2 about the hip); the margin keeps a discrete-time stop
  // off the joint's end. 0 turns it off.
  double limit_deceleration = 300.0;   // rad/s^2
  double limit_margin = 0.005;         // rad
  double limit_time_constant = 0.002;  // s
  double limit_touch_speed = 0.0;      // rad/s a joint may still have at the margin
  // The bounds on a swing leg's ankles too: off by default, since a trailing
  // foot leaves its toe-off with the ankle on its stop by design (stairs_steep:
  // r_ankle_pitch at its -0.9 rad limit) and held off it the climb lands
  // 3.2 mm / 2.7 mm ICP off instead of 1.73 / 2.30.
  bool limit_swing_ankles = false;
  // The bounds on the upper body's PD (27) too: off by default, since the arm
  // swing rests the left elbow on its straight stop at low speed on
  // stairs_steep (no impact), and held off it the climb's ICP at the switch
  // goes from 2.30 to 2.60 mm (bound 2.5).
  bool limit_upper_body = false;
  double damping = 8.0;  // safe mode joint damping, N m s/rad
  // s between the state a tick reads and the time its torques start to act
  // (toehold-plant --pipeline: one tick, 0.001). When > 0 the tick controls
  // the state predicted that far ahead, q and v carried forward by the last
  // tick's commanded accelerations; 0: the state as read.
  double actuation_delay = 0.0;
  // No friction limit is imposed on the desired forces: eq. (7) puts each
  // foot's force on the line from its CoP through r - delta, so |f_t| / f_n
  // = |r - r_cop - delta|_xy / (z - z_cop), at most 0.29 walking and on all
  // four staircases (foot_wrench in controller_diagnostics; the ground's
  // mu is 1). The slips seen climbing are of lightly loaded trailing toes
  // whose real force differs from the desired one, not of a desired force
  // beyond friction.
};

enum class Mode { kTorque, kSafeDamping };

// Joint-limit bounds [lo, hi] on a joint's acceleration at position q and
// velocity v within [lower, upper] (Gains::limit_deceleration): decelerating
// at limit_deceleration from a speed within (hi, lo) it stops limit_margin
// short of either end. Unbounded (+-inf) when the gain is 0 or the joint has no range.
void JointLimitAccelerationBounds(const Gains& gains, double lower, double upper, double q, double v, double& lo,
                                  double& hi);

struct Diagnostics {
  Mode mode = Mode::kSafeDamping;
  Vector6d W_gr = Vector6d::Zero();       // desired W_GR^c (17), about the CoM, world axes
  std::array<Vector6d, 2> foot_wrench{};  // (tau; f) at each foot's CoP, world axes
  std::array<Vector3d, 2> foot_cop{};
  Vector3d pseudo_cop = Vector3d::Zero(), pseudo_cmp = Vector3d::Zero(), cmp_offset = Vector3d::Zero();
  Vector3d icp = Vector3d::Zero();
  double w = 0.5, omega0 = 0;
  Vector6d residual = Vector6d::Zero();  // floating-base residual of inverse dynamics
  std::array<bool, 2> support{};
  const char* reason = "";  // why safe mode (static text)
};

class MomentumController {
 public:
  MomentumController(const model::Model& model, Gains gains = {});

  // One control tick from the estimated state (q, v in the model's
  // convention) and the planner's reference. Fills tau (nj). Returns false,
  // with diagnostics().reason, when the tick falls back to safe damping
  // (infeasible wrench, no support, non-finite input or output).
  bool Compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Reference& ref);
  const Eigen::VectorXd& tau() const { return tau_; }
  const Eigen::VectorXd& vdot() const { return vdot_; }
  const Diagnostics& diagnostics() const { return diag_; }
  const Gains& gains() const { return gains_; }
  // This tick's swing-leg joints held at their limit bounds (Gains::limit_deceleration), per leg in leg order.
  const std::array<std::array<bool, 6>, 2>& limit_clamped() const { return clamped_; }
  const model::Model& model() const { return model_; }
  // CoM, its velocity and the centroidal momentum of the last tick.
  const model::Data& data() const { return d_; }

 private:
  // What the planner's constraints support this tick: per-foot polygons (a
  // toe line's ends moved in by toe_line_margin), their hull, their heights.
  struct Support {
    Polygon foot[2];     // where the CoP may go (toe lines' ends moved in)
    Polygon contact[2];  // the contact points' own hull (the lever against yaw)
    Polygon hull;
    double foot_z[2] = {0, 0};
  };
  // The pseudo-CoP inside the support and the CMP offset, eq. (19).
  struct PseudoCmp {
    Vec2 pcop, delta;
  };
  // The pseudo-CoP split over the feet: each foot's CoP and w, eq. (12), (18).
  struct CopSplit {
    Vector3d r_cop[2], r_pcop;
    double w = 0.5;
  };

  bool FindSupport(const Reference& ref);  // contacts_, support_, diag_.support; false: no foot supports
  // Section IV-A and IV-B: the total ground-reaction wrench from the ICP,
  // height and pelvis-tilt control, and its distribution over the feet (diag_).
  bool GroundReactionWrench(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Reference& ref);
  PseudoCmp DesiredPseudoCmp(const Reference& ref, const Vector3d& r, const Vector3d& rd, double omega0, double height,
                             const Vec2& kdot_tilt) const;
  CopSplit DistributeOverFeet(const Vec2& r_pcop) const;
  // Section IV-C: joint accelerations compatible with the wrench (vdot_).
  void CompatibleAccelerations(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Reference& ref);
  // Section IV-D: torques by inverse dynamics with the feet's wrenches (tau_).
  bool InverseDynamics(const Eigen::VectorXd& v);
  bool Fail(const char* reason);
  bool ComputeAt(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Reference& ref);
  Vector6d FootAcceleration(int foot, const FootReference& r);
  void DampedInverse(const Matrix6d& J, Matrix6d& J_pinv, double& sigma_min, Vector6d& v_min);

  const model::Model& model_;
  Gains gains_;
  model::Data d_;
  Diagnostics diag_;
  Eigen::VectorXd tau_, vdot_;
  Eigen::VectorXd v_u_;                                   // scratch
  Eigen::VectorXd q_pred_, v_pred_, v_mid_;               // the state actuation_delay ahead
  Reference ref_pred_;                                    // the reference actuation_delay ahead
  bool have_vdot_ = false;                                // vdot_ is the last tick's command
  static constexpr int kMaxClampPasses = 3;               // swing-leg joints held at a limit bound, at most, per tick
  static constexpr double kClampedRegularization = 1e-6;  // of a clamped leg's least squares
  std::array<std::array<bool, 6>, 2> clamped_{};
  double z_pcop_prev_ = 0, omega_prev_ = 3.0;
  bool have_prev_ = false;
  std::array<model::ExternalWrench, 2> f_ext_{};
  std::array<std::array<Vector3d, 4>, 2> contacts_{};
  Support support_;
};

// The paper's SE(3) PD with feed-forward, in world axes at the sole origin:
// alpha = Kr log(R_d R^T) + Dr (omega_d - omega) + alpha_ff,
// pddot = Kp (p_d - p) + Dp (pdot_d - pdot) + pddot_ff.
Vector6d PoseFeedback(const Transform& X, const Vector6d& V, const FootReference& r, const Gains& g);

}  // namespace toehold::controller
