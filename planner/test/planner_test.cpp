// The planner through a whole walk on scripted state: the feet follow their
// references exactly and the CoM follows the desired ICP as the ICP
// definition asks (xdot = omega0 (r_ic - x)); touchdown is reported when the
// swing foot reaches its target. Checks the Fig. 4 sequence, the footstep
// targets, and that the references stay continuous from tick to tick.
#include "toehold/planner/planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace toehold::planner {
namespace {

// Standing with both feet loaded side by side (y = +-0.1 m), the CoM 1.05 m
// up at x = com_x.
PlannerInput StandingInput(double com_x) {
  PlannerInput in;
  for (int f = 0; f < 2; ++f) in.feet[f].p = Vector3d(0, f == 0 ? 0.1 : -0.1, 0);
  in.foot_in_contact = {true, true};
  in.com = Vector3d(com_x, 0, 1.05);
  return in;
}

struct WalkLog {
  std::vector<WalkingState> states;
  std::vector<uint32_t> completed;
  double max_icp_jump = 0, max_z_jump = 0, max_touchdown_error = 0;
  int touchdowns = 0;
  double max_stance_leg = 0;            // m, hip-ankle distance of a stance foot (a pelvis following the CoM)
  int toe_line_ticks = 0;               // ticks with a foot on its toe line
  double min_transfer = 1e9;            // s, the shortest transfer that ended in single support
  double min_transfer_past_move = 1e9;  // s, the least a transfer outlasted its nominal ICP move
  // The torso lean (spine pitch reference): its largest value, its value at
  // the end of each count of completed steps, its largest change in a tick,
  // and how far its rate reference is from the change of its position.
  double max_lean = 0, max_lean_jump = 0, max_lean_rate_error = 0;
  std::vector<double> lean_after;
  // A flat footstep a step up (the closing step onto the top landing), in
  // the last third of its swing: the sole reference's largest horizontal
  // distance from the footstep, its tilt, its height above it (least) and
  // its vertical velocity (largest); samples taken. Tilt as sin: the sole normal off vertical.
  double set_down_max_xy = 0, set_down_max_tilt = 0, set_down_min_dz = 1e9, set_down_max_vz = -1e9;
  int set_down_samples = 0;
  // A toes-only footstep: at the end of its swing the sole reference's toe
  // points (URDF contacts 0, 1) against the footstep's toe line, and at
  // touchdown the landed foot's reference's toe spheres' lowest points
  // against that line (horizontal and vertical); touchdowns counted.
  double swing_end_toe_error = 0, rest_toe_xy_error = 0, rest_sphere_z_error = 0;
  int toe_touchdowns = 0;
};

// The toe points (URDF contacts 0, 1) of a sole pose, midway.
Vector3d ToePoint(const model::Model& model, int foot, const Transform& X_ws) {
  const auto& hl = model.humanoid();
  const Transform X_bs = model.frames()[hl.sole_frame[foot]].X_body_frame;
  Vector3d mid = Vector3d::Zero();
  for (int c = 0; c < 2; ++c)
    mid += 0.5 * X_ws.Apply(X_bs.Inverse().Apply(model.frames()[hl.contact_frame[foot][c]].X_body_frame.p));
  return mid;
}

// The scripted "robot" one tick on: feet on their references (in contact
// unless free), the CoM converging on the desired ICP at the reference height.
void FollowReference(const Reference& r, double omega, double dt, PlannerInput& in) {
  for (int f = 0; f < 2; ++f) {
    in.feet[f] = r.feet[f].X_d;
    in.foot_in_contact[f] = r.feet[f].constraint != FootConstraint::kFree;
  }
  const Vector3d v(omega * (r.icp_d.x() - in.com.x()), omega * (r.icp_d.y() - in.com.y()), 0);
  in.com += v * dt;
  in.com_velocity = v;
  in.com.z() = r.z_d;
}

// The "robot"'s pelvis, upright, this far below the CoM (as in a stair climb).
constexpr double kPelvisBelowCom = 0.09;

WalkLog Walk(const model::Model& model, PlannerConfig cfg, double stop_at = -1, bool tell_pelvis = false) {
  Planner planner(model, cfg);
  PlannerInput in = StandingInput(0.02);
  const double dt = 1e-3, omega = std::sqrt(9.81 / cfg.walking.com_height);
  WalkLog run;
  double transfer_start = 0, transfer_move = 0, swing_start = 0, lift_z = 0;
  Reference prev;
  bool have_prev = false;
  int spine = -1;
  const auto& upper = model.humanoid().upper_body_joints;
  for (size_t k = 0; k < upper.size(); ++k) {
    if (model.joints()[upper[k]].name == "spine_pitch") spine = static_cast<int>(k);
  }
  for (int k = 0; k < 12000; ++k) {
    in.time = k * dt;
    if (k == 500) planner.Start();
    if (stop_at >= 0 && std::abs(in.time - stop_at) < 0.5 * dt) planner.Stop();
    const Reference& r = planner.Update(in);
    if (have_prev) {
      run.max_icp_jump = std::max(run.max_icp_jump, (r.icp_d - prev.icp_d).norm());
      run.max_z_jump = std::max(run.max_z_jump, std::abs(r.z_d - prev.z_d));
      if (r.steps_completed > prev.steps_completed) {
        ++run.touchdowns;
        const Footstep& target = planner.footsteps().at(r.steps_completed - 1);
        run.max_touchdown_error = std::max(run.max_touchdown_error, (r.feet[target.foot].X_d.p - target.sole).norm());
        if (target.toes_only) {
          ++run.toe_touchdowns;
          // The swing's last reference (the tick before) and the landed reference.
          run.swing_end_toe_error = std::max(
              run.swing_end_toe_error, (ToePoint(model, target.foot, prev.feet[target.foot].X_d) - target.toe).norm());
          const Transform& X = r.feet[target.foot].X_d;
          const Vector3d toe = ToePoint(model, target.foot, X);
          const Vector3d lowest = toe + cfg.contact_radius * X.R.col(2) - Vector3d(0, 0, cfg.contact_radius);
          run.rest_toe_xy_error = std::max(run.rest_toe_xy_error, (toe - target.toe).head<2>().norm());
          run.rest_sphere_z_error = std::max(run.rest_sphere_z_error, std::abs(lowest.z() - target.toe.z()));
        }
      }
      const double lean = r.q_u_d(spine), change = lean - prev.q_u_d(spine);
      run.max_lean = std::max(run.max_lean, lean);
      run.max_lean_jump = std::max(run.max_lean_jump, std::abs(change));
      run.max_lean_rate_error = std::max(run.max_lean_rate_error, std::abs(change / dt - r.v_u_d(spine)));
      run.lean_after.resize(r.steps_completed + 1);
      run.lean_after[r.steps_completed] = lean;
    }
    if (r.state == WalkingState::kSingleSupport) {
      const int swing = r.feet[0].constraint == FootConstraint::kFree ? 0 : 1;
      if (run.states.back() != WalkingState::kSingleSupport) {
        swing_start = in.time;
        lift_z = in.feet[swing].p.z();
      }
      const Footstep& target = planner.footsteps().at(r.steps_completed);
      if (!target.toes_only && target.sole.z() > lift_z + 0.05 &&
          in.time - swing_start >= 2.0 / 3 * planner.swing_time()) {
        const FootReference& fr = r.feet[swing];
        run.set_down_max_xy = std::max(run.set_down_max_xy, (fr.X_d.p - target.sole).head<2>().norm());
        run.set_down_max_tilt = std::max(run.set_down_max_tilt, std::hypot(fr.X_d.R(0, 2), fr.X_d.R(1, 2)));
        run.set_down_min_dz = std::min(run.set_down_min_dz, fr.X_d.p.z() - target.sole.z());
        run.set_down_max_vz = std::max(run.set_down_max_vz, fr.V_d(5));
        ++run.set_down_samples;
      }
    }
    if (run.states.empty() || run.states.back() != r.state) {
      if (r.state == WalkingState::kTransfer) {
        transfer_start = in.time;
        transfer_move = planner.transfer_move_time();
      }
      if (r.state == WalkingState::kSingleSupport && !run.states.empty()) {
        run.min_transfer = std::min(run.min_transfer, in.time - transfer_start);
        run.min_transfer_past_move = std::min(run.min_transfer_past_move, in.time - transfer_start - transfer_move);
      }
      run.states.push_back(r.state);
      run.completed.push_back(r.steps_completed);
    }
    prev = r;
    have_prev = true;
    // Stance legs' extension, from the URDF: the hip joint's origin in the
    // pelvis, the ankle at the foot body's origin (the sole frame's parent).
    const auto& hl = model.humanoid();
    for (int f = 0; f < 2; ++f) {
      if (r.feet[f].constraint == FootConstraint::kFree) continue;
      if (r.feet[f].constraint == FootConstraint::kToeLine) ++run.toe_line_ticks;
      const Vector3d hip = in.com - Vector3d(0, 0, kPelvisBelowCom) +
                           model.bodies()[model.joints()[hl.leg_joints[f][0]].body].X_parent_joint.p;
      const Transform X_bs = model.frames()[hl.sole_frame[f]].X_body_frame;
      const Vector3d ankle = r.feet[f].X_d.Apply(X_bs.Inverse().Apply(Vector3d::Zero()));
      run.max_stance_leg = std::max(run.max_stance_leg, (hip - ankle).norm());
    }
    FollowReference(r, omega, dt, in);
    if (tell_pelvis) in.pelvis.p = in.com - Vector3d(0, 0, kPelvisBelowCom);
  }
  return run;
}

TEST(Planner, WalksFourStepsThroughTheFig4StatesAndHalts) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.steps = 4;
  const WalkLog run = Walk(model, cfg);
  using S = WalkingState;
  const std::vector<S> expected = {S::kHalt,          S::kTransfer, S::kSingleSupport, S::kTransfer,
                                   S::kSingleSupport, S::kTransfer, S::kSingleSupport, S::kTransfer,
                                   S::kSingleSupport, S::kTransfer, S::kHalt};  // after the last touchdown: transfer,
                                                                                // then halt (nothing left)
  EXPECT_EQ(run.states, expected);
  EXPECT_EQ(run.completed.back(), 4u);
  EXPECT_EQ(run.touchdowns, 4);
  // The landed foot's reference is its footstep target.
  EXPECT_LT(run.max_touchdown_error, 1e-9);
  // No jumps in the ICP (beyond 1 ms of its fastest motion) or the height.
  EXPECT_LT(run.max_icp_jump, 2e-3);
  EXPECT_LT(run.max_z_jump, 1e-3);
}

