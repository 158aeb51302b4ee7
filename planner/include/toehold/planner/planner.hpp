// The walking planner (paper section V, Fig. 4): halt, transfer (double
// support) and single support, and per tick the references the momentum
// controller tracks:
//  - per foot a constraint (free swing, flat stance, toes-only stance about
//    the front edge), a desired pose, twist and feed-forward acceleration
//    (V-A): the swing position follows a spline from the actual lift-off
//    position through a waypoint to the footstep, the swing orientation
//    blends to a constant pitch with zero roll and yaw, a stance foot only
//    gets a pitch (leading or trailing);
//  - the CoM height z_d = f(x), constant parts above the stance toe joined
//    by fifth-order polynomials (V-B); transfer -> single support once the
//    orbital energy (31) of the polynomial part exceeds a limit;
//  - the desired ICP (V-C): in single support the "ping-pong" (32) from a
//    waypoint to the centre of the next foothold's front edge, t_f from the
//    nominal pseudo-CMP on the stance foot; in transfer a smooth move from
//    there to the next single-support waypoint.
// No DDS.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "toehold/model/model.hpp"
#include "toehold/planner/footsteps.hpp"
#include "toehold/planner/state_machine.hpp"
#include "toehold/planner/trajectories.hpp"

namespace toehold::planner {

using model::Transform;
using model::Vector3d;
using Vector6d = model::Vector6d;

struct FootReference {
  FootConstraint constraint = FootConstraint::kFlat;
  Transform X_d;
  Vector6d V_d = Vector6d::Zero();   // (omega; pdot of the sole origin), world
  Vector6d A_ff = Vector6d::Zero();  // (alpha; pddot of the sole origin), world
};

struct Reference {
  WalkingState state = WalkingState::kHalt;
  std::array<FootReference, 2> feet;
  double z_d = 0, dz_dx = 0, d2z_dx2 = 0;
  Vector3d icp_d = Vector3d::Zero(), icp_velocity_d = Vector3d::Zero(), pcmp_nominal = Vector3d::Zero();
  Eigen::VectorXd q_u_d, v_u_d;  // upper body, HumanoidLayout::upper_body_joints order
  uint32_t steps_planned = 0, steps_completed = 0;
};

// What the planner reads of the estimated state.
struct PlannerInput {
  double time = 0;                // s (the tick's stamp)
  std::array<Transform, 2> feet;  // sole poses
  std::array<bool, 2> foot_in_contact{};
  Vector3d com = Vector3d::Zero(), com_velocity = Vector3d::Zero();
  // Estimated pelvis pose: where the hips are, for the trailing leg's reach
  // (identity, the default, puts them at the soles: reach never binds).
  Transform pelvis;
};

// z_d = f(x) on stairs: the paper's constant parts above each stance toe
// joined by quintics (V-B), or one straight line through every toe of the
// flight, `com_height` above it, blended onto and off the flight (the
// variable-height pendulum then has a constant omega0 = sqrt(g / com_height)
// for any CoP on the toe line: STAIRS-NOTES.md section 3).
enum class HeightProfile { kPaper, kPitchLine };

// How the robot walks; the defaults walk on flat ground.
struct WalkingConfig {
  bool stairs = false;  // footsteps from the stairs geometry, else flat ground
  StairsGeometry stairs_geometry;
  int steps = 0;              // footsteps planned at start (0: the robot only stands)
  double step_length = 0.25;  // flat ground, m
  double step_width = 0;      // m between the soles; 0 keeps the initial distance
  double swing_time = 0.45;   // s (paper): the shortest swing
  // m/s: the swing foot's mean horizontal speed at most; a longer stride
  // swings longer, T = max(swing_time, stride / swing_speed_max) for the walk
  // (the paper's 0.45 s over 2 x 0.25 m is 1.11 m/s). 0: swing_time always.
  double swing_speed_max = 1.12;
  // m/s: the swing foot's mean vertical speed at most; a foot rising (or
  // falling) far swings longer, T >= |dz| / swing_lift_speed_max over its
  // footholds (step over step on stairs: two rises). At the paper's 0.45 s
  // over the two 35 cm rises of its stairs (1.556 m/s) the knee folds to
  // 2.6 rad and back in a swing, near its 12 rad/s, and a 0.35 s swing there
  // lands 5-8 mm off from the first step and falls at the seventh. 1.3 m/s
  // (the paper's stairs swing 0.538 s, 7.46 s per 10 steps against the
  // paper's 7.9) lands every seed of stairs_paper within the paper's
  // bounds (touchdown / ICP at the switch 1.83-2.03 / 1.88-2.36 mm, against
  // 2.61 / 2.83 mm mean at 1.56) and climbs 19 of the 20 staircases of
  // tread 0.15-0.30 m x rise 0.15-0.35 m under the paper's ground model, as
  // 1.56 did (issue 11's note has the grid). 0: no limit.
  double swing_lift_speed_max = 1.3;
  double transfer_time = 0.3;  // s, nominal ICP move in transfer
  // The walk's first transfer, from standing, lasts at least as long as the CoP can drive its move:
  // its peak ICP speed (15/8 of the mean, quintic) asks a CMP
  // omega0^-1 x speed behind the ICP; that stays within this fraction of
  // the way from the move's midpoint back to the edge of both feet's contact
  // points (a long first step from standing gets a longer transfer), and at
  // most 3 x transfer_time. 0: transfer_time always. (Later transfers start
  // with the ICP moving: slowed down, their reference would fall behind an
  // ICP that runs ahead, as after a push.) Off by default: 0.85 is what the
  // README's measured changes use (and where the gait envelope breaks).
  double transfer_cop_reach = 0.0;
  double com_height = 1.05;             // m above the stance toe: the constant parts z_j (flat: = halt height)
  double height_start_fraction = 0.5;   // x_final,j between the stance toe and the next toe (paper: halfway)
  double com_behind_toe = 0.05;         // m, planned CoM x behind the landing toe at touchdown (x_initial,j+1)
  double orbital_energy_limit = 0.005;  // m^4/s^2, eq. (31)
  double pcmp_back = 0;                 // m, nominal pseudo-CMP behind the toe line of a toes-only stance foot
  double pcmp_back_flat = 0.04;         // m, the same for a flat stance foot
  double swing_clearance = 0.06;        // m, waypoint above the higher of lift-off and target
  double swing_waypoint_back = 0;       // m, waypoint behind the target (stairs: keeps the toes off the nosing)
  double swing_pitch = 0;               // rad, swing foot pitch (toes down +)
  // rad: a toes-only stance foot turns about its toe line from the pitch it
  // landed with (swing_pitch) to this one as the CoM moves from where it was
  // at touchdown to the next footstep's toe (the heel rises as the leg
  // becomes the trailing one and stretches).
  double trailing_pitch = 0;
  double toe_margin = 0.02;             // m, toes past the nosing
  double touchdown_min_fraction = 0.5;  // of the swing time before contact counts as touchdown
  // Step timing: on a toes-only stance the single support runs on a phase
  // that follows the measured ICP along the walk (Planner::AdvancePhase):
  // an ICP ahead of its reference brings the touchdown sooner, one lagging
  // it by more than step_timing_wait_lag (a push back) makes the step wait
  // until the ICP has caught up. The phase's rate stays within [rate_min,
  // rate_max]. An ICP ahead of its reference then passes the transfer's ICP
  // gate too (IcpConverged). Off by default: with every link colliding it
  // makes the collide map's 20/25 staircase fall (README, "Pushes while
  // walking"); stairs_mismatch and stairs_push have it on.
  bool step_timing = false;
  double step_timing_gain = 10.0;     // 1/s
  double step_timing_rate_min = 0.3;  // the phase's rate bounds
  double step_timing_rate_max = 1.2;
  double step_timing_wait_lag = 0.006;  // m: an ICP this far behind its reference along the walk is waited for
  bool toes_only_on_stairs = true;      // stance on a stair footstep is on the toes (FOOT_TOE_LINE)
  // A climb that reaches the top step ends with two more footsteps, both
  // feet flat on the top landing (ClosingFootsteps): the robot halts as on
  // flat ground, no leg stretched down to the step below.
  bool close_at_top = true;
  HeightProfile height_profile = HeightProfile::kPaper;
  // Transfer -> single support also waits for the ICP to be within this
  // ellipse about its reference (stance foot axes, m): on a toe line single
  // support has no sagittal CoP authority, so an error there grows as exp(omega0 t).
  double icp_gate_along = 1.0, icp_gate_across = 1.0;
  double icp_gate_wait = 0.1;     // s past the transfer's nominal ICP move that the gate holds at most
  double toe_off_fraction = 0.5;  // of the CoM's way to the leading toe before a flat trailing foot's heel lifts
  // Off a step up too (flat ground, a step down), a flat trailing foot rises
  // onto its toes in transfer once its leg would stretch past stance_knee_min.
  // Alone it mends 0.35 m flat steps (touchdown 14.1 -> 4.4 mm) but puts
  // 0.30 m ones 6.5 mm off: the trailing hip, swinging from its toes, reaches
  // its extension stop at 3.9 rad/s and the jolt slips the stance foot. With
  // the controller's joint-limit bounds (Gains::limit_deceleration, on by
  // default) every flat step length of 0.15-0.35 m lands within 1.6 mm; on
  // the stairs the climbs are the same as without (no stance leg there runs
  // out of reach on a flat foot).
  bool toe_off_at_reach = true;
  // rad: a stance foot's knee keeps at least this bend: a flat trailing foot
  // rises onto its toes, and a toes-only foot pitches further than its blend
  // (up to toe_pitch_max), before the hip's distance to the ankle needs more.
  // The heel rises with the hip, not on a schedule: how far the hip climbs in
  // a transfer follows from the stairs' rise and the height profile.
  double stance_knee_min = 0.2;
  double toe_pitch_max = 1.0;       // rad, toes down: what the reach may ask of a toes-only stance foot
  double fall_height_error = 0.25;  // m: |z_CoM - z_d| beyond this is a fall: walking ends in halt
  // rad: the pelvis's z axis this far off vertical is a fall too (the paper's
  // stairs climb tilts it 0.37 rad at most, leaning into them; a push more)
  double fall_pelvis_tilt = 0.9;
  // Climbing, the torso leans forward (spine pitch, toward the stairs) by
  // this fraction of the flight's slope angle atan(rise / tread), the same
  // fraction for every staircase: its mass ahead of the hips puts the hips,
  // for the same CoM, nearer the trailing foot on the step below, whose leg
  // runs out of length as the CoM climbs (upright, the torso also pitched
  // back as the legs swung under it: stairs_paper fell at step 3). The lean
  // blends in over the first step and back to upright once the flight's
  // last stair has landed. 0: upright; flat ground: none. Half the slope
  // (0.58 rad on the paper's stairs) climbs 10 of 12 staircases of tread
  // 0.15-0.30 m x rise 0.25-0.35 m under the paper's ground model (upright:
  // 4) and 10 of 20 with every link colliding (upright: 8); a third fell on
  // stairs_low (issue 11's note has the sweeps).
  double torso_lean_fraction = 0.5;
  // ICP-based step adjustment (beyond the paper: the push recovery it lists
  // as future work). In single support the measured ICP's error e about its
  // reference, left alone, grows to e exp(omega0 T_left) by touchdown; the
  // part of that the CoP can still remove inside the stance foot (this
  // fraction of the foot's margin about the nominal pseudo-CMP, in the
  // error's direction, times exp(omega0 T_left) - 1) stays with the
  // controller, the rest moves the swing foot's target, within
  // step_adjust_max_along / _outward / _inward of the planned footstep (in
  // the stance foot's axes; inward: toward the stance foot) and on stairs
  // within the tread. On flat ground every later footstep moves with it.
  // The nominal walk never reaches the threshold (its ICP errors are a few
  // mm): adjustment acts on disturbances only.
  bool step_adjustment = true;
  double step_adjust_cop_fraction = 0.5;
  double step_adjust_max_along = 0.2;      // m
  double step_adjust_max_outward = 0.15;   // m
  double step_adjust_max_inward = 0.05;    // m
  double step_adjust_freeze = 0.1;         // s before the swing's end: the target stays where it is
  double step_adjust_tread_margin = 0.03;  // m: an adjusted toe stays this far from the next riser
};

struct PlannerConfig {
  double com_height = 1.05;  // m above the soles in halt before walking
  // The foot contact points are the bottoms of spheres of this radius (the
  // plant's sphere_radius, the estimator's and controller's contact_radius):
  // a foot on its toes rests that much higher than its toe points.
  double contact_radius = model::HumanoidLayout::kContactRadius;
  WalkingConfig walking;
};

class Planner {
 public:
  Planner(const model::Model& model, PlannerConfig config = {});
  const Reference& Update(const PlannerInput& in);
  // Before the first Update of a planner started again while the robot may
  // be walking (deploy/launch's TOEHOLD_RESTART): the first tick takes the
  // robot over as it is, not as a first start stands it up (unless it stands
  // still on both feet, flat: that it stands up as a first start). The CoM
  // height is held where it is, on a flight the flight's line from there
  // (com_height above the soles asked a robot on a stair 31 cm up at once),
  // the ICP reference starts at the measured ICP,
  // a foot pitched toes down stays on its toe line, and a foot in the air
  // (in single support) lands before the halt moves the ICP between both
  // feet: on stairs on the stair footstep it was swinging to (they are fixed
  // in the world the estimator keeps), the walk then ending as after an
  // operator's stop; elsewhere straight below where it is (until it touches
  // the ICP stays on the stance foot, and a start is refused). On a stair
  // the torso keeps the flight's lean until the halt straightens it.
  void TakeOverMidWalk() { take_over_ = true; }
  // Operator commands, applied at the next Update; return a note for the log.
  std::string Start();
  std::string Stop();
  // Replaces the plan (sole poses, alternating feet) and, if > 0, the swing
  // time; only in halt.
  std::string SetFootsteps(std::vector<Footstep> plan, double swing_time = 0);
  // s: how long the walk a start command would plan from `in` lasts
  // nominally, from the start to its last touchdown: each footstep a
  // transfer and a swing at their nominal times (the swing as the walk plans
  // it: longer for long or high strides). The ICP gate can hold a transfer
  // up to icp_gate_wait longer; a single support begun early shortens it.
  double NominalWalkTime(const PlannerInput& in) const;
  // This walk's swing time (swing_time, longer for long strides: swing_speed_max).
  double swing_time() const { return cfg_.walking.swing_time; }
  // s: the current transfer's nominal ICP move (transfer_time, longer when
  // the CoP cannot drive it that fast, or the toe-line divergence's time).
  double transfer_move_time() const { return transfer_ping_pong_ ? transfer_icp_.t_f : icp_move_time_; }
  WalkingState state() const { return ref_.state; }
  const std::vector<Footstep>& footsteps() const { return steps_; }
  const HeightTrajectory& height() const { return height_; }
  double orbital_energy() const { return energy_; }
  bool fallen() const { return sm_ && sm_->fallen(); }
  // Why the fall was declared ("" before one): which limit, by how much.
  const std::string& fall_reason() const { return fall_reason_; }
  // omega0 of the pendulum on the stance foot's toe (sqrt(g / (f(x_toe) - z_toe))).
  double OmegaOn(int stance) const;

