#include "toehold/planner/planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "toehold/model/polygon.hpp"
#include "toehold/model/spatial.hpp"

namespace toehold::planner {

namespace {

constexpr double kFar = 1e6;         // m: the open ends of the height trajectory
constexpr double kStepUp = 0.05;     // m: a leading foot this much higher makes the trailing one rise onto its toes
constexpr double kPassesToe = 0.05;  // m: a next toe this far ahead of the stance toe needs the CoM to pass over it
constexpr double kNever = std::numeric_limits<double>::infinity();  // no toe-off pending
// Taking the robot over mid-walk (TakeOverMidWalk): a foot pitched toes down
// by more than this stands on its toe line (a stair stance is 0.5-0.8 rad, a
// flat one 0); a foot in the air is set down at this speed, this far at most,
// and counts as landed once in contact after the shortest set-down.
constexpr double kToeStancePitch = 0.15;                 // rad
constexpr double kSetDownSpeed = 0.3;                    // m/s
constexpr double kSetDownDepth = 0.6;                    // m
constexpr double kSetDownMinTime = 0.02;                 // s
constexpr double kOnTheLine = 0.03;                      // m: a CoM this near a flight's pitch line is on it
constexpr double kTakeOverSwingMin = 0.15;               // s: what is left of a swing taken over, at least
constexpr double kStandingStill = 0.05;                  // m/s: a CoM slower than this on two flat feet stands
constexpr const char* kSpinePitchJoint = "spine_pitch";  // the torso lean (torso_lean_fraction) turns this joint
// s: the reach looks this far ahead along the CoM velocity (the foot's
// tracking lags its reference by about this much).
constexpr double kReachPreview = 0.05;

// Quintic smoothstep on u in [0, 1] and its first two derivatives in u.
struct Blend {
  double s, ds, dds;
};
Blend Smooth(double u) {
  if (u <= 0) return {0, 0, 0};
  if (u >= 1) return {1, 0, 0};
  const double u2 = u * u, u3 = u2 * u;
  return {u3 * (10 - 15 * u + 6 * u2), 30 * u2 * (1 - 2 * u + u2), 60 * u * (1 - 3 * u + 2 * u2)};
}

Eigen::Matrix3d YawPitch(double yaw, double pitch) {
  return (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3d::UnitY())).toRotationMatrix();
}

Vector3d Flat(const Vector3d& v) { return Vector3d(v.x(), v.y(), 0); }

// A stair walk to the top step ends with the two closing footsteps.
bool ClosesAtTop(const WalkingConfig& w) {
  return w.stairs && w.close_at_top && w.steps > 0 && w.steps >= w.stairs_geometry.count;
}

// Pitch of R = Rz(yaw) Ry(pitch) Rx(roll) (toes down +).
double Pitch(const Eigen::Matrix3d& R) { return std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0))); }
// A foot taken over (TakeOverMidWalk) pitched this way stands on its toe line.
bool PitchedOntoToes(const Transform& sole) { return Pitch(sole.R) > kToeStancePitch; }

}  // namespace

Planner::Planner(const model::Model& model, PlannerConfig config) : model_(model), cfg_(std::move(config)) {
  const auto& hl = model.humanoid();
  for (int f = 0; f < 2; ++f) {
    const Transform X_bs = model.frames()[hl.sole_frame[f]].X_body_frame;
    for (int c = 0; c < 4; ++c) {
      contact_in_sole_[f][c] = X_bs.Inverse().Apply(model.frames()[hl.contact_frame[f][c]].X_body_frame.p);
    }
    toe_in_sole_[f] = 0.5 * (contact_in_sole_[f][0] + contact_in_sole_[f][1]);  // contacts 0, 1 are the toes
    ankle_in_sole_[f] = X_bs.Inverse().Apply(Vector3d::Zero());  // the foot body's origin: the ankle joints
    // Hip: the first leg joint's origin in the pelvis; then exactly two more
    // offsets along the chain, thigh and shin (a leg of another shape: no
    // reach limit).
    const auto& leg = hl.leg_joints[f];
    std::vector<double> segments;
    for (size_t k = 1; k < leg.size(); ++k) {
      const double l = model.bodies()[model.joints()[leg[k]].body].X_parent_joint.p.norm();
      if (l > 1e-9) segments.push_back(l);
    }
    reach_max_[f] = kNever;
    if (!leg.empty() && segments.size() == 2) {
      hip_in_pelvis_[f] = model.bodies()[model.joints()[leg[0]].body].X_parent_joint.p;
      const double a = segments[0], b = segments[1];
      reach_max_[f] = std::sqrt(a * a + b * b + 2 * a * b * std::cos(cfg_.walking.stance_knee_min));
    }
  }
  ref_.q_u_d = Eigen::VectorXd::Zero(static_cast<int>(hl.upper_body_joints.size()));
  ref_.v_u_d = ref_.q_u_d;
  for (size_t k = 0; k < hl.upper_body_joints.size(); ++k) {
    if (model.joints()[hl.upper_body_joints[k]].name == kSpinePitchJoint) spine_pitch_ = static_cast<int>(k);
  }
  const WalkingConfig& w = cfg_.walking;
  nominal_swing_time_ = w.swing_time;
  if (!(w.swing_time > 0) || !(w.transfer_time > 0) || !(w.com_height > 0.3) || w.steps < 0 ||
      !(w.swing_speed_max >= 0) || !(w.swing_lift_speed_max >= 0) ||
      !(w.stance_knee_min >= 0 && w.stance_knee_min < 1.5) || !(w.toe_pitch_max > 0 && w.toe_pitch_max < 1.5) ||
      !(w.torso_lean_fraction >= 0 && w.torso_lean_fraction <= 1)) {
    throw std::invalid_argument(
        "Planner: expected swing_time > 0, transfer_time > 0, com_height > 0.3 m, steps >= 0, swing_speed_max >= 0, "
        "swing_lift_speed_max >= 0, "
        "stance_knee_min in [0, 1.5) rad, toe_pitch_max in (0, 1.5) rad, torso_lean_fraction in [0, 1]");
  }
  // Before the walk is planned: the scenario's steps, and a climb to the top its two closing ones.
  ref_.steps_planned = static_cast<uint32_t>(w.steps + (ClosesAtTop(w) ? 2 : 0));
}

Vector3d Planner::ToeCentre(int foot, const Transform& sole) const { return sole.Apply(toe_in_sole_[foot]); }

// How far a pitched sole's toe points are above the ground its toes rest
// on: each contact point is the bottom of a sphere of contact_radius when
// the sole is flat, so turned by `pitch` it is rho (1 - cos pitch) above the
// sphere's lowest point (1.2 mm at 0.5 rad).
double Planner::ToeRise(const Eigen::Matrix3d& R) const { return cfg_.contact_radius * (1 - R(2, 2)); }

// The unpitched sole (heading only) whose toe line is on the ground where
// `sole`'s toe spheres rest.
Transform Planner::ToeAnchored(int foot, const Transform& sole) const {
  Transform X;
  X.R = YawPitch(model::Yaw(sole.R), 0);
  X.p = ToeCentre(foot, sole) - X.R * toe_in_sole_[foot] - Vector3d(0, 0, ToeRise(sole.R));
  return X;
}

// The sole at `pitch` (toes down +), turned about its toe line on `toe`:
// its toe points are at `toe`.
Transform Planner::OnToes(int foot, double yaw, const Vector3d& toe, double pitch) const {
  Transform X;
  X.R = YawPitch(yaw, pitch);
  X.p = toe - X.R * toe_in_sole_[foot];
  return X;
}

// The sole at `pitch` with its toe spheres resting on the ground at `toe`
// (the pose a foot on its toes really has: OnToes, ToeRise higher).
Transform Planner::RestingOnToes(int foot, double yaw, const Vector3d& toe, double pitch) const {
  Transform X = OnToes(foot, yaw, toe, pitch);
  X.p.z() += ToeRise(X.R);
  return X;
}

double Planner::Omega() const { return std::sqrt(-model_.gravity().z() / cfg_.walking.com_height); }

double Planner::OmegaOn(int stance) const { return OmegaAt(ToeCentre(stance, stance_[stance])); }

double Planner::OmegaAt(const Vector3d& toe) const {
  if (cfg_.walking.height_profile != HeightProfile::kPitchLine || height_.constant_parts() == 0) return Omega();
  return std::sqrt(-model_.gravity().z() / std::max(0.3, height_.F(toe.x()) - toe.z()));
}