TEST(Planner, ALongFlatStrideRaisesTheTrailingHeelOnlyWhenItsLegRunsOutOfReach) {
  // 0.6 m steps on flat ground stretch the trailing leg, held flat, past the
  // knee's stance_knee_min before the transfer ends; with toe_off_at_reach
  // its foot turns onto its toe line then, and only then.
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.steps = 4;
  cfg.walking.step_length = 0.6;
  cfg.walking.stance_knee_min = 0.2;
  cfg.walking.toe_off_at_reach = false;
  const WalkLog flat = Walk(model, cfg, -1, true);
  EXPECT_EQ(flat.toe_line_ticks, 0) << "without the rule a flat-ground foot stays flat";
  cfg.walking.toe_off_at_reach = true;
  const WalkLog toes = Walk(model, cfg, -1, true);
  EXPECT_EQ(toes.completed.back(), 4u);
  EXPECT_GT(toes.toe_line_ticks, 0);
  EXPECT_LE(toes.max_icp_jump, flat.max_icp_jump + 1e-9) << "the rule moves no ICP";
  // 0.25 m steps stay within reach: the rule leaves them flat.
  cfg.walking.step_length = 0.25;
  EXPECT_EQ(Walk(model, cfg, -1, true).toe_line_ticks, 0);
}