 private:
  void Latch(const PlannerInput& in);
  void PlanWalk(const PlannerInput& in);
  void PlanFootsteps(const PlannerInput& in);  // steps_ and this walk's swing time
  void AdvancePhase(const PlannerInput& in);   // phase_, phase_rate_ (WalkingConfig::step_timing)
  void PitchLine(const PlannerInput& in);
  void PaperHeight(const PlannerInput& in);
  void PlanTouchdownIcp();
  double OmegaAt(const Vector3d& toe) const;
  void EnterTransfer(const PlannerInput& in);
  void EnterSingleSupport(const PlannerInput& in);
  void EnterHalt(const PlannerInput& in);
  void SetDown(double time);
  bool FinishStepTakenOver(const PlannerInput& in);
  void StanceFoot(int foot, double pitch);
  size_t FlightSteps() const;
  void StancePitch(const PlannerInput& in);
  void BeginPitchBlend(int foot, double pitch, const Vector3d& com, const Vector3d& next_toe);
  Vector3d Hip(int foot, const PlannerInput& in) const;
  double LegReach(int foot, const PlannerInput& in, const Transform& sole) const;
  double ReachPitch(int foot, const PlannerInput& in, double pitch, bool* exhausted) const;
  bool IcpConverged(const PlannerInput& in, int stance) const;
  Vector3d ToeCentre(int foot, const Transform& sole) const;
  Transform ToeAnchored(int foot, const Transform& sole) const;
  Transform OnToes(int foot, double yaw, const Vector3d& toe, double pitch) const;
  Transform RestingOnToes(int foot, double yaw, const Vector3d& toe, double pitch) const;
  double ToeRise(const Eigen::Matrix3d& R) const;
  Vector3d SingleSupportWaypoint(int stance, const Vector3d& next_toe, Vector3d* pcmp) const;
  void AdjustStep(const PlannerInput& in, double tau);
  void BlendIcp(double t);
  void FollowIcp(const IcpPingPong& p, double t);
  void UpdateHeight(const PlannerInput& in);
  void BeginLean(double to, double time);
  double FlightLean() const;  // rad: the torso's lean on a flight (torso_lean_fraction of its slope)
  void UpdateLean(double time);
  double Omega() const;