std::string Planner::Start() {
  if (ref_.state == WalkingState::kFallen) return "start refused: the robot fell (" + fall_reason_ + ")";
  if (ref_.state != WalkingState::kHalt) return "start: already walking";
  if (setting_down_ >= 0) return "start refused: a foot taken over in the air is still being set down";
  if (steps_.empty() && cfg_.walking.steps == 0)
    return "start: no footsteps planned (walking.steps is 0 and no plan was sent); staying in halt";
  start_pending_ = true;
  return "start: walking";
}

std::string Planner::Stop() {
  if (ref_.state == WalkingState::kFallen) return "stop: walking already ended in a fall";
  if (ref_.state == WalkingState::kHalt) return "stop: already in halt";
  stop_pending_ = true;
  return ref_.state == WalkingState::kTransfer ? "stop: back to halt" : "stop: after this step";
}

std::string Planner::SetFootsteps(std::vector<Footstep> plan, double swing_time) {
  if (ref_.state == WalkingState::kFallen) return "footstep plan refused: the robot fell";
  if (ref_.state != WalkingState::kHalt) return "footstep plan refused: expected halt, got walking (stop first)";
  for (size_t i = 1; i < plan.size(); ++i) {
    if (plan[i].foot == plan[i - 1].foot)
      return "footstep plan refused: expected alternating feet, got two in a row at " + std::to_string(i);
  }
  for (Footstep& f : plan) {
    f.toe = f.sole + Eigen::AngleAxisd(f.yaw, Vector3d::UnitZ()) * Vector3d(toe_in_sole_[f.foot].x(), 0, 0);
    f.toes_only = false;
  }
  if (swing_time > 0) nominal_swing_time_ = swing_time;
  steps_ = std::move(plan);
  custom_plan_ = !steps_.empty();
  return "footstep plan of " + std::to_string(steps_.size()) + " steps accepted";
}

void Planner::Latch(const PlannerInput& in) {
  for (int f = 0; f < 2; ++f) {
    // Heading only; a foot on its toes keeps its toe where it is.
    stance_[f] =
        toes_only_[f] ? ToeAnchored(f, in.feet[f]) : Transform{YawPitch(model::Yaw(in.feet[f].R), 0), in.feet[f].p};
    // Held until the foot lands again.
    pitch_from_[f] = Pitch(in.feet[f].R);
    s_from_[f] = s_to_[f] = 0;
    StanceFoot(f, pitch_from_[f]);
  }
}

// A stance foot: flat, or on its toes with `pitch` (heading kept, roll zero,
// turned about its toe line).
void Planner::StanceFoot(int foot, double pitch) {
  FootReference& r = ref_.feet[foot];
  r.constraint = toes_only_[foot] ? FootConstraint::kToeLine : FootConstraint::kFlat;
  r.X_d = stance_[foot];
  if (toes_only_[foot]) r.X_d = RestingOnToes(foot, model::Yaw(stance_[foot].R), ToeCentre(foot, stance_[foot]), pitch);
  r.V_d.setZero();
  r.A_ff.setZero();
}

// Toes-only stance feet: the pitch follows the CoM's progress past the toe
// (a smooth blend in s = (r - r_toe) . forward), with its rate as feed-forward.
void Planner::StancePitch(const PlannerInput& in) {
  const double dt = reach_time_prev_ >= 0 ? in.time - reach_time_prev_ : 0;
  for (int f = 0; f < 2; ++f) {
    reach_exhausted_[f] = false;
    if (toe_off_at_[f] != kNever && ref_.feet[f].constraint == FootConstraint::kFlat) {
      const Vector3d forward = Flat(stance_[f].R.col(0)).normalized();
      // Toe-off: onto the toes once the CoM is far enough along, or the flat
      // foot's leg would stretch past stance_knee_min.
      if ((in.com - ToeCentre(f, stance_[f])).dot(forward) >= toe_off_at_[f] ||
          LegReach(f, in, stance_[f]) > reach_max_[f]) {
        const int lead = 1 - f;
        toes_only_[f] = true;
        stance_[f] = ToeAnchored(f, in.feet[f]);
        BeginPitchBlend(f, Pitch(in.feet[f].R), in.com, ToeCentre(lead, stance_[lead]));
        StanceFoot(f, pitch_from_[f]);
        reach_pitch_prev_[f] = pitch_from_[f];
        toe_off_at_[f] = kNever;
      }
    }
    if (ref_.feet[f].constraint != FootConstraint::kToeLine) {
      reach_pitch_prev_[f] = kNever;
      continue;
    }
    const Vector3d forward = Flat(stance_[f].R.col(0)).normalized();
    const double s = (in.com - ToeCentre(f, stance_[f])).dot(forward), sdot = in.com_velocity.dot(forward);
    const double span = s_to_[f] - s_from_[f], to = cfg_.walking.trailing_pitch;
    double pitch = pitch_from_[f], rate = 0;
    if (span > 1e-3) {
      const Blend b = Smooth((s - s_from_[f]) / span);
      pitch = pitch_from_[f] + b.s * (to - pitch_from_[f]);
      rate = b.ds / span * sdot * (to - pitch_from_[f]);
    }
    // The hip climbing faster than the blend: the heel rises with it.
    bool exhausted = false;
    const double reach = ReachPitch(f, in, pitch, &exhausted);
    reach_exhausted_[f] = exhausted;
    if (reach > pitch) {
      pitch = reach;
      rate = dt > 0 && reach_pitch_prev_[f] != kNever ? std::max(0.0, reach - reach_pitch_prev_[f]) / dt : 0;
    }
    reach_pitch_prev_[f] = pitch;
    StanceFoot(f, pitch);
    ref_.feet[f].V_d.head<3>() = rate * (stance_[f].R * Vector3d::UnitY());
  }
  reach_time_prev_ = in.time;
}

// The hip kReachPreview ahead, moving with the CoM.
Vector3d Planner::Hip(int foot, const PlannerInput& in) const {
  return in.pelvis.Apply(hip_in_pelvis_[foot]) + kReachPreview * in.com_velocity;
}

// Hip-ankle distance with the foot at `sole`.
double Planner::LegReach(int foot, const PlannerInput& in, const Transform& sole) const {
  return (Hip(foot, in) - sole.Apply(ankle_in_sole_[foot])).norm();
}

// The least toe-line pitch >= `pitch` (at most toe_pitch_max) that keeps the
// hip within reach_max of the ankle (*exhausted: none does), the foot turning about its toe line:
// with u the hip from the toe and r(p) = Ry(p) r0 the ankle from the toe in
// the foot's heading frame, |u - r(p)|^2 = |u|^2 + |r0|^2 - 2 u.r(p), and
// u.r(p) = A cos p + B sin p = R cos(p - phi) grows with p up to phi.
double Planner::ReachPitch(int foot, const PlannerInput& in, double pitch, bool* exhausted) const {
  *exhausted = false;
  if (reach_max_[foot] == kNever) return pitch;
  const Eigen::Matrix3d H = YawPitch(model::Yaw(stance_[foot].R), 0);
  const Vector3d toe = ToeCentre(foot, stance_[foot]);
  const Vector3d u = H.transpose() * (Hip(foot, in) - toe);
  const Vector3d r0 = ankle_in_sole_[foot] - toe_in_sole_[foot];
  const double need = 0.5 * (u.squaredNorm() + r0.squaredNorm() - reach_max_[foot] * reach_max_[foot]);
  const double A = u.x() * r0.x() + u.y() * r0.y() + u.z() * r0.z(), B = u.x() * r0.z() - u.z() * r0.x();
  const double R = std::hypot(A, B), phi = std::atan2(B, A);
  if (A * std::cos(pitch) + B * std::sin(pitch) >= need || pitch >= phi || R < 1e-9) return pitch;
  const double p = need < R ? phi - std::acos(need / R) : phi;
  *exhausted = p > cfg_.walking.toe_pitch_max || need >= R;
  return std::clamp(p, pitch, std::max(pitch, cfg_.walking.toe_pitch_max));
}