TEST(Planner, ClimbsTheStairsReferenceWithContinuousHeight) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.stairs = true;
  cfg.walking.steps = 4;
  cfg.walking.com_height = 0.72;
  cfg.walking.height_start_fraction = 0.0;
  cfg.walking.orbital_energy_limit = 0.002;
  cfg.walking.pcmp_back = 0;
  const WalkLog run = Walk(model, cfg);
  EXPECT_EQ(run.completed.back(), 4u);
  EXPECT_EQ(run.states.back(), WalkingState::kHalt);
  EXPECT_LT(run.max_touchdown_error, 1e-9);
  EXPECT_LT(run.max_icp_jump, 2e-3);
  EXPECT_LT(run.max_z_jump, 5e-3);  // z_d = f(x) rises 35 cm per step, continuously
}

// Four of the paper's stairs (15 / 35 cm) on the pitch line, toes only (as stairs_paper).
PlannerConfig PitchLineStairs() {
  PlannerConfig cfg;
  cfg.walking.stairs = true;
  cfg.walking.steps = 4;
  cfg.walking.height_profile = HeightProfile::kPitchLine;
  cfg.walking.com_height = 0.9;
  cfg.walking.orbital_energy_limit = 0.002;
  cfg.walking.pcmp_back = 0;
  cfg.walking.swing_pitch = 0.5;
  cfg.walking.trailing_pitch = 0.8;
  return cfg;
}

// Both feet on the ground 20 cm apart, the CoM above them: a start command,
// so the walk is planned.
void StartStanding(Planner& planner) {
  PlannerInput in = StandingInput(0.02);
  planner.Update(in);
  planner.Start();
  planner.Update(in);
}

// The first transfer starts the ICP from rest: its move lasts as long as the
// CoP can drive it (the peak speed's CMP within transfer_cop_reach of the way
// back to the support's edge), longer than transfer_time for the stairs'
// first step; with transfer_cop_reach = 0 it is transfer_time.
TEST(Planner, TheFirstTransferIsPacedByWhatTheCopCanDrive) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  auto first_move = [&](double reach) {
    PlannerConfig cfg = PitchLineStairs();
    cfg.walking.transfer_cop_reach = reach;
    Planner planner(model, cfg);
    PlannerInput in = StandingInput(0.02);
    planner.Update(in);
    planner.Start();
    EXPECT_EQ(planner.Update(in).state, WalkingState::kTransfer);
    std::printf("transfer_cop_reach %.2f: first move %.3f s\n", reach, planner.transfer_move_time());
    return planner.transfer_move_time();
  };
  const double T = PitchLineStairs().walking.transfer_time;
  EXPECT_DOUBLE_EQ(first_move(0.0), T);
  const double T85 = first_move(0.85);
  EXPECT_GT(T85, T);
  EXPECT_LE(T85, 3 * T);
  // The peak speed's CMP distance scales with the reach: 0.6 stretches it by 0.85 / 0.6.
  EXPECT_NEAR(first_move(0.6), std::min(T85 * 0.85 / 0.6, 3 * T), 1e-9);
}

TEST(Planner, ClimbsThePitchLineWithTheToesOnIt) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg = PitchLineStairs();
  Planner planner(model, cfg);
  const WalkLog run = Walk(model, cfg);
  EXPECT_EQ(run.completed.back(), 4u);
  EXPECT_EQ(run.states.back(), WalkingState::kHalt);
  EXPECT_LT(run.max_icp_jump, 2e-3);
  EXPECT_LT(run.max_z_jump, 5e-3);
  // On stairs single support starts only after the transfer's nominal ICP
  // move, although this scripted robot is on its ICP reference all along
  // (on flat ground the gate would let it go as soon as the orbital energy does).
  EXPECT_GE(run.min_transfer_past_move, -2e-3);
  EXPECT_GE(run.min_transfer, 0.5 * cfg.walking.transfer_time);  // a ping-pong move lasts 0.5-2 transfer_time
  // f(x) = z_toe + z_c on every toe of the flight (the line through them), slope rise / tread.
  StartStanding(planner);
  ASSERT_EQ(planner.footsteps().size(), 4u);
  for (size_t j = 1; j + 1 < planner.footsteps().size(); ++j) {
    const Footstep& f = planner.footsteps()[j];
    EXPECT_NEAR(planner.height().F(f.toe.x()), f.toe.z() + 0.9, 1e-9) << j;
    EXPECT_NEAR(planner.height().dF(f.toe.x()), 0.35 / 0.15, 1e-9) << j;
  }
  EXPECT_NEAR(planner.OmegaOn(0), std::sqrt(9.81 / 1.05), 0.2) << "the first stance is on the ground";
  // Onto the toes: the swing brings the toe points onto the footstep's toe
  // line (its contact spheres reach into the tread, so the foot lands before
  // the swing ends); landed, the reference is the pose the foot rests in,
  // its toe spheres on the tread, rho (1 - cos swing_pitch) higher.
  EXPECT_EQ(run.toe_touchdowns, 4);
  EXPECT_LT(run.swing_end_toe_error, 1e-6);  // one tick before the swing's end, at rest (the rise is 1.2 mm)
  EXPECT_LT(run.rest_toe_xy_error, 1e-9);
  EXPECT_LT(run.rest_sphere_z_error, 1e-9);
}