  const model::Model& model_;
  PlannerConfig cfg_;
  Reference ref_;
  bool latched_ = false, start_pending_ = false, stop_pending_ = false;
  std::array<std::array<Vector3d, 4>, 2> contact_in_sole_{};
  // transfer_time, or longer when the CoP cannot drive the move from -> to that fast (transfer_cop_reach).
  double FeasibleMoveTime(const PlannerInput& in, const Vector3d& from, const Vector3d& to, double omega) const;
  Vector3d toe_in_sole_[2];
  // Leg geometry (from the model): hip joint in the pelvis, ankle in the sole,
  // and the hip-ankle distance with the knee at stance_knee_min.
  std::array<Vector3d, 2> hip_in_pelvis_{}, ankle_in_sole_{};
  std::array<double, 2> reach_max_{};
  // The last tick's toe-line pitch (infinity: the foot was not on its toes) and its time (rate feed-forward).
  std::array<double, 2> reach_pitch_prev_{std::numeric_limits<double>::infinity(),
                                          std::numeric_limits<double>::infinity()};
  double reach_time_prev_ = -1;
  std::array<bool, 2> reach_exhausted_{};  // a toe-line foot at toe_pitch_max with the hip beyond reach_max
  std::vector<Footstep> steps_;
  bool custom_plan_ = false;
  std::optional<WalkingStateMachine> sm_;
  HeightTrajectory height_;
  std::array<bool, 2> toes_only_{};  // stance on the toes (the foot stands on a stair footstep)
  std::array<Transform, 2> stance_;  // latched stance poses, heading only: a toe-line foot's pitch turns about its toe
  double toe_spacing_ = 0.25;        // m between consecutive footsteps' toes along the walk
  double nominal_swing_time_ = 0;    // s, the configured or plan's swing_time (cfg_.walking.swing_time: this walk's)
  // Toe-line stance pitch blend: from pitch_from_ with the CoM s_from_ past
  // the toe to trailing_pitch with it s_to_ past (at the next toe).
  std::array<double, 2> pitch_from_{}, s_from_{}, s_to_{};
  // A flat trailing foot rises onto its toes when the CoM is this far past its toe (infinity: not pending).
  std::array<double, 2> toe_off_at_{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double phase_start_ = 0, energy_ = 0;
  // Single support's phase (AdvancePhase): s, what it has gained on the
  // time since lift-off, its rate, the tick it was advanced at, and the
  // phase_start_ it belongs to.
  double phase_ = 0, phase_ahead_ = 0, phase_rate_ = 1, phase_time_ = 0, phase_epoch_ = -1;
  bool phase_waiting_ = false;  // the step waits for an ICP that lagged past step_timing_wait_lag, until caught up
  // ICP: a smooth move (transfer, halt) or the ping-pong (single support).
  Vector3d icp_from_ = Vector3d::Zero(), icp_to_ = Vector3d::Zero();
  double icp_move_time_ = 0.3;
  IcpPingPong ping_pong_;
  IcpPingPong transfer_icp_;  // transfer on a toes-only leading foot
  bool transfer_ping_pong_ = false;
  std::vector<Vector3d> touchdown_icp_;  // planned ICP at each footstep's touchdown
  // Swing: one path, or (a flat footstep a step up) a reach to above the
  // footstep and, once that has run its duration, a set-down onto it.
  std::optional<SwingTrajectory> swing_, set_down_;
  Eigen::Matrix3d swing_R0_ = Eigen::Matrix3d::Identity();
  Vector3d swing_rotation_ = Vector3d::Zero();  // log(R_target R0^T), world
  double swing_turn_time_ = 0.45;               // s into the swing when the foot has turned to its landing orientation
  // Step adjustment: the swing target's offset from its footstep (world xy)
  // and the swing's offset trajectory (one quintic per axis in time, from
  // its state when the offset last changed to the offset at the swing's end).
  Eigen::Vector2d adjust_ = Eigen::Vector2d::Zero();
  std::array<Quintic, 2> adjust_path_{};
  bool adjusting_ = false;
  std::string fall_reason_;
  // TakeOverMidWalk, and the foot it found in the air (-1: none) being set
  // down from its pose then.
  bool take_over_ = false;
  int setting_down_ = -1;
  Transform set_down_from_;
  double set_down_start_ = 0;
  // Torso lean (torso_lean_fraction): the spine pitch's index in q_u_d (-1:
  // the model has none) and its blend from `from` at t0 to `to` over T.
  int spine_pitch_ = -1;
  struct LeanBlend {
    double from = 0, to = 0, t0 = 0, T = 1;
  } lean_;
};

}  // namespace toehold::planner