void Planner::BeginPitchBlend(int foot, double pitch, const Vector3d& com, const Vector3d& next_toe) {
  const Vector3d toe = ToeCentre(foot, stance_[foot]), forward = Flat(stance_[foot].R.col(0)).normalized();
  pitch_from_[foot] = pitch;
  s_from_[foot] = (com - toe).dot(forward);
  s_to_[foot] = (next_toe - toe).dot(forward);
}

bool Planner::IcpConverged(const PlannerInput& in, int stance) const {
  const WalkingConfig& w = cfg_.walking;
  const Vector3d forward = Flat(stance_[stance].R.col(0)).normalized();
  const Vector3d left(-forward.y(), forward.x(), 0);
  const Vector3d e = Flat(in.com + in.com_velocity / OmegaOn(stance) - ref_.icp_d);
  double a = e.dot(forward) / w.icp_gate_along;
  const double b = e.dot(left) / w.icp_gate_across;
  // With step timing an ICP ahead along the walk does not hold a toes-only
  // stance's transfer: waiting, it only runs further ahead (on a toe line
  // nothing holds it), and the single support's phase takes it on
  // (AdvancePhase). stairs_steep with step timing fell at its third step
  // for a gate missed by 1-2 mm ahead, and climbs with this.
  if (w.step_timing && toes_only_[stance]) a = std::min(a, 0.0);
  return a * a + b * b < 1;
}

void Planner::PlanFootsteps(const PlannerInput& in) {
  const WalkingConfig& w = cfg_.walking;
  const Vector3d mid = 0.5 * (in.feet[0].p + in.feet[1].p);
  const double width = w.step_width > 0 ? w.step_width : std::abs(in.feet[0].p.y() - in.feet[1].p.y());
  const double toe_ahead = toe_in_sole_[0].x();
  if (!custom_plan_) {
    if (w.stairs) {
      const StairsGeometry& g = w.stairs_geometry;
      steps_ = StairFootsteps(g, std::min(w.steps, g.count), width, toe_ahead, w.toe_margin);
      for (Footstep& f : steps_) f.toes_only = w.toes_only_on_stairs;
      if (ClosesAtTop(w)) {
        for (const Footstep& f :
             ClosingFootsteps(g, steps_.back(), toe_ahead, -contact_in_sole_[0][2].x(), w.toe_margin)) {
          steps_.push_back(f);
        }
      }
      // Only the steps still ahead of the feet (a second start continues the climb).
      const double front = std::max(ToeCentre(0, in.feet[0]).x(), ToeCentre(1, in.feet[1]).x());
      std::erase_if(steps_, [&](const Footstep& f) { return f.toe.x() < front + 0.02; });
    } else {
      steps_ = FlatFootsteps(w.steps, w.step_length, width, toe_ahead, mid.x());
      for (Footstep& f : steps_) f.sole.z() = f.toe.z() = mid.z();
    }
    for (Footstep& f : steps_) {
      f.sole.y() += mid.y();
      f.toe.y() += mid.y();
    }
  }
  // The swing time of this walk: long strides swing longer (swing_speed_max),
  // and so do high ones (swing_lift_speed_max).
  double stride = 0, lift = 0;
  for (size_t j = 0; j < steps_.size(); ++j) {
    const int f = steps_[j].foot;
    const Vector3d from = j >= 2 ? steps_[j - 2].sole : in.feet[f].p;  // the foot's last foothold
    stride = std::max(stride, Flat(steps_[j].sole - from).norm());
    lift = std::max(lift, std::abs(steps_[j].sole.z() - from.z()));
  }
  double swing_time = nominal_swing_time_;
  if (w.swing_speed_max > 0) swing_time = std::max(swing_time, stride / w.swing_speed_max);
  if (w.swing_lift_speed_max > 0) swing_time = std::max(swing_time, lift / w.swing_lift_speed_max);
  cfg_.walking.swing_time = swing_time;
}

double Planner::NominalWalkTime(const PlannerInput& in) const {
  Planner p(*this);
  p.PlanFootsteps(in);
  const WalkingConfig& w = p.cfg_.walking;
  return static_cast<double>(p.steps_.size()) * (w.transfer_time + w.swing_time);
}

void Planner::PlanWalk(const PlannerInput& in) {
  const WalkingConfig& w = cfg_.walking;
  PlanFootsteps(in);
  height_ = HeightTrajectory();
  if (steps_.empty()) return;
  // Along the walk: on stairs the tread, on flat ground the step length.
  const Vector3d heading(std::cos(steps_[0].yaw), std::sin(steps_[0].yaw), 0);
  toe_spacing_ = steps_.size() >= 2 ? std::abs((steps_[1].toe - steps_[0].toe).dot(heading)) : std::abs(w.step_length);
  if (w.stairs && w.height_profile == HeightProfile::kPitchLine) {
    PitchLine(in);
  } else {
    PaperHeight(in);
  }
  PlanTouchdownIcp();
  // Climbing a flight: the torso leans toward it over the first step.
  if (w.stairs && FlightSteps() > 0 && steps_.front().toes_only) {
    BeginLean(FlightLean(), in.time);
  }
}

double Planner::FlightLean() const {
  const StairsGeometry& g = cfg_.walking.stairs_geometry;
  return cfg_.walking.torso_lean_fraction * std::atan2(g.rise, g.tread);
}

void Planner::BeginLean(double to, double time) {
  if (spine_pitch_ < 0 || to == lean_.to) return;
  lean_.from = ref_.q_u_d(spine_pitch_);
  lean_.to = to;
  lean_.t0 = time;
  lean_.T = cfg_.walking.transfer_time + cfg_.walking.swing_time;  // one step
}

void Planner::UpdateLean(double time) {
  if (spine_pitch_ < 0) return;
  const Blend b = Smooth((time - lean_.t0) / lean_.T);
  ref_.q_u_d(spine_pitch_) = lean_.from + b.s * (lean_.to - lean_.from);
  ref_.v_u_d(spine_pitch_) = b.ds / lean_.T * (lean_.to - lean_.from);
}

// Where the ICP should be at each touchdown, from the last step back: a
// single support on stance toe c with waypoint W_j = c + e^(-omega0 T)
// (r_j - c) ends at touchdown ICP r_j. On the paper's flat stance r_j is the
// next toe and transfer moves the ICP to W_j+1 with the CoP inside the
// double support polygon. A toes-only stance has no sagittal CoP authority,
// so there the ICP keeps diverging from the leading toe through transfer
// too (the CoP on it, the trailing foot unloading): r_j = c' + e^(-omega0
// T_transfer) (W_j+1 - c') with c' the toe the step lands on.
void Planner::PlanTouchdownIcp() {
  const WalkingConfig& w = cfg_.walking;
  const size_t n = steps_.size();
  touchdown_icp_.assign(n, Vector3d::Zero());
  if (n == 0) return;
  auto waypoint = [&](const Footstep& stance, const Vector3d& r_next) {
    const Vector3d forward(std::cos(stance.yaw), std::sin(stance.yaw), 0);
    const Vector3d c = Flat(stance.toe) - (stance.toes_only ? w.pcmp_back : w.pcmp_back_flat) * forward;
    return std::pair<Vector3d, Vector3d>(c, c + std::exp(-OmegaAt(stance.toe) * w.swing_time) * (r_next - c));
  };
  // The closing steps on a stair's top landing: the last lands its ICP where
  // the halt holds it, the centre of both feet side by side, and each before
  // it where the next single support starts, inside its flat foot (at a toe,
  // the front edge of the support, no CoP could bring it back). The flight
  // is planned back from them: its last stair's touchdown ICP is where the
  // transfer onto that toe line diverges to the first closing step's
  // waypoint, as on every stair (planned as if the walk ended at the last
  // stair, the transfer after it had to move the ICP 9 mm in the wrong
  // direction: stairs_paper switched 9.4 mm off).
  const size_t n_flight = FlightSteps();
  const bool closes = n - n_flight >= 2;
  if (closes) {
    Vector3d centre = Vector3d::Zero();
    for (size_t k = n - 2; k < n; ++k) {
      const Vector3d forward(std::cos(steps_[k].yaw), std::sin(steps_[k].yaw), 0);
      centre += steps_[k].sole + 0.5 * (toe_in_sole_[0].x() + contact_in_sole_[0][2].x()) * forward;
    }
    touchdown_icp_[n - 1] = Flat(0.5 * centre);
    for (size_t j = n - 1; j > n_flight; --j) touchdown_icp_[j - 1] = waypoint(steps_[j - 1], touchdown_icp_[j]).second;
  } else {
    for (size_t j = n_flight - 1; j < n; ++j) touchdown_icp_[j] = Flat(steps_[j].toe);
  }
  for (size_t j = closes ? n_flight : n_flight - 1; j >= 1; --j) {
    const Footstep& stance = steps_[j - 1];
    const auto [c, W] = waypoint(stance, touchdown_icp_[j]);
    touchdown_icp_[j - 1] =
        stance.toes_only ? Vector3d(c + std::exp(-OmegaAt(stance.toe) * w.transfer_time) * (W - c)) : Flat(stance.toe);
  }
}