// A planner started again mid-climb (TakeOverMidWalk) on the robot of a
// planner that died 0.1 s into the second stair's single support: it
// finishes that step onto the same stair footstep, from the ICP and the
// height the robot has, with what is left of the swing, and halts there.
// Started as at a first start, it would stand the robot up where it is
// (com_height above the soles: half a metre up at once) on both feet, one
// of them in the air.
TEST(Planner, APlannerStartedAgainInSingleSupportFinishesTheStepOnTheSameStair) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg = PitchLineStairs();
  Planner dead(model, cfg);
  PlannerInput in = StandingInput(0.02);
  const double dt = 1e-3, omega = std::sqrt(9.81 / cfg.walking.com_height);
  Reference at_death;
  Footstep target;
  double swing_start = -1;
  for (int k = 0; k < 6000; ++k) {
    in.time = k * dt;
    if (k == 500) dead.Start();
    const Reference& r = dead.Update(in);
    if (r.state == WalkingState::kSingleSupport && r.steps_completed == 1) {
      if (swing_start < 0) swing_start = in.time;
      if (in.time - swing_start >= 0.1) {
        at_death = r;
        target = dead.footsteps().at(1);
        break;
      }
    }
    FollowReference(r, omega, dt, in);
  }
  ASSERT_GT(swing_start, 0) << "the scripted climb never reached the second single support";
  const int swing = target.foot, stance = 1 - swing;
  ASSERT_FALSE(in.foot_in_contact[swing]);
  ASSERT_TRUE(target.toes_only);

  const PlannerInput taken = in;
  Planner again(model, cfg);
  again.TakeOverMidWalk();
  const Reference r = again.Update(in);
  EXPECT_EQ(r.state, WalkingState::kSingleSupport);
  EXPECT_EQ(r.feet[swing].constraint, FootConstraint::kFree);
  EXPECT_EQ(r.feet[stance].constraint, FootConstraint::kToeLine);
  ASSERT_FALSE(again.footsteps().empty());
  EXPECT_LT((again.footsteps().front().toe - target.toe).norm(), 1e-9) << "the same stair footstep";
  EXPECT_NEAR(r.z_d, at_death.z_d, 2e-3) << "on the flight's line where the robot is";
  EXPECT_LT((r.icp_d - in.com - in.com_velocity / omega).head<2>().norm(), 1e-4) << "from the measured ICP";
  EXPECT_NEAR(r.feet[swing].X_d.p.z(), in.feet[swing].p.z(), 1e-6) << "the swing from where the foot is";
  EXPECT_NEAR(again.swing_time(), dead.swing_time() - 0.1, 0.03) << "what is left of the swing";
  EXPECT_LT((r.q_u_d - at_death.q_u_d).norm(), 1e-9) << "the flight's lean kept";

  // The step lands (the swing target reached, contact), and the walk ends in halt on both toe lines.
  for (int k = 1; k < 2000 && again.state() != WalkingState::kHalt; ++k) {
    in.time += dt;
    const Reference& q = again.Update(in);
    for (int f = 0; f < 2; ++f) {
      in.feet[f] = q.feet[f].X_d;
      in.foot_in_contact[f] = q.feet[f].constraint != FootConstraint::kFree ||
                              (q.state == WalkingState::kSingleSupport && k * dt >= again.swing_time() - 2 * dt);
    }
  }
  EXPECT_EQ(again.state(), WalkingState::kHalt);
  EXPECT_EQ(again.Update(in).steps_completed, 1u);
  for (int f = 0; f < 2; ++f) EXPECT_EQ(again.Update(in).feet[f].constraint, FootConstraint::kToeLine) << f;

  // As at a first start instead: halt at once, the foot in the air taken as
  // support, z_d com_height (1.05 m) above the soles' mean.
  Planner fresh(model, cfg);
  const Reference h = fresh.Update(taken);
  EXPECT_EQ(h.state, WalkingState::kHalt);
  EXPECT_NE(h.feet[swing].constraint, FootConstraint::kFree);
  EXPECT_GT(h.z_d - at_death.z_d, 0.1);
  std::printf("z_d taken over %.3f m, as a first start %.3f m, the dead planner's %.3f m\n", r.z_d, h.z_d,
              at_death.z_d);
}

TEST(Planner, AClimbToTheTopClosesWithBothFeetFlatOnTheLanding) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg = PitchLineStairs();
  cfg.walking.steps = cfg.walking.stairs_geometry.count;  // to the top
  const WalkLog run = Walk(model, cfg);
  EXPECT_EQ(run.completed.back(), 12u) << "ten stairs and two closing steps";
  EXPECT_EQ(run.states.back(), WalkingState::kHalt);
  // Every transfer lasts its nominal ICP move, the one before the last
  // closing step too (beside the stance foot it has no orbital-energy gate,
  // and an ICP gate met where the move starts let it swing after a tick).
  EXPECT_GE(run.min_transfer, 0.5 * cfg.walking.transfer_time) << run.min_transfer;
  EXPECT_LT(run.max_z_jump, 5e-3);
  Planner planner(model, cfg);
  StartStanding(planner);
  const auto& steps = planner.footsteps();
  ASSERT_EQ(steps.size(), 12u);
  const Footstep& last_stair = steps[9];
  EXPECT_TRUE(last_stair.toes_only);
  for (size_t j = 10; j < 12; ++j) {
    EXPECT_FALSE(steps[j].toes_only) << j;
    EXPECT_NEAR(steps[j].sole.z(), 10 * 0.35, 1e-12) << j;
  }
  EXPECT_NE(steps[10].foot, steps[11].foot);
  // The first closing step reaches over the top nosing and stops level
  // above its footstep by two thirds of the swing, then is set straight
  // down onto it: never below it, never ahead of it, never rising.
  EXPECT_GT(run.set_down_samples, 100);
  EXPECT_LT(run.set_down_max_xy, 1e-9);
  EXPECT_LT(run.set_down_max_tilt, 1e-9);
  EXPECT_GE(run.set_down_min_dz, -1e-12);
  EXPECT_LE(run.set_down_max_vz, 1e-12);
  // Level at com_height above the top from half a tread past the last stair's toe on.
  for (double dx : {0.15, 0.25, 1.0}) {
    EXPECT_NEAR(planner.height().F(last_stair.toe.x() + dx), 10 * 0.35 + 0.9, 1e-9) << dx;
  }
  // A walk that stops short of the top has no closing steps.
  cfg.walking.steps = 6;
  Planner part(model, cfg);
  StartStanding(part);
  EXPECT_EQ(part.footsteps().size(), 6u);
}

TEST(Planner, TheTorsoLeansIntoTheStairsByHalfTheirSlopeAndStraightensOnTheLanding) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg = PitchLineStairs();
  cfg.walking.steps = cfg.walking.stairs_geometry.count;  // to the top: ten stairs, two closing steps
  const WalkLog run = Walk(model, cfg);
  ASSERT_EQ(run.completed.back(), 12u);
  const double lean = 0.5 * std::atan2(0.35, 0.15);  // the paper's stairs: 0.58 rad
  EXPECT_NEAR(cfg.walking.torso_lean_fraction, 0.5, 0);
  ASSERT_EQ(run.lean_after.size(), 13u);
  // Leaned in after the first step, held up the flight, upright again once
  // the last stair has landed and the closing steps are done; no overshoot.
  for (size_t j = 1; j <= 9; ++j) EXPECT_NEAR(run.lean_after[j], lean, 1e-9) << j;
  EXPECT_NEAR(run.lean_after[12], 0, 1e-9);
  EXPECT_NEAR(run.max_lean, lean, 1e-9);
  // Smooth: the quintic blend over one step (transfer + swing, 0.70 s) moves
  // at most 1.875 lean / T per second, and the rate reference is the
  // position's derivative (a backward difference is off by dt/2 times the
  // acceleration, at most 5.77 lean / T^2).
  const double T = cfg.walking.transfer_time + cfg.walking.swing_time, dt = 1e-3;
  EXPECT_LE(run.max_lean_jump, 1.875 * lean / T * dt * 1.001);
  EXPECT_LT(run.max_lean_rate_error, 0.5 * dt * 5.78 * lean / (T * T));
  // Flat ground: upright all the way.
  PlannerConfig flat;
  flat.walking.steps = 6;
  const WalkLog walk = Walk(model, flat);
  EXPECT_EQ(walk.max_lean, 0);
  EXPECT_EQ(walk.max_lean_jump, 0);
}

// A fall while walking, either limit: walking ends in `fallen`, for good,
// and the planner says which limit and by how much.
TEST(Planner, AFallByHeightOrPelvisTiltEndsTheWalkAndSaysWhy) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.steps = 4;
  for (const bool tilt : {false, true}) {
    Planner planner(model, cfg);
    PlannerInput in = StandingInput(0.02);
    for (int k = 0; k < 800; ++k) {
      in.time = k * 1e-3;
      if (k == 100) planner.Start();
      if (k == 300) {  // in the first transfer
        ASSERT_EQ(planner.state(), WalkingState::kTransfer);
        if (tilt) {
          in.pelvis.R = Eigen::AngleAxisd(1.0, Vector3d::UnitY()).toRotationMatrix();  // pitched 57 deg
        } else {
          in.com.z() = 0.7;  // collapsed
        }
      }
      planner.Update(in);
      if (k < 300) {
        EXPECT_FALSE(planner.fallen()) << "k = " << k << ": " << planner.fall_reason();
      }
    }
    EXPECT_TRUE(planner.fallen());
    EXPECT_EQ(planner.state(), WalkingState::kFallen);
    EXPECT_NE(planner.fall_reason().find(tilt ? "pelvis tilted 1.0" : "CoM height off z_d"), std::string::npos)
        << planner.fall_reason();
    EXPECT_EQ(planner.Start().rfind("start refused: the robot fell (", 0), 0u) << "no start after a fall";
    EXPECT_EQ(planner.state(), WalkingState::kFallen);
  }
  // Upright within the limit is no fall.
  Planner planner(model, cfg);
  PlannerInput in = StandingInput(0.02);
  in.pelvis.R = Eigen::AngleAxisd(0.8, Vector3d::UnitY()).toRotationMatrix();
  for (int k = 0; k < 400; ++k) {
    in.time = k * 1e-3;
    if (k == 100) planner.Start();
    planner.Update(in);
  }
  EXPECT_FALSE(planner.fallen());
}

TEST(Planner, StopInTransferReturnsToHaltWithoutAnotherStep) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.steps = 4;
  const WalkLog run = Walk(model, cfg, /*stop_at=*/0.52);  // 20 ms into the first transfer
  using S = WalkingState;
  EXPECT_EQ(run.states, (std::vector<S>{S::kHalt, S::kTransfer, S::kHalt}));
  EXPECT_EQ(run.completed.back(), 0u);
}

// The trailing leg's reach: with the hip where a climbing robot carries it,
// the pitch line through the paper's stairs would stretch a stance leg past
// its length if the heel rose on the CoM schedule alone; told the pelvis, the
// planner lifts the heel (and toes off a flat foot) so that every stance
// leg keeps its knee bent by stance_knee_min: hip-ankle distance at most
// sqrt(a^2 + b^2 + 2ab cos(knee_min)) with thigh a and shin b from the URDF.
TEST(Planner, StanceLegsKeepTheirKneeBentOnThePaperStairs) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg = PitchLineStairs();
  cfg.walking.stance_knee_min = 0.2;
  auto offset = [&](const std::string& joint) {  // the joint's origin from its parent's
    for (const auto& j : model.joints())
      if (j.name == joint) return model.bodies()[j.body].X_parent_joint.p.norm();
    ADD_FAILURE() << "no joint " << joint;
    return 0.0;
  };
  const double a = offset("l_knee"), b = offset("l_ankle_pitch");  // thigh, shin
  ASSERT_NEAR(a, 0.45, 1e-12);
  ASSERT_NEAR(b, 0.45, 1e-12);
  const double reach = std::sqrt(a * a + b * b + 2 * a * b * std::cos(0.2));
  const WalkLog blind = Walk(model, cfg, -1, false);
  EXPECT_GT(blind.max_stance_leg, reach + 0.01) << "the case must stretch a leg without the reach rule";
  const WalkLog told = Walk(model, cfg, -1, true);
  EXPECT_EQ(told.completed.back(), 4u);
  EXPECT_LT(told.max_stance_leg, reach + 1e-3);  // the 50 ms preview along the CoM velocity leaves the hip inside
  EXPECT_LT(told.max_icp_jump, 2e-3);
}

}  // namespace
}  // namespace toehold::planner