// Footsteps of the flight: all but the closing ones a stair walk ends with
// on the top landing (flat footsteps after toes-only ones).
size_t Planner::FlightSteps() const {
  size_t n = steps_.size();
  if (!cfg_.walking.stairs || steps_.empty() || !steps_.front().toes_only) return n;
  while (n > 1 && !steps_[n - 1].toes_only) --n;
  return n;
}

void Planner::PaperHeight(const PlannerInput& in) {
  const WalkingConfig& w = cfg_.walking;
  // z_d = f(x): part j is constant above the toe of transfer j's stance foot
  // from x_initial,j (planned: the CoM behind that toe at touchdown) to
  // x_final,j (between it and the next toe); the quintics join them.
  const int first_stance = 1 - steps_.front().foot;
  Vector3d toe = ToeCentre(first_stance, in.feet[first_stance]);
  double start = -kFar, z = ref_.z_d;
  for (size_t j = 0; j <= steps_.size(); ++j) {
    double end = kFar;
    if (j < steps_.size()) end = std::max(start, toe.x() + w.height_start_fraction * (steps_[j].toe.x() - toe.x()));
    height_.Add(start, end, z);
    if (j == steps_.size()) break;
    toe = steps_[j].toe;
    z = toe.z() + w.com_height;
    start = std::max(toe.x() - w.com_behind_toe, end + 0.01);
  }
}

// The pitch line: every toe of the flight on one line of slope rise / tread,
// z_d `com_height` above it; quintic blends one toe spacing long on each side
// join it to the height the walk starts at and to a constant after the last toe.
void Planner::PitchLine(const PlannerInput& in) {
  const WalkingConfig& w = cfg_.walking;
  const StairsGeometry& g = w.stairs_geometry;
  const Footstep& first = steps_.front();
  // The flight ends at the last toes-only footstep; closing steps onto the
  // top landing (close_at_top) follow it flat, the CoM level there.
  const size_t n_flight = FlightSteps();
  const bool closing = n_flight < steps_.size();
  const Footstep& last = steps_[n_flight - 1];
  const double slope = g.rise / g.tread, z_c = w.com_height, half = toe_spacing_;
  const double z0 = ref_.z_d;
  auto line = [&](double x) { return first.toe.z() + z_c + slope * (x - first.toe.x()); };
  // Where the line reaches the current height; the blend starts ahead of the CoM.
  const double x_meet = first.toe.x() + (z0 - line(first.toe.x())) / slope;
  const double blend_start = std::max(x_meet - half, in.com.x() + 0.02);
  const double blend_end = std::max(x_meet + half, blend_start + 0.05);
  if (take_over_ && std::abs(z0 - line(in.com.x())) < kOnTheLine) {
    // Taken over mid-flight with the CoM on the line (TakeOverMidWalk): the
    // line from here, as the planner before had it. (Blended on from ahead
    // of the CoM like a first start, z_d stood still and then climbed
    // faster, and the trailing leg ran out of reach in the halt.)
    height_.AddLine(-kFar, last.toe.x(), first.toe.x(), first.toe.z() + z_c, slope);
  } else {
    height_.Add(-kFar, blend_start, z0);
    height_.AddLine(blend_end, last.toe.x(), first.toe.x(), first.toe.z() + z_c, slope);
  }
  if (closing) {
    // Level at com_height above the top step from half a tread past its toe:
    // the closing feet land flat and neither leg reaches down a step.
    height_.Add(last.toe.x() + half, kFar, line(last.toe.x()));
    return;
  }
  // Off the flight: over 2 half lengths to the line's mean height there.
  height_.Add(last.toe.x() + 2 * half, kFar, line(last.toe.x()) + slope * half);
}

Vector3d Planner::SingleSupportWaypoint(int stance, const Vector3d& next_toe, Vector3d* pcmp) const {
  // The nominal pseudo-CMP on the stance foot, `pcmp_back` behind the centre
  // of its front edge; the waypoint on the line from it to the touchdown ICP
  // (the paper's: the next toe) such that (32) reaches it after one swing time: t_f = T_swing in
  // t_f = ln(|r_j+1 - P r_PCMP| / |r_j - P r_PCMP|) / omega0.
  const Transform& X = stance_[stance];
  const Vector3d forward = Flat(X.R.col(0)).normalized();
  const double back = toes_only_[stance] ? cfg_.walking.pcmp_back : cfg_.walking.pcmp_back_flat;
  *pcmp = Flat(ToeCentre(stance, X)) - back * forward;
  return *pcmp + std::exp(-OmegaOn(stance) * cfg_.walking.swing_time) * (Flat(next_toe) - *pcmp);
}

double Planner::FeasibleMoveTime(const PlannerInput& in, const Vector3d& from, const Vector3d& to, double omega) const {
  const WalkingConfig& w = cfg_.walking;
  const Eigen::Vector2d delta = (to - from).head<2>();
  const double dist = delta.norm();
  if (!(w.transfer_cop_reach > 0) || dist < 1e-6) return w.transfer_time;
  model::Polygon pts;
  for (int f = 0; f < 2; ++f) {
    for (int c = 0; c < (toes_only_[f] ? 2 : 4); ++c) pts.Add(in.feet[f].Apply(contact_in_sole_[f][c]).head<2>());
  }
  const Eigen::Vector2d mid = 0.5 * (from + to).head<2>();
  // Where the CMP can be behind the moving ICP.
  const double back = model::ExitAlong(model::ConvexHull(pts), mid, -delta / dist);
  if (!(back > 0)) return w.transfer_time;
  constexpr double kPeakSpeed = 15.0 / 8.0;  // Smooth's largest ds/du
  // At most kMaxStretch x transfer_time: a midpoint near the support's edge
  // (back -> 0) asks a move the CoP cannot drive at any pace.
  constexpr double kMaxStretch = 3.0;
  return std::clamp(kPeakSpeed * dist / (omega * w.transfer_cop_reach * back), w.transfer_time,
                    kMaxStretch * w.transfer_time);
}

void Planner::EnterHalt(const PlannerInput& in) {
  toe_off_at_.fill(kNever);
  BeginLean(0, in.time);
  Latch(in);
  if (setting_down_ >= 0) SetDown(in.time);  // that foot is in the air: not support yet
  // ICP to the centre of the support polygon (its contact points).
  Vector3d centre = Vector3d::Zero();
  int n = 0;
  for (int f = 0; f < 2; ++f) {
    if (ref_.feet[f].constraint == FootConstraint::kFree) continue;
    for (int c = 0; c < (toes_only_[f] ? 2 : 4); ++c, ++n) centre += ref_.feet[f].X_d.Apply(contact_in_sole_[f][c]);
  }
  icp_from_ = ref_.icp_d;
  icp_to_ = Flat(centre / n);
  ref_.pcmp_nominal = icp_to_;
  icp_move_time_ = cfg_.walking.transfer_time;
  phase_start_ = in.time;
}

// The foot taken over in the air, straight down from where it was at a
// constant speed (its orientation held) until it touches.
void Planner::SetDown(double time) {
  FootReference& r = ref_.feet[setting_down_];
  const double t = std::min(time - set_down_start_, kSetDownDepth / kSetDownSpeed);
  r.constraint = FootConstraint::kFree;
  r.X_d = set_down_from_;
  r.X_d.p.z() -= kSetDownSpeed * t;
  r.V_d.setZero();
  if (t < kSetDownDepth / kSetDownSpeed) r.V_d(5) = -kSetDownSpeed;
  r.A_ff.setZero();
}

// Taken over in single support on stairs: the step in progress is finished
// onto the stair footstep ahead of the stance toe, and the walk ends there
// (a one-step walk, begun in single support). False: no such footstep for
// the swing foot (the foot is then set down where it is).
bool Planner::FinishStepTakenOver(const PlannerInput& in) {
  const int swing = setting_down_, stance = 1 - swing;
  // The plan from the stance toe: the swing foot counted behind it (it may be past its target already).
  PlannerInput from = in;
  from.feet[swing].p.x() -= (ToeCentre(swing, in.feet[swing]) - ToeCentre(stance, in.feet[stance])).x() + kPassesToe;
  PlanWalk(from);
  if (steps_.empty() || steps_.front().foot != swing) {
    steps_.clear();
    height_ = HeightTrajectory();
    return false;
  }
  // The measured ICP with the flight's omega0 (the pendulum on the pitch line), now that the plan has it.
  ref_.icp_d = Flat(in.com + in.com_velocity / OmegaOn(stance));
  // What is left of the swing: the ICP diverges from the nominal pseudo-CMP,
  // so its distance from it now against at the single-support waypoint
  // tells how long ago single support began. (A whole swing from here landed
  // 60 ms late, the ICP past the leading toe line, and the halt fell.)
  Vector3d pcmp;
  const Vector3d start = SingleSupportWaypoint(stance, touchdown_icp_.at(0), &pcmp);
  const double ratio = Flat(ref_.icp_d - pcmp).norm() / std::max(1e-3, Flat(start - pcmp).norm());
  const double gone = std::log(std::max(1.0, ratio)) / OmegaOn(stance);
  cfg_.walking.swing_time = std::max(kTakeOverSwingMin, cfg_.walking.swing_time - gone);
  sm_.emplace(1, cfg_.walking.swing_time, cfg_.walking.orbital_energy_limit, swing);
  sm_->TakeOverInSingleSupport();
  ref_.state = WalkingState::kSingleSupport;
  setting_down_ = -1;
  // A toe-line stance foot goes on to trailing_pitch as the CoM reaches the target's toe (EnterTransfer's blend,
  // from where it is now).
  if (toes_only_[stance]) BeginPitchBlend(stance, Pitch(in.feet[stance].R), in.com, steps_.front().toe);
  StanceFoot(stance, pitch_from_[stance]);
  EnterSingleSupport(in);
  return true;
}

void Planner::EnterTransfer(const PlannerInput& in) {
  const int swing = sm_->swing_foot(), stance = 1 - swing;
  const int j = sm_->steps_completed();
  if (static_cast<size_t>(j) >= FlightSteps()) BeginLean(0, in.time);  // the flight's last stair has landed
  if (j > 0 && adjusting_) {
    // The step was adjusted: the footstep is where the swing aimed, and on
    // flat ground the rest of the walk moves with it.
    const Vector3d d(adjust_.x(), adjust_.y(), 0);
    for (size_t k = static_cast<size_t>(j - 1); k < (cfg_.walking.stairs ? static_cast<size_t>(j) : steps_.size());
         ++k) {
      steps_[k].sole += d;
      steps_[k].toe += d;
      if (k >= static_cast<size_t>(j)) touchdown_icp_[k] += d;
    }
    adjusting_ = false;
    adjust_.setZero();
  }
  if (j > 0) {
    // The foot that just landed: its target pose is kept as the reference
    // (position unused by the stance constraints; the touchdown error is measured against it).
    const Footstep& landed = steps_[static_cast<size_t>(j - 1)];
    toes_only_[stance] = landed.toes_only;
    stance_[stance].p = landed.sole;
    stance_[stance].R = YawPitch(landed.yaw, 0);
    // A toe-line foot starts from the pitch it landed with and reaches
    // trailing_pitch as the CoM reaches the next footstep's toe (its lift-off).
    const Vector3d next_toe = static_cast<size_t>(j) < steps_.size() ? steps_[static_cast<size_t>(j)].toe : landed.toe;
    BeginPitchBlend(stance, cfg_.walking.swing_pitch, in.com, next_toe);
    StanceFoot(stance, pitch_from_[stance]);
  }
  // Toe-off: stepping up stairs, a trailing foot below the leading one rises
  // onto its toes in transfer (a flat foot on the ground or the lower step
  // cannot follow the hip up the flight), its pitch blending from where it
  // is to trailing_pitch.
  const bool step_up = static_cast<size_t>(j) < steps_.size() && steps_[static_cast<size_t>(j)].toes_only &&
                       ToeCentre(stance, stance_[stance]).z() > in.feet[swing].Apply(toe_in_sole_[swing]).z() + kStepUp;
  // The heel lifts once the CoM has covered toe_off_fraction of the way from
  // where it is to the leading toe: until then the flat foot's heel widens
  // the double-support polygon backwards. The leading foot never rises.
  toe_off_at_[stance] = kNever;
  toe_off_at_[swing] = kNever;
  if (step_up && !toes_only_[swing]) {
    const Vector3d forward = Flat(stance_[swing].R.col(0)).normalized(), toe = ToeCentre(swing, stance_[swing]);
    const double s_now = (in.com - toe).dot(forward), s_lead = (ToeCentre(stance, stance_[stance]) - toe).dot(forward);
    toe_off_at_[swing] = s_now + cfg_.walking.toe_off_fraction * (s_lead - s_now);
  } else if (!toes_only_[swing] && cfg_.walking.toe_off_at_reach) {
    // Elsewhere (flat ground, a step down) only once the leg would stretch
    // past stance_knee_min (the reach test in StancePitch alone): held flat,
    // a 0.35 m step's trailing knee straightened at 17 rad/s near its
    // singularity late in transfer, and the heel slammed down at lift-off.
    toe_off_at_[swing] = kFar;
  }
  StancePitch(in);
  icp_from_ = ref_.icp_d;
  icp_move_time_ = cfg_.walking.transfer_time;
  transfer_ping_pong_ = false;
  if (static_cast<size_t>(j) < steps_.size()) {
    icp_to_ = SingleSupportWaypoint(stance, touchdown_icp_[static_cast<size_t>(j)], &ref_.pcmp_nominal);
    if (j == 0) icp_move_time_ = FeasibleMoveTime(in, icp_from_, icp_to_, OmegaOn(stance));  // from standing
    // On the toes: the ICP diverges from the leading toe to the waypoint (see PlanTouchdownIcp).
    const Eigen::Vector2d r = ref_.icp_d.head<2>(), W = icp_to_.head<2>(), c = ref_.pcmp_nominal.head<2>();
    // Only from an ICP already past that toe toward the waypoint and with a
    // divergence time near the nominal transfer (an early touchdown leaves
    // the ICP behind the toe: then the smooth move).
    const double T = cfg_.walking.transfer_time;
    // "Past" along the walk: an ICP level with the toe but off to its side is
    // still to be carried over it by the CoP between the feet.
    const Eigen::Vector2d fwd = Flat(stance_[stance].R.col(0)).normalized().head<2>();
    if (toes_only_[stance] && (r - c).dot(fwd) > 1e-3 && (W - c).dot(fwd) > (r - c).dot(fwd) &&
        (W - c).norm() > (r - c).norm() + 1e-4) {
      IcpPingPong pp = IcpPingPong::Make(r, W, c, OmegaOn(stance));
      if (pp.t_f >= 0.5 * T && pp.t_f <= 2 * T) {
        pp.diverge_past_end = true;
        transfer_icp_ = pp;
        transfer_ping_pong_ = true;
      }
    }
  }
  phase_start_ = in.time;
}