namespace toehold::planner {
namespace {

// The walk's swing time once started from standing with feet side by side.
double SwingTimeOfWalk(const model::Model& model, PlannerConfig cfg) {
  Planner planner(model, cfg);
  PlannerInput in = StandingInput(0.0);
  for (int k = 0; k < 3; ++k) {
    in.time = k * 1e-3;
    if (k == 1) planner.Start();
    planner.Update(in);
  }
  EXPECT_NE(planner.state(), WalkingState::kHalt);
  return planner.swing_time();
}

TEST(Planner, LongStridesSwingLongerAtTheSwingFootsSpeedLimit) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.steps = 6;
  cfg.walking.swing_time = 0.45;
  cfg.walking.swing_speed_max = 1.12;
  cfg.walking.step_length = 0.25;  // strides of 0.5 m: 0.446 s, the given 0.45 s stands
  EXPECT_DOUBLE_EQ(SwingTimeOfWalk(model, cfg), 0.45);
  cfg.walking.step_length = 0.35;  // strides of 0.7 m
  EXPECT_NEAR(SwingTimeOfWalk(model, cfg), 0.70 / 1.12, 1e-9);
  cfg.walking.swing_speed_max = 0;  // off: the given swing time
  EXPECT_DOUBLE_EQ(SwingTimeOfWalk(model, cfg), 0.45);
  // On stairs the stride is two treads.
  cfg.walking.swing_speed_max = 1.12;
  cfg.walking.stairs = true;
  cfg.walking.stairs_geometry.tread = 0.30;
  cfg.walking.stairs_geometry.rise = 0.20;
  cfg.walking.stairs_geometry.count = 10;
  cfg.walking.stairs_geometry.start_x = 0.20;
  EXPECT_NEAR(SwingTimeOfWalk(model, cfg), 0.60 / 1.12, 1e-9);
}

TEST(Planner, HighStepsSwingLongerAtTheSwingFootsLiftSpeedLimit) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg = PitchLineStairs();  // the paper's stairs: strides of 0.30 m, lifts of 0.70 m
  cfg.walking.swing_speed_max = 1.12;
  cfg.walking.swing_lift_speed_max = 1.56;
  cfg.walking.swing_time = 0.45;  // 0.70 / 1.56 = 0.449 s: the paper's 0.45 s stands
  EXPECT_DOUBLE_EQ(SwingTimeOfWalk(model, cfg), 0.45);
  cfg.walking.swing_time = 0.35;  // too quick for two rises: the lift sets it
  EXPECT_NEAR(SwingTimeOfWalk(model, cfg), 0.70 / 1.56, 1e-9);
  cfg.walking.swing_lift_speed_max = 0;  // off
  EXPECT_DOUBLE_EQ(SwingTimeOfWalk(model, cfg), 0.35);
  cfg.walking.swing_lift_speed_max = 1.56;
  cfg.walking.stairs_geometry.rise = 0.15;  // low stairs: 0.30 m lifts, the given time stands
  EXPECT_DOUBLE_EQ(SwingTimeOfWalk(model, cfg), 0.35);
}

// The single supports' durations of a climb on scripted state whose ICP
// runs `ahead` m ahead of its reference along the walk (+x) in every single
// support (the CoM converging on that point instead of the reference), the
// swing foot reported down when its swing has ended.
std::vector<double> SingleSupportDurations(const model::Model& model, PlannerConfig cfg, double ahead) {
  Planner planner(model, cfg);
  PlannerInput in = StandingInput(0.02);
  const double dt = 1e-3, omega = std::sqrt(9.81 / cfg.walking.com_height);
  std::vector<double> out;
  double start = -1;
  for (int k = 0; k < 12000; ++k) {
    in.time = k * dt;
    if (k == 500) planner.Start();
    Reference r = planner.Update(in);
    const bool single = r.state == WalkingState::kSingleSupport;
    if (single && start < 0) start = in.time;
    if (!single && start >= 0) {
      out.push_back(in.time - start);
      start = -1;
    }
    // In single support at the planner's omega0 of the stance, so that the
    // ICP it measures is the one scripted.
    const int stance = r.feet[0].constraint == FootConstraint::kFree ? 1 : 0;
    if (single) r.icp_d.x() += ahead;
    FollowReference(r, single ? planner.OmegaOn(stance) : omega, dt, in);
  }
  EXPECT_EQ(planner.state(), WalkingState::kHalt);
  return out;
}