void Planner::EnterSingleSupport(const PlannerInput& in) {
  const WalkingConfig& w = cfg_.walking;
  const int swing = sm_->swing_foot(), stance = 1 - swing;
  const Footstep& target = steps_.at(static_cast<size_t>(sm_->steps_completed()));
  const Vector3d p0 = in.feet[swing].p;
  adjusting_ = false;
  adjust_.setZero();
  // The sole's target: a foot landing on its toes with swing_pitch puts its
  // toe points on the footstep's toe line, which leaves its contact spheres
  // ToeRise (1.2 mm at 0.5 rad) into the tread at the end of the swing: the
  // foot is in contact and loaded before the swing time runs out. (Aimed at
  // the pose it rests in once landed, RestingOnToes, the foot meets the
  // tread only at the swing's end, unloaded, and stairs_steep falls at its
  // second step.) A flat footstep lands flat (the closing step onto a
  // stair's top landing).
  const Transform X1 = target.toes_only ? OnToes(swing, target.yaw, target.toe, w.swing_pitch)
                                        : Transform{YawPitch(target.yaw, 0), target.sole};
  const Eigen::Matrix3d& R1 = X1.R;
  const Vector3d& p1 = X1.p;
  swing_R0_ = in.feet[swing].R;
  swing_rotation_ = model::LogSO3(R1 * swing_R0_.transpose());
  std::vector<SwingTrajectory::Waypoint> waypoints;
  const Vector3d toe0 = in.feet[swing].Apply(toe_in_sole_[swing]);
  const bool flat_step_up = !target.toes_only && target.toe.z() > toe0.z() + kStepUp;
  swing_turn_time_ = w.swing_time;
  set_down_.reset();
  if (!target.toes_only && !flat_step_up) {
    Vector3d way = 0.5 * (p0 + p1);
    way.z() = std::max(p0.z(), p1.z()) + w.swing_clearance;
    if (w.swing_waypoint_back > 0) way.x() = std::max(p0.x(), p1.x() - w.swing_waypoint_back);
    waypoints = {{0.5, way}};
  } else {
    // Onto a step: waypoints for the toe, the sole following with the
    // orientation of that moment. The last is swing_clearance above the
    // higher of the lift-off and target heights and swing_waypoint_back
    // behind the target toe; a step edge in between (step-over-step on
    // stairs) gets one more, the toe swing_clearance above that edge
    // before it reaches it: lift, then reach. A flat footstep a step up
    // (the closing step onto the top landing) takes the same path.
    // The highest step edge strictly between lift-off and the target's
    // riser (a toes-only target) or its heel (a flat one: the edge of the
    // step it lands on counts), if the toe must climb over it.
    double edge_x = 0, edge_z = -kFar;
    if (w.stairs) {
      const StairsGeometry& g = w.stairs_geometry;
      const double before_x =
          target.toes_only ? target.toe.x() - w.toe_margin : target.sole.x() + contact_in_sole_[swing][2].x();
      for (int k = 1; k <= g.count; ++k) {
        const double x = g.start_x + (k - 1) * g.tread;
        if (x > toe0.x() + 1e-3 && x < before_x - 1e-3 && k * g.rise > edge_z) {
          edge_x = x;
          edge_z = k * g.rise;
        }
      }
    }
    const bool over_edge = edge_z > toe0.z() + 1e-3 && edge_z < target.toe.z() + (target.toes_only ? 0.0 : 1e-3);
    // A flat target turns flat by the last waypoint and comes down level
    // (turning on the way down, its toes landed first, ahead of and above
    // the footstep); a toes-only one turns all the way.
    const double last_fraction = over_edge ? 2.0 / 3 : 0.5;
    swing_turn_time_ = (target.toes_only ? 1.0 : last_fraction) * w.swing_time;
    auto sole_at = [&](double fraction, const Vector3d& toe) {
      const double turned = Smooth(fraction * w.swing_time / swing_turn_time_).s;
      return Vector3d(toe - model::ExpSO3(turned * swing_rotation_) * swing_R0_ * toe_in_sole_[swing]);
    };
    auto toe_at = [&](double fraction, double x, double z) {
      Vector3d p = toe0 + fraction * (target.toe - toe0);
      p.x() = x;
      p.z() = z;
      return p;
    };
    const double top = std::max(toe0.z(), target.toe.z()) + w.swing_clearance;
    // A flat target's toes come down from above their footstep (the heel
    // last), a toes-only target's from behind its nosing.
    const double last_x = std::max(toe0.x(), target.toe.x() - (target.toes_only ? w.swing_waypoint_back : 0.0));
    const Vector3d last = sole_at(last_fraction, toe_at(last_fraction, last_x, top));
    if (over_edge) {
      constexpr double kBefore = 0.03;  // m: the toe is above the edge this far before it
      waypoints = {{1.0 / 3, sole_at(1.0 / 3, toe_at(1.0 / 3, std::max(toe0.x(), edge_x - kBefore),
                                                     edge_z + w.swing_clearance))}};
    }
    if (target.toes_only) {
      waypoints.push_back({last_fraction, last});
    } else {
      // A flat one stops there, level above its footstep, and is set down
      // in the rest of the swing: one polynomial through a waypoint that
      // near the end overshoots it on the way down (the sole reached the
      // landing early, toes first and 1-2 cm ahead).
      const double T_reach = last_fraction * w.swing_time;
      for (auto& p : waypoints) p.fraction /= last_fraction;
      if (waypoints.empty())
        waypoints = {{0.5, Vector3d(0.5 * (p0.x() + last.x()), 0.5 * (p0.y() + last.y()), last.z())}};
      swing_.emplace(p0, waypoints, last, T_reach);
      set_down_.emplace(last, 0.5 * (last + p1), p1, w.swing_time - T_reach);
    }
  }
  if (!set_down_) swing_.emplace(p0, waypoints, p1, w.swing_time);
  // Ping-pong (32) from the ICP reference now to the planned touchdown ICP
  // (the paper's: the centre of the target's front edge).
  Vector3d pcmp;
  const Vector3d r_touchdown = touchdown_icp_.at(static_cast<size_t>(sm_->steps_completed()));
  SingleSupportWaypoint(stance, r_touchdown, &pcmp);
  // The ICP reference stays continuous; when it sits (almost) on the nominal
  // pseudo-CMP or not between it and the target, the pseudo-CMP moves 1 cm
  // behind it along the path, so t_f stays finite.
  const Eigen::Vector2d r_j = ref_.icp_d.head<2>(), r_j1 = r_touchdown.head<2>();
  Eigen::Vector2d c = pcmp.head<2>();
  if ((r_j - c).norm() < 0.01 || (r_j1 - c).norm() <= (r_j - c).norm() + 1e-3) {
    c = r_j - 0.01 * (r_j1 - r_j).normalized();
  }
  ping_pong_ = IcpPingPong::Make(r_j, r_j1, c, OmegaOn(stance));
  ping_pong_.diverge_past_end = toes_only_[stance];
  ref_.pcmp_nominal = Vector3d(c.x(), c.y(), 0);
  phase_start_ = in.time;
}

// Step adjustment (WalkingConfig::step_adjustment): the swing target's
// offset from the ICP error predicted at touchdown, beyond what the CoP in
// the stance foot can still remove, and the swing's offset path to it.
void Planner::AdjustStep(const PlannerInput& in, double tau) {
  const WalkingConfig& w = cfg_.walking;
  const double T_left = w.swing_time - tau;
  if (!w.step_adjustment || T_left < w.step_adjust_freeze) return;
  const int swing = sm_->swing_foot(), stance = 1 - swing;
  const Footstep& target = steps_.at(static_cast<size_t>(sm_->steps_completed()));
  const double omega = OmegaOn(stance), grow = std::exp(omega * T_left);
  const Eigen::Vector2d xi = (in.com + in.com_velocity / omega).head<2>();
  const Eigen::Vector2d e = grow * (xi - ping_pong_.Position(tau));  // at touchdown, the CoP at the pseudo-CMP
  const Eigen::Vector2d fwd = Flat(stance_[stance].R.col(0)).normalized().head<2>(), left(-fwd.y(), fwd.x());
  // The stance foot's support about the nominal pseudo-CMP (a toe-line foot: its toes).
  double lo_a = 0, hi_a = 0, lo_c = 0, hi_c = 0;
  for (int c = 0; c < (toes_only_[stance] ? 2 : 4); ++c) {
    const Eigen::Vector2d d = ref_.feet[stance].X_d.Apply(contact_in_sole_[stance][static_cast<size_t>(c)]).head<2>() -
                              ref_.pcmp_nominal.head<2>();
    lo_a = std::min(lo_a, d.dot(fwd));
    hi_a = std::max(hi_a, d.dot(fwd));
    lo_c = std::min(lo_c, d.dot(left));
    hi_c = std::max(hi_c, d.dot(left));
  }
  // A CoP u off the pseudo-CMP removes u (exp(omega0 T_left) - 1) of it by touchdown.
  const double cop = w.step_adjust_cop_fraction * (grow - 1);
  auto beyond = [](double x, double lo, double hi) { return x > hi ? x - hi : (x < lo ? x - lo : 0.0); };
  double along =
      std::clamp(beyond(e.dot(fwd), cop * lo_a, cop * hi_a), -w.step_adjust_max_along, w.step_adjust_max_along);
  double across = beyond(e.dot(left), cop * lo_c, cop * hi_c);
  const double outward = (target.sole - stance_[stance].p).head<2>().dot(left) >= 0 ? 1.0 : -1.0;
  across = outward * std::clamp(outward * across, -w.step_adjust_max_inward, w.step_adjust_max_outward);
  // Not along a toe-line stance: it has no sagittal CoP margin, so every
  // climb's few mm of error there (predicted up to 68 mm at touchdown on
  // the paper's stairs, worked off by the centroidal moment) moved its
  // steps, which cost stairs_paper its ICP bound (2.51 mm against 2.5); and
  // the 80 N sagittal pushes on the stairs fell with it as without it.
  if (toes_only_[stance]) along = 0;
  if (w.stairs && target.toes_only) {
    // On its tread: not behind the planned toe (toe_margin past the nosing), short of the next riser.
    along = std::clamp(along, 0.0, std::max(0.0, w.stairs_geometry.tread - w.toe_margin - w.step_adjust_tread_margin));
  }
  const Eigen::Vector2d offset = along * fwd + across * left;
  if (!adjusting_ && offset.isZero()) return;
  if ((offset - adjust_).norm() < 1e-4) return;
  // Re-plan the offset path from where it is now to the new offset at the swing's end.
  for (int i = 0; i < 2; ++i) {
    double o = 0, v = 0, a = 0;
    if (adjusting_) {
      const Quintic& q = adjust_path_[static_cast<size_t>(i)];
      o = q.F(tau);
      v = q.dF(tau);
      a = q.ddF(tau);
    }
    adjust_path_[static_cast<size_t>(i)] = Quintic::Fit(tau, w.swing_time, o, v, a, offset(i), 0, 0);
  }
  adjust_ = offset;
  adjusting_ = true;
}

// The single support's phase: time since lift-off, unless step timing
// (WalkingConfig::step_timing) is on and the stance stands on its toes.
// There the CoP has no sagittal room, so an ICP ahead of its reference
// (a CoP that is not where the model puts it, a push) cannot be brought
// back by the CoP: the step comes sooner instead; and one far behind it (a
// push back) is waited for rather than brought back by the CMP offset,
// whose angular momentum would pitch the pelvis back. The phase at which the
// reference, diverging from the nominal pseudo-CMP c, would be where the
// measured ICP is along the walk,
//   phi = ln(((xi - c) . fwd) / ((r_j - c) . fwd)) / omega0,
// pulls the phase (rate 1 + step_timing_gain (phi - phase), within the rate
// limits), and the swing, its touchdown and the ICP reference follow it.
void Planner::AdvancePhase(const PlannerInput& in) {
  const WalkingConfig& w = cfg_.walking;
  if (phase_epoch_ != phase_start_) {
    phase_epoch_ = phase_start_;
    phase_ahead_ = 0;
    phase_waiting_ = false;
    phase_ = in.time - phase_start_;
    phase_rate_ = 1;
    phase_time_ = in.time;
    return;
  }
  const double dt = in.time - phase_time_;
  phase_time_ = in.time;
  double rate = 1;
  const int stance = 1 - sm_->swing_foot();
  if (w.step_timing && toes_only_[stance]) {
    const double omega = ping_pong_.omega0;
    const Eigen::Vector2d fwd = Flat(stance_[stance].R.col(0)).normalized().head<2>();
    const Eigen::Vector2d c = ref_.pcmp_nominal.head<2>(), xi = (in.com + in.com_velocity / omega).head<2>();
    const double a0 = (ping_pong_.r_j - c).dot(fwd), a = (xi - c).dot(fwd);
    constexpr double kMin = 1e-3;  // m: ahead of the pseudo-CMP, or the phase says nothing
    if (a0 > kMin && a > kMin) {
      const double phi = std::log(a / a0) / omega;
      // Ahead of its reference the phase follows the ICP at once; behind it
      // the step waits only for an ICP that lags it by more than
      // step_timing_wait_lag along the walk, and then until the ICP has
      // caught up (early in a single support the ICP is a centimetre or two
      // ahead of c and every climb has a few mm of transient there: followed
      // both ways, those slow steps down and they land short).
      const double lead = phi - phase_, lag = a0 * std::exp(omega * phase_) - a;
      phase_waiting_ = lag > w.step_timing_wait_lag || (phase_waiting_ && lead < 0);
      const double pull = lead >= 0 || phase_waiting_ ? lead : 0.0;
      rate = std::clamp(1 + w.step_timing_gain * pull, w.step_timing_rate_min, w.step_timing_rate_max);
    }
  }
  phase_rate_ = rate;
  phase_ahead_ += (rate - 1) * dt;  // the phase is the time since lift-off plus what it has gained
  phase_ = in.time - phase_start_ + phase_ahead_;
}

void Planner::FollowIcp(const IcpPingPong& p, double t) {
  const Eigen::Vector2d r = p.Position(t), v = p.Velocity(t);
  ref_.icp_d = Vector3d(r.x(), r.y(), 0);
  ref_.icp_velocity_d = Vector3d(v.x(), v.y(), 0);
}

void Planner::BlendIcp(double t) {
  const double T = icp_move_time_;
  const Blend b = Smooth(t / T);
  ref_.icp_d = icp_from_ + b.s * (icp_to_ - icp_from_);
  ref_.icp_velocity_d = b.ds / T * (icp_to_ - icp_from_);
}

void Planner::UpdateHeight(const PlannerInput& in) {
  if (height_.constant_parts() == 0) return;  // standing before any walk: z_d stays
  const double x = in.com.x();
  ref_.z_d = height_.F(x);
  ref_.dz_dx = height_.dF(x);
  ref_.d2z_dx2 = height_.ddF(x);
}