// Step timing (WalkingConfig::step_timing): on a toes-only stance, where
// the CoP has no room along the walk, an ICP ahead of its reference brings
// the touchdown sooner, by about the time the reference needs to get where
// the ICP is (ln(1 + e / (xi_d - c)) / omega0 grows the shorter the step);
// one a little behind its reference does not hold the step back (within
// step_timing_wait_lag, 6 mm), one far behind it (a push back) makes the
// step wait, at most down to rate_min; the first stance, flat on the
// ground, keeps its time; and off, every single support lasts the swing time.
TEST(Planner, AnIcpAheadOnAToeLineBringsTheTouchdownSoonerAndOneFarBehindWaits) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg = PitchLineStairs();
  const std::vector<double> plain = SingleSupportDurations(model, cfg, 0.005);
  cfg.walking.step_timing = true;
  const std::vector<double> on_plan = SingleSupportDurations(model, cfg, 0.0);
  const std::vector<double> ahead = SingleSupportDurations(model, cfg, 0.005);
  const std::vector<double> behind = SingleSupportDurations(model, cfg, -0.003);
  const std::vector<double> far_behind = SingleSupportDurations(model, cfg, -0.02);
  ASSERT_EQ(plain.size(), 4u);
  ASSERT_EQ(far_behind.size(), 4u);
  ASSERT_EQ(ahead.size(), 4u);
  ASSERT_EQ(on_plan.size(), 4u);
  ASSERT_EQ(behind.size(), 4u);
  const double T = SwingTimeOfWalk(model, PitchLineStairs());
  for (size_t j = 0; j < 4; ++j) {
    std::printf("single support %zu: %.3f s plain, %.3f on plan, %.3f ICP 5 mm ahead, %.3f 3 mm behind\n", j, plain[j],
                on_plan[j], ahead[j], behind[j]);
    EXPECT_NEAR(plain[j], T, 1.5e-3) << j;
    // An ICP on its reference: the phase is the time (the scripted CoM,
    // moved after the planner's tick, leads the reference by one tick: 4 ms
    // sooner over a step).
    EXPECT_NEAR(on_plan[j], T, 5e-3) << j;
    EXPECT_NEAR(behind[j], T, 1.5e-3) << j;
  }
  EXPECT_NEAR(ahead[0], T, 1.5e-3) << "the first stance is flat on the ground";
  for (size_t j = 1; j < 4; ++j) {
    EXPECT_LT(ahead[j], T - 0.02) << j;
    EXPECT_GE(ahead[j], T / cfg.walking.step_timing_rate_max - 1.5e-3) << j;  // at most the rate limit
    std::printf("single support %zu, ICP 20 mm behind: %.3f s\n", j, far_behind[j]);
    EXPECT_GT(far_behind[j], T + 0.05) << j;
    EXPECT_LE(far_behind[j], T / cfg.walking.step_timing_rate_min + 1.5e-3) << j;  // at least the rate limit
  }
  EXPECT_NEAR(far_behind[0], T, 1.5e-3) << "the first stance is flat on the ground";
}

// A pushed walk on scripted state: the "robot"'s ICP xi follows the linear
// inverted pendulum about its CMP (xi_dot = omega0 (xi - CMP)), the CMP the
// reference's plus a proportional ICP feedback that saturates (a CoP can
// only go so far in the foot): per axis u = (1 + k / omega0) (xi - xi_d)
// clamped to kCopReach; its CoM follows xi, the feet their references. At
// `push_into_swing` s into the second step's single support (the right
// foot standing, the left swinging) the ICP jumps by `kick`. Returns the plan at the end (the
// landed footsteps) and the ICP's largest distance from its reference once
// the pushed step has landed.
constexpr double kIcpGain = 5.0;  // 1/s
// m: how far the scripted CoP reaches from the reference CMP, per axis
// (+x, -x, +-y): half the flat foot's margin about its pseudo-CMP (toe
// line 4 cm ahead, heel 18 cm behind, sides 5 cm), the CoP credit the
// planner counts on by default (step_adjust_cop_fraction 0.5).
constexpr double kCopAhead = 0.02, kCopBehind = 0.09, kCopSide = 0.025;
struct PushLog {
  std::vector<Footstep> steps;
  double icp_error_after = 0;
  double kick_time_left = 0;  // s of the pushed swing left at the push
  int completed = 0;
};

PushLog PushedWalk(const model::Model& model, PlannerConfig cfg, const Vector3d& kick, double push_into_swing) {
  Planner planner(model, cfg);
  PlannerInput in = StandingInput(0.0);
  const double dt = 1e-3, omega = std::sqrt(9.81 / cfg.walking.com_height);
  Vector3d xi = in.com;
  PushLog log;
  double swing_start = -1;
  bool pushed = false;
  for (int k = 0; k < 9000; ++k) {
    in.time = k * dt;
    if (k == 100) planner.Start();
    const Reference& r = planner.Update(in);
    if (k == 100) xi = Vector3d(r.icp_d.x(), r.icp_d.y(), in.com.z());
    if (r.state == WalkingState::kSingleSupport && r.steps_completed == 1) {
      if (swing_start < 0) swing_start = in.time;
      if (!pushed && in.time - swing_start >= push_into_swing) {
        xi += kick;
        pushed = true;
        log.kick_time_left = planner.swing_time() - (in.time - swing_start);
      }
    }
    if (pushed && r.steps_completed >= 2) {
      log.icp_error_after = std::max(log.icp_error_after, (xi - r.icp_d).head<2>().norm());
    }
    for (int f = 0; f < 2; ++f) {
      in.feet[f] = r.feet[f].X_d;
      in.foot_in_contact[f] = r.feet[f].constraint != FootConstraint::kFree;
    }
    const Vector3d e = xi - r.icp_d;
    const double ux = std::clamp((1 + kIcpGain / omega) * e.x(), -kCopBehind, kCopAhead);
    const double uy = std::clamp((1 + kIcpGain / omega) * e.y(), -kCopSide, kCopSide);
    const Vector3d xi_dot(r.icp_velocity_d.x() + omega * (e.x() - ux), r.icp_velocity_d.y() + omega * (e.y() - uy), 0);
    xi += xi_dot * dt;
    const Vector3d v(omega * (xi.x() - in.com.x()), omega * (xi.y() - in.com.y()), 0);
    in.com += v * dt;
    in.com_velocity = v;
    in.com.z() = r.z_d;
    log.completed = static_cast<int>(r.steps_completed);
  }
  log.steps = planner.footsteps();
  return log;
}

TEST(Planner, APushSidewaysMovesTheSwingFootAndTheRestOfTheWalkByTheIcpErrorAtTouchdown) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.steps = 6;
  const double omega = std::sqrt(9.81 / cfg.walking.com_height);
  const PushLog nominal = PushedWalk(model, cfg, Vector3d::Zero(), 0.1);
  ASSERT_EQ(nominal.completed, 6);
  // The second step's swing: the right foot stands, the left swings. A kick
  // toward the swing foot (+y) of 2 cm, 0.1 s into the swing.
  const Vector3d kick(0, 0.02, 0);
  {
    // No CoP credit: the whole predicted error goes to the step, e exp(omega0 T_left).
    PlannerConfig all = cfg;
    all.walking.step_adjust_cop_fraction = 0;
    const PushLog still = PushedWalk(model, all, Vector3d::Zero(), 0.1);
    const PushLog pushed = PushedWalk(model, all, kick, 0.1);
    ASSERT_EQ(pushed.completed, 6);
    ASSERT_EQ(pushed.steps[1].foot, 0);
    const double expected = 0.02 * std::exp(omega * pushed.kick_time_left);
    EXPECT_GT(expected, 0.05);
    for (size_t j = 0; j < 6; ++j) {
      const Vector3d d = pushed.steps[j].sole - still.steps[j].sole;
      if (j < 1) {
        EXPECT_LT(d.norm(), 1e-12) << "step " << j;  // landed before the push
      } else {
        // The pushed step and every later one, outward by the predicted error (1 ms ticks).
        EXPECT_NEAR(d.y(), expected, 2e-3) << "step " << j;
        EXPECT_NEAR(d.x(), 0, 1e-3) << "step " << j;
        EXPECT_NEAR((pushed.steps[j].toe - pushed.steps[j].sole - (still.steps[j].toe - still.steps[j].sole)).norm(), 0,
                    1e-12);
      }
    }
    // The ICP reference took the error along: the robot walks on it from then on.
    EXPECT_LT(pushed.icp_error_after, 2e-3);
  }
  {
    // The default CoP credit: half the foot's margin about the pseudo-CMP
    // (5 cm to the foot's outer edge here) times exp(omega0 T_left) - 1 stays
    // with the controller, the rest moves the step.
    const PushLog pushed = PushedWalk(model, cfg, kick, 0.1);
    const double grow = std::exp(omega * pushed.kick_time_left);
    const double expected = 0.02 * grow - 0.5 * 0.05 * (grow - 1);
    EXPECT_NEAR(pushed.steps[1].sole.y() - nominal.steps[1].sole.y(), expected, 3e-3);
  }
  {
    // A kick the stance foot's CoP can take (5 mm) moves nothing.
    const PushLog pushed = PushedWalk(model, cfg, Vector3d(0, 0.005, 0), 0.1);
    for (size_t j = 0; j < 6; ++j)
      EXPECT_LT((pushed.steps[j].sole - nominal.steps[j].sole).norm(), 1e-12) << "step " << j;
  }
  {
    // Toward the stance foot the step may come in by step_adjust_max_inward
    // only (the feet must not cross), and it is off when switched off.
    const PushLog inward = PushedWalk(model, cfg, Vector3d(0, -0.05, 0), 0.1);
    EXPECT_NEAR(inward.steps[1].sole.y() - nominal.steps[1].sole.y(), -cfg.walking.step_adjust_max_inward, 1e-9);
    PlannerConfig off = cfg;
    off.walking.step_adjustment = false;
    const PushLog fixed = PushedWalk(model, off, kick, 0.1);
    for (size_t j = 0; j < 6; ++j)
      EXPECT_LT((fixed.steps[j].sole - nominal.steps[j].sole).norm(), 1e-12) << "step " << j;
  }
}

TEST(Planner, APushAlongTheWalkLengthensTheStepWithinItsLimit) {
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  PlannerConfig cfg;
  cfg.walking.steps = 6;
  cfg.walking.step_adjust_cop_fraction = 0;
  const double omega = std::sqrt(9.81 / cfg.walking.com_height);
  const PushLog nominal = PushedWalk(model, cfg, Vector3d::Zero(), 0.1);
  const PushLog pushed = PushedWalk(model, cfg, Vector3d(0.04, 0, 0), 0.1);
  ASSERT_EQ(pushed.completed, 6);
  // Along the walk the error stays in the ICP reference: the (scripted)
  // controller's CoP, at its reach ahead u, works on it, e(t) = e0 g - u (g - 1)
  // with g = exp(omega0 t), and the step lengthens by the error predicted
  // (no CoP credit: e exp(omega0 T_left)) when the target freezes, step_adjust_freeze before the swing's end.
  const double freeze = cfg.walking.step_adjust_freeze;
  const double g1 = std::exp(omega * (pushed.kick_time_left - freeze)), g2 = std::exp(omega * freeze);
  const double expected = (0.04 * g1 - kCopAhead * (g1 - 1)) * g2;
  EXPECT_GT(expected, 0.08);
  EXPECT_NEAR(pushed.steps[1].sole.x() - nominal.steps[1].sole.x(), expected, 3e-3);
  EXPECT_NEAR(pushed.steps[1].sole.y() - nominal.steps[1].sole.y(), 0, 1e-3);
  for (size_t j = 2; j < 6; ++j)
    EXPECT_GE(pushed.steps[j].sole.x() - nominal.steps[j].sole.x(), expected - 3e-3) << "step " << j;
  // A harder one: clipped at step_adjust_max_along.
  const PushLog hard = PushedWalk(model, cfg, Vector3d(0.12, 0, 0), 0.1);
  EXPECT_NEAR(hard.steps[1].sole.x() - nominal.steps[1].sole.x(), cfg.walking.step_adjust_max_along, 1e-3);
}

}  // namespace
}  // namespace toehold::planner