const Reference& Planner::Update(const PlannerInput& in) {
  const WalkingConfig& w = cfg_.walking;
  if (!latched_) {
    // A robot standing still on both flat feet is stood up as at a first start (TakeOverMidWalk).
    if (take_over_ && in.foot_in_contact[0] && in.foot_in_contact[1] && in.com_velocity.norm() < kStandingStill &&
        !PitchedOntoToes(in.feet[0]) && !PitchedOntoToes(in.feet[1]))
      take_over_ = false;
    if (take_over_) {
      for (int f = 0; f < 2; ++f) toes_only_[f] = PitchedOntoToes(in.feet[f]);
      if (in.foot_in_contact[0] != in.foot_in_contact[1]) {
        setting_down_ = in.foot_in_contact[0] ? 1 : 0;
        set_down_from_ = in.feet[setting_down_];
        set_down_start_ = in.time;
      }
    }
    Latch(in);
    ref_.z_d = take_over_ ? in.com.z() : 0.5 * (in.feet[0].p.z() + in.feet[1].p.z()) + cfg_.com_height;
    ref_.icp_d = Vector3d::Zero();
    if (take_over_) {
      // The measured ICP, above the feet in contact (both if neither is).
      double z = 0;
      int n = 0;
      for (int f = 0; f < 2; ++f)
        if (f != setting_down_) z += in.feet[f].p.z(), ++n;
      const double omega = std::sqrt(-model_.gravity().z() / std::max(0.3, in.com.z() - z / n));
      ref_.icp_d = Flat(in.com + in.com_velocity / omega);
    }
    if (take_over_ && spine_pitch_ >= 0 && cfg_.walking.stairs && (toes_only_[0] || toes_only_[1])) {
      // On a stair: the flight's lean, as the planner before had it (PlanWalk), not upright at once.
      const double lean = FlightLean();
      ref_.q_u_d(spine_pitch_) = lean;
      lean_ = {lean, lean, in.time, 1.0};
    }
    // The scenario's stairs: their footsteps are fixed in the world, so a take-over can plan from them.
    const bool stair_plan = take_over_ && cfg_.walking.stairs && !custom_plan_;
    if (stair_plan && setting_down_ < 0 && (toes_only_[0] || toes_only_[1])) {
      // Halted on two stairs: z_d goes on following the flight's line as the
      // CoM settles between the toe lines (held where it was, it stood 12 cm
      // above the line once the CoM had moved back 5 cm, and the trailing
      // leg ran out of reach 1.3 s later). A start continues the climb.
      PlanWalk(in);
    }
    if (!(stair_plan && setting_down_ >= 0 && FinishStepTakenOver(in))) EnterHalt(in);
    if (!take_over_) {
      ref_.icp_d = icp_to_;  // start at the centre
      icp_from_ = icp_to_;
    }
    latched_ = true;
  }
  if (setting_down_ >= 0 && !sm_) {
    if (in.foot_in_contact[setting_down_] && in.time - set_down_start_ >= kSetDownMinTime) {
      // Landed: on its toes if it came down pitched; the halt now holds both feet where they are.
      toes_only_[setting_down_] = PitchedOntoToes(in.feet[setting_down_]);
      setting_down_ = -1;
      EnterHalt(in);
    } else {
      SetDown(in.time);
    }
  }
  TickInput tick;
  if (start_pending_ && ref_.state == WalkingState::kHalt) {
    PlanWalk(in);
    if (!steps_.empty()) {
      sm_.emplace(static_cast<int>(steps_.size()), w.swing_time, w.orbital_energy_limit, steps_.front().foot);
      tick.start = true;
    }
  }
  start_pending_ = false;
  tick.stop = stop_pending_;
  stop_pending_ = false;
  const double t = in.time - phase_start_;
  energy_ = 0;
  if (sm_) {
    const int swing = sm_->swing_foot(), stance = 1 - swing;
    const int j = sm_->steps_completed();
    if (ref_.state == WalkingState::kTransfer && static_cast<size_t>(j) < steps_.size()) {
      // Orbital energy (31) of the height trajectory ahead, about the pendulum's
      // pivot: the nominal pseudo-CMP on the stance foot (on a toes-only
      // stance the centre of the toe line, the paper's x_toe).
      const double x_toe = ref_.pcmp_nominal.x();
      const double z_toe = ToeCentre(stance, stance_[stance]).z();
      energy_ = height_.OrbitalEnergy(x_toe, z_toe, in.com.x(), in.com_velocity.x(), -model_.gravity().z());
      tick.orbital_energy = energy_;
      tick.past_pivot = in.com.x() > x_toe && in.com_velocity.x() >= 0;
      const Footstep& next = steps_[static_cast<size_t>(j)];
      const Vector3d stance_forward = Flat(stance_[stance].R.col(0)).normalized();
      tick.passes_stance_toe = (next.toe - ToeCentre(stance, stance_[stance])).dot(stance_forward) > kPassesToe;
      tick.stance_loaded = in.foot_in_contact[stance];
      // The gate waits at most icp_gate_wait past the transfer's nominal ICP
      // move, and not once the trailing leg is out of reach (its toes at
      // toe_pitch_max and the hip still climbing away).
      const double nominal = transfer_move_time();
      // On stairs never before the nominal move ends: until then the
      // reference is on its way to the single-support waypoint, and on a toe
      // line single support has no sagittal CoP to finish it (on flat ground
      // it has: there the switch may come earlier). A transfer diverging from
      // a toes-only leading foot keeps diverging while it waits: an ICP
      // behind it is caught up by the CoP between the toes. Nor for a step
      // that does not pass the stance toe (one beside it, as the last
      // closing step onto a stair's top landing): it has no orbital-energy
      // gate, and an ICP gate met at the start of the move, where the
      // reference still is, let it swing after 10 ms of transfer.
      const bool full_move = toes_only_[stance] || next.toes_only || !tick.passes_stance_toe;
      tick.icp_converged = (!full_move || t >= nominal) &&
                           (t >= nominal + w.icp_gate_wait || reach_exhausted_[swing] || IcpConverged(in, stance));
    }
    // A fall: the CoM far off its height, or the pelvis far off upright.
    const double height_error = std::abs(in.com.z() - ref_.z_d);
    const double tilt = std::acos(std::clamp(in.pelvis.R(2, 2), -1.0, 1.0));
    tick.fallen = height_error > w.fall_height_error || tilt > w.fall_pelvis_tilt;
    if (tick.fallen && fall_reason_.empty()) {  // the one time: a string may be built
      fall_reason_ = height_error > w.fall_height_error
                         ? "CoM height off z_d by " + std::to_string(height_error) + " m (limit " +
                               std::to_string(w.fall_height_error) + " m)"
                         : "pelvis tilted " + std::to_string(tilt) + " rad from upright (limit " +
                               std::to_string(w.fall_pelvis_tilt) + " rad)";
    }
    if (ref_.state == WalkingState::kSingleSupport) {
      AdvancePhase(in);
      tick.swing_elapsed = phase_;
      tick.swing_touchdown = in.foot_in_contact[swing] && phase_ >= w.touchdown_min_fraction * w.swing_time;
    }
    if (sm_->Step(tick)) {
      ref_.state = sm_->state();
      if (ref_.state == WalkingState::kHalt || ref_.state == WalkingState::kFallen)
        EnterHalt(in);  // fallen: the last reference stays a stand where the feet are (the controller damps)
      else if (ref_.state == WalkingState::kTransfer)
        EnterTransfer(in);
      else
        EnterSingleSupport(in);
    }
    ref_.steps_planned = static_cast<uint32_t>(steps_.size());
    ref_.steps_completed = static_cast<uint32_t>(sm_->steps_completed());
  }
  double tau = in.time - phase_start_;
  if (ref_.state == WalkingState::kSingleSupport) {
    // The swing and the ICP reference run on the step's phase (AdvancePhase):
    // its rate scales their velocities, its square their accelerations.
    if (phase_epoch_ != phase_start_) AdvancePhase(in);  // entered this tick
    tau = phase_;
    const double rate = phase_rate_, rate2 = rate * rate;
    const int swing = sm_->swing_foot();
    FootReference& r = ref_.feet[swing];
    r.constraint = FootConstraint::kFree;
    const double T_turn = swing_turn_time_;
    const Blend b = Smooth(tau / T_turn);
    const bool down = set_down_ && tau >= swing_->duration();
    const SwingTrajectory& path = down ? *set_down_ : *swing_;
    const double t_path = down ? tau - swing_->duration() : tau;
    r.X_d.p = path.Position(t_path);
    r.X_d.R = model::ExpSO3(b.s * swing_rotation_) * swing_R0_;
    r.V_d << rate * b.ds / T_turn * swing_rotation_, rate * path.Velocity(t_path);
    r.A_ff << rate2 * b.dds / (T_turn * T_turn) * swing_rotation_, rate2 * path.Acceleration(t_path);
    AdjustStep(in, tau);
    if (adjusting_) {
      for (int i = 0; i < 2; ++i) {
        const Quintic& q = adjust_path_[static_cast<size_t>(i)];
        const double u = std::min(tau, q.x1);
        r.X_d.p(i) += q.F(u);
        r.V_d(3 + i) += tau < q.x1 ? rate * q.dF(u) : 0.0;
        r.A_ff(3 + i) += tau < q.x1 ? rate2 * q.ddF(u) : 0.0;
      }
    }
    FollowIcp(ping_pong_, tau);
    ref_.icp_velocity_d *= rate;
    if (adjusting_) {
      // Sideways, the error handed to the step leaves the ICP reference: it
      // diverges from the same pseudo-CMP, offset so that it reaches the
      // moved footstep's touchdown ICP at the swing's end, and the
      // controller's CoP works on the rest only. (Left in the reference,
      // the controller's centroidal moment rolled the pelvis 0.4 rad after
      // a 150 N side push early in a swing until the trailing hip met its
      // roll limit, and the robot fell. Along the walk the controller keeps
      // the whole error, which its CoP and the torso's pitch work on beside
      // the longer step: shifted there too, 250 N forward fell where it
      // now walks on.)
      const double omega = OmegaOn(1 - swing), k = std::exp(-omega * std::max(0.0, w.swing_time - tau));
      const Eigen::Vector2d fwd = Flat(stance_[1 - swing].R.col(0)).normalized().head<2>();
      const Eigen::Vector2d shift = adjust_ - adjust_.dot(fwd) * fwd;
      ref_.icp_d.head<2>() += k * shift;
      if (tau < w.swing_time) ref_.icp_velocity_d.head<2>() += rate * omega * k * shift;
    }
  } else if (ref_.state == WalkingState::kTransfer && transfer_ping_pong_) {
    FollowIcp(transfer_icp_, tau);
  } else {
    BlendIcp(tau);
  }
  StancePitch(in);
  UpdateHeight(in);
  UpdateLean(in.time);
  return ref_;
}

}  // namespace toehold::planner
