#include "toehold/services/stack_steps.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "toehold/services/stack_messages.hpp"
#include "toehold/services/wire_conversions.hpp"

namespace toehold::services {

namespace {
constexpr size_t kMaxPendingOperatorCommands = 16;
constexpr double kMaxSwingTime = 5.0;  // s, an operator plan's longest swing
// An operator plan's footstep from the sole standing while it swings: twice
// the longest step a scenario may ask for (walking.step_length, step_width
// 0.6 m), and a rise above the steepest staircase's (0.35 m).
constexpr double kMaxStepReach = 1.2;  // m, horizontal
constexpr double kMaxStepRise = 0.6;   // m, up or down
constexpr int64_t kProgressPeriodNs = 500'000'000;
constexpr const char* kWalkingStateNames[] = {"halt", "transfer", "single support", "fallen"};
// toehold_msg_OperatorAction's names, in the IDL's order.
constexpr const char* kOperatorActionNames[] = {"none", "start", "stop", "footstep plan", "resume"};
constexpr int kOperatorActionCount = static_cast<int>(std::size(kOperatorActionNames));
static_assert(toehold_msg_OPERATOR_RESUME == kOperatorActionCount - 1);

double Seconds(int64_t ns) { return 1e-9 * static_cast<double>(ns); }
}  // namespace

// ---------------------------------------------------------------- estimator

EstimatorStep::EstimatorStep(const model::Model& model, const estimator::EstimatorConfig& config, int frozen_limit,
                             bool lockstep)
    : model_(model), est_(model, config), frozen_limit_(frozen_limit), gate_(TickGate::For(lockstep)) {}

bool EstimatorStep::AnchorWorld(const toehold_msg_PlannerReference& ref) {
  std::array<model::Transform, 2> soles;
  std::array<bool, 2> supporting{};
  for (size_t f = 0; f < 2; ++f) {
    model::Transform& sole = soles[f] = wire::Get(ref.feet[f].pose);
    supporting[f] = ref.feet[f].constraint != toehold_msg_FOOT_FREE && sole.p.allFinite() && sole.R.allFinite();
  }
  if (!supporting[0] && !supporting[1]) return false;
  est_.SetWorldAnchor(soles, supporting);
  return true;
}

StepOutcome EstimatorStep::Process(const toehold_msg_RobotState& s) {
  const TickGate::Verdict verdict = gate_.Check(s.header.tick);
  if (verdict == TickGate::Verdict::kJump && !gate_.ConfirmJump(s.header.tick)) {
    refused_.Report(gate_.JumpReason(s.header.tick));
    return StepOutcome::kNone;  // nothing goes out: downstream gates stay where they are
  }
  if (verdict == TickGate::Verdict::kRepeat) return StepOutcome::kRepeat;  // the robot re-sent this tick: so do we
  if (verdict == TickGate::Verdict::kStale) {
    refused_.Report(gate_.StaleReason(s.header.tick));
    return StepOutcome::kNone;
  }
  std::string why;
  if (s.joint_name_hash != model_.joint_name_hash()) {
    why = "joint-name hash: expected " + std::to_string(model_.joint_name_hash()) + ", got " +
          std::to_string(s.joint_name_hash) + " (the robot's joint list differs from the URDF)";
  }
  // Frozen sensor: positions that do not change while the velocities say
  // they should (a robot truly at rest reports zero velocity).
  double speed = 0;
  for (double x : s.qd) speed = std::max(speed, std::abs(x));
  if (why.empty() && gate_.have() && speed > 1e-6 && std::memcmp(s.q, last_valid_.q, sizeof s.q) == 0) {
    if (++identical_ >= frozen_limit_) {
      why = "joint positions unchanged for " + std::to_string(identical_) + " ticks while velocities reach " +
            std::to_string(speed) + " rad/s (frozen sensor)";
    }
  } else if (std::all_of(std::begin(s.q), std::end(s.q), [](double x) { return std::isfinite(x); })) {
    // A sample with non-finite positions (refused below) neither ends a
    // frozen stretch nor starts one: a NaN every 50 ticks had let 20 frozen
    // samples of every 50 through.
    identical_ = 0;
  }
  if (why.empty()) {
    FromMessage(s, input_);
    if (!est_.Update(input_)) why = est_.why();
  }
  std::memset(&out_, 0, sizeof out_);
  if (why.empty()) {
    ToMessage(est_.output(), out_);
    if (const std::string bad = CheckFinite(out_); !bad.empty()) {
      // Never sent as valid (readings within the estimator's limits should not
      // give one); the filter starts over from the next loaded tick.
      why = "estimate: " + bad + " (the estimator starts over)";
      est_.Reset();
      std::memset(&out_, 0, sizeof out_);
    }
  }
  if (!why.empty()) {
    refused_.Report(why);
    out_.valid = false;
  }
  out_.header = s.header;
  out_.header.seq = ++seq_;
  gate_.Accept(s.header.tick);
  if (why.empty()) last_valid_ = s;  // the frozen check compares with the last sample that passed every check
  return StepOutcome::kPublish;
}

// ---------------------------------------------------------------- planner

std::vector<toehold_msg_OperatorCommand> MakeOperatorCommands(const FootstepPlan* plan, double start_at, double stop_at,
                                                              bool resume) {
  std::vector<toehold_msg_OperatorCommand> commands;
  auto add = [&](toehold_msg_OperatorAction action, double at) {
    toehold_msg_OperatorCommand c{};
    c.action = action;
    c.header.stamp_ns = static_cast<int64_t>(std::llround(at * 1e9));
    c.header.seq = commands.size() + 1;
    commands.push_back(c);
  };
  if (resume) add(toehold_msg_OPERATOR_RESUME, 0);
  if (plan) {
    if (plan->steps.size() > kMaxFootsteps) {
      throw std::invalid_argument("footstep plan: expected <= " + std::to_string(kMaxFootsteps) + " steps, got " +
                                  std::to_string(plan->steps.size()));
    }
    add(toehold_msg_OPERATOR_FOOTSTEP_PLAN, 0);
    toehold_msg_OperatorCommand& c = commands.back();
    c.footstep_count = static_cast<uint32_t>(plan->steps.size());
    c.swing_time = plan->swing_time;
    for (size_t i = 0; i < plan->steps.size(); ++i) {
      const planner::Footstep& f = plan->steps[i];
      model::Transform X;
      X.R = Eigen::AngleAxisd(f.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      X.p = f.sole;
      c.footsteps[i].side = f.foot == 0 ? toehold_msg_SUPPORT_LEFT : toehold_msg_SUPPORT_RIGHT;
      wire::Put(X, c.footsteps[i].pose);
    }
  }
  if (start_at >= 0) add(toehold_msg_OPERATOR_START, start_at);
  if (stop_at >= 0) add(toehold_msg_OPERATOR_STOP, stop_at);
  return commands;
}

std::string ReadFootstepPlan(const toehold_msg_OperatorCommand& op, std::vector<planner::Footstep>& plan,
                             const std::array<model::Transform, 2>* feet) {
  if (op.footstep_count > kMaxFootsteps) {
    return "footstep_count: expected <= " + std::to_string(kMaxFootsteps) + ", got " +
           std::to_string(op.footstep_count);
  }
  for (uint32_t i = 0; i < op.footstep_count; ++i) {
    const toehold_msg_Footstep& f = op.footsteps[i];
    if (f.side != toehold_msg_SUPPORT_LEFT && f.side != toehold_msg_SUPPORT_RIGHT) {
      return "footsteps[" + std::to_string(i) + "].side: expected SUPPORT_LEFT or SUPPORT_RIGHT, got " +
             std::to_string(f.side);
    }
    const model::Transform X = wire::Get(f.pose);
    if (!X.p.allFinite() || !X.R.allFinite())
      return "footsteps[" + std::to_string(i) + "].pose: expected finite, got NaN or inf";
    planner::Footstep step;
    step.foot = f.side == toehold_msg_SUPPORT_LEFT ? 0 : 1;
    step.sole = X.p;
    if (!plan.empty() && plan.back().foot == step.foot) {
      return "footsteps[" + std::to_string(i) + "].side: expected the other foot than the step before, got the same";
    }
    const model::Vector3d* stance = !plan.empty() ? &plan.back().sole : feet ? &(*feet)[1 - step.foot].p : nullptr;
    if (stance) {
      const model::Vector3d d = step.sole - *stance;
      if (d.head<2>().norm() > kMaxStepReach || std::abs(d.z()) > kMaxStepRise) {
        return fmt::format(
            "footsteps[{}].pose: expected within {:g} m across and {:g} m up or down of the {}, got ({:g}, {:g}, "
            "{:g}) m away",
            i, kMaxStepReach, kMaxStepRise, plan.empty() ? "other foot's sole" : "step before", d.x(), d.y(), d.z());
      }
    }
    step.yaw = model::Yaw(X.R);
    plan.push_back(step);
  }
  if (!(op.swing_time >= 0) || op.swing_time > kMaxSwingTime) {
    return "swing_time: expected 0 (keep) or (0, " + std::to_string(kMaxSwingTime) + "] s, got " +
           std::to_string(op.swing_time);
  }
  return {};
}

PlannerStep::PlannerStep(const model::Model& model, const planner::PlannerConfig& config, bool lockstep)
    : config_(config), planner_(model, config), gate_(TickGate::For(lockstep)) {
  pending_.reserve(kMaxPendingOperatorCommands);
}

void PlannerStep::Offer(const toehold_msg_OperatorCommand& op, int64_t written_ns) {
  // No de-duplication by seq: DDS delivers each sample once per reader, and a
  // late joiner may get the writer's history after a live sample.
  // A resume is the robot seam's (RobotService), not the planner's.
  if (op.action == toehold_msg_OPERATOR_NONE || op.action == toehold_msg_OPERATOR_RESUME) return;
  std::string why;
  if (op.header.stamp_ns < 0) {
    why = "stamp_ns: expected >= 0 (0 = now), got " + std::to_string(op.header.stamp_ns);
  } else if (written_before_ns_ > 0 && written_ns < written_before_ns_) {
    why = fmt::format(
        "{} (seq {}) written {:.3f} s before this planner started again: its predecessor's, not replayed (send it "
        "again)",
        kOperatorActionNames[std::clamp(static_cast<int>(op.action), 0, kOperatorActionCount - 1)], op.header.seq,
        1e-9 * static_cast<double>(written_before_ns_ - written_ns));
  } else if (pending_.size() >= kMaxPendingOperatorCommands) {
    // Full: the soonest are kept, so that commands stamped far ahead (forged
    // or mistaken) cannot lock the operator out.
    if (op.header.stamp_ns >= pending_.back().header.stamp_ns) {
      why = "pending commands: expected < " + std::to_string(kMaxPendingOperatorCommands) + ", got " +
            std::to_string(pending_.size()) + " waiting for their time, all due before this one";
    } else {
      refused_.Report("operator command: the pending one due last (t = " +
                      std::to_string(Seconds(pending_.back().header.stamp_ns)) + " s) dropped for one due before it (" +
                      std::to_string(kMaxPendingOperatorCommands) + " wait already)");
      pending_.pop_back();
    }
  }
  if (!why.empty()) {
    refused_.Report("operator command: " + why);
    return;
  }
  spdlog::info("operator command {} (seq {}) received, effective at t = {:.3f} s", static_cast<int>(op.action),
               op.header.seq, Seconds(op.header.stamp_ns));
  pending_.insert(std::upper_bound(pending_.begin(), pending_.end(), op,
                                   [](const auto& a, const auto& b) { return a.header.stamp_ns < b.header.stamp_ns; }),
                  op);
}

void PlannerStep::Apply(const toehold_msg_OperatorCommand& c) {
  if (c.header.stamp_ns > 0 && c.header.stamp_ns < now_ns_) {
    spdlog::warn("operator command {} applied {:.3f} s late (stamped {:.3f} s)", static_cast<int>(c.action),
                 Seconds(now_ns_ - c.header.stamp_ns), Seconds(c.header.stamp_ns));
  }
  if (c.action == toehold_msg_OPERATOR_START) {
    spdlog::info("t = {:.3f} s: {}", Seconds(now_ns_), planner_.Start());
  } else if (c.action == toehold_msg_OPERATOR_STOP) {
    spdlog::info("t = {:.3f} s: {}", Seconds(now_ns_), planner_.Stop());
  } else if (c.action == toehold_msg_OPERATOR_FOOTSTEP_PLAN) {
    std::vector<planner::Footstep> plan;
    const std::string bad = ReadFootstepPlan(c, plan, have_plan_ ? &input_.feet : nullptr);
    if (!bad.empty()) {
      refused_.Report("footstep plan: " + bad);
      return;
    }
    spdlog::info("{}", planner_.SetFootsteps(std::move(plan), c.swing_time));
  }
}

StepOutcome PlannerStep::Process(const toehold_msg_EstimatorState& s) {
  state_changed_ = progress_due_ = false;
  const TickGate::Verdict verdict = gate_.Check(s.header.tick);
  if (verdict == TickGate::Verdict::kJump && !gate_.ConfirmJump(s.header.tick)) {
    refused_.Report("estimator_state " + gate_.JumpReason(s.header.tick));
    return StepOutcome::kNone;
  }
  if (verdict == TickGate::Verdict::kRepeat) return have_plan_ ? StepOutcome::kRepeat : StepOutcome::kNone;
  if (verdict == TickGate::Verdict::kStale) {
    refused_.Report("estimator_state " + gate_.StaleReason(s.header.tick));
    return StepOutcome::kNone;
  }
  gate_.Accept(s.header.tick);
  const std::string bad = s.valid ? CheckFinite(s) : "estimator marked it invalid";
  if (!bad.empty()) {
    refused_.Report("estimator_state: " + bad);
    if (!have_plan_) return StepOutcome::kNone;  // nothing to hold yet: the controller stays safe
  } else {
    now_ns_ = s.header.stamp_ns;
    size_t due = 0;
    while (due < pending_.size() && pending_[due].header.stamp_ns <= now_ns_) Apply(pending_[due++]);
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(due));
    FromMessage(s, input_);
    const planner::WalkingState before = planner_.state();
    ToMessage(planner_.Update(input_), out_);
    state_changed_ = planner_.state() != before;
    // Progress (deploy/run shows it as one line): at every state change and every 0.5 s.
    if (state_changed_ || now_ns_ >= next_progress_ns_) {
      progress_due_ = true;
      progress_ = std::string(kWalkingStateNames[static_cast<int>(planner_.state())]) + ", " +
                  std::to_string(out_.steps_completed) + "/" + std::to_string(out_.steps_planned) + " steps";
      if (planner_.fallen() && state_changed_) {
        spdlog::error("t = {:.3f} s: fall detected ({}): walking ended, the controller damps the joints",
                      Seconds(now_ns_), planner_.fall_reason());
      }
      spdlog::info("progress t = {:.3f} s: {}", Seconds(now_ns_), progress_);
      next_progress_ns_ = (now_ns_ / kProgressPeriodNs + 1) * kProgressPeriodNs;
    }
    have_plan_ = true;
  }
  out_.header = s.header;
  out_.header.seq = ++seq_;
  return StepOutcome::kPublish;
}

// ---------------------------------------------------------------- controller

ControllerStep::ControllerStep(const model::Model& model, const controller::Gains& gains, bool lockstep,
                               int max_reference_age)
    : ctrl_(model, gains),
      lockstep_(lockstep),
      max_reference_age_(max_reference_age),
      q_(model.NeutralConfiguration()),
      v_(Eigen::VectorXd::Zero(model.nv())),
      done_(TickGate::For(lockstep)) {}

void ControllerStep::OfferState(const toehold_msg_EstimatorState& s) {
  TickGate& gate = lockstep_ ? offered_ : done_;
  const TickGate::Verdict verdict = gate.Check(s.header.tick);
  if (verdict == TickGate::Verdict::kStale) {
    refused_.Report("estimator_state " + gate.StaleReason(s.header.tick));
    return;
  }
  if (verdict == TickGate::Verdict::kJump && !gate.ConfirmJump(s.header.tick)) {
    refused_.Report("estimator_state " + gate.JumpReason(s.header.tick));
    return;
  }
  states_.Put(s);
  if (lockstep_ && verdict == TickGate::Verdict::kNew) offered_.Accept(s.header.tick);
}

void ControllerStep::OfferReference(const toehold_msg_PlannerReference& r) { refs_.Put(r); }

void ControllerStep::Answer(const toehold_msg_EstimatorState& s, const toehold_msg_PlannerReference* r) {
  const auto t0 = std::chrono::steady_clock::now();
  std::memset(&cmd_, 0, sizeof cmd_);
  std::memset(&diag_, 0, sizeof diag_);
  const char* reason = nullptr;
  std::string detail;
  if (!s.valid) {
    reason = "the estimator marked this tick invalid";
  } else if (!r) {
    reason = "no planner_reference for this tick";
  } else if (r->state == toehold_msg_WALKING_FALLEN) {
    reason = "the planner detected a fall";  // a robot that is down is not balanced: its joints are damped
  } else if (!(detail = CheckFinite(s)).empty() || !(detail = CheckFinite(*r)).empty()) {
    reason = "non-finite input";
  } else {
    FromMessage(s, q_, v_);
    FromMessage(*r, ref_);
    if (!ctrl_.Compute(q_, v_, ref_)) {
      reason = ctrl_.diagnostics().reason;
    } else if (!ctrl_.tau().allFinite()) {
      reason = "non-finite torques";  // the robot refuses them: damping is this tick's answer
    }
  }
  const double compute_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  cmd_.header = s.header;
  cmd_.header.seq = ++seq_;
  cmd_.joint_name_hash = ctrl_.model().joint_name_hash();
  if (reason) {
    cmd_.mode = toehold_msg_COMMAND_DAMPING;
    cmd_.damping = ctrl_.gains().damping;
    safe_warning_.Report(std::string(reason) + (detail.empty() ? "" : ": " + detail));
    safe_reason_ = reason;
    was_safe_ = true;
  } else {
    cmd_.mode = toehold_msg_COMMAND_TORQUE;
    for (int j = 0; j < kNumJoints; ++j) cmd_.tau[j] = ctrl_.tau()(j);
    ToMessage(ctrl_.diagnostics(), diag_);
    safe_reason_ = "";
    was_safe_ = false;
  }
  diag_.header = cmd_.header;
  diag_.mode = cmd_.mode;
  diag_.compute_time_us = compute_us;  // the controller's own work, not DDS
  diag_.rejected_inputs = refused_.total();
  done_.Accept(s.header.tick);
}

bool ControllerStep::Next() {
  resent_ = false;
  // Drop what is older than the last tick answered.
  if (done_.have()) states_.EraseBefore(done_.last());
  if (states_.empty()) return false;
  if (lockstep_) {
    const toehold_msg_EstimatorState& s = states_.oldest();
    if (done_.Check(s.header.tick) == TickGate::Verdict::kRepeat) {  // the chain re-sent this tick: re-send our answer
      states_.PopOldest();
      resent_ = true;
      return true;
    }
    const toehold_msg_PlannerReference* r = refs_.Find(s.header.tick);
    if (s.valid && !r) return false;  // wait for the planner's tick k
    Answer(s, r);
    states_.PopOldest();
    return true;
  }
  // Realtime: the newest state with the newest reference that is recent enough.
  const toehold_msg_EstimatorState& s = states_.newest();
  const toehold_msg_PlannerReference* r = nullptr;
  if (!refs_.empty() && refs_.newest().header.tick + static_cast<uint64_t>(max_reference_age_) >= s.header.tick) {
    r = &refs_.newest();
  }
  const TickGate::Verdict verdict = done_.Check(s.header.tick);  // a kJump here was confirmed in OfferState
  const bool fresh = verdict == TickGate::Verdict::kNew || verdict == TickGate::Verdict::kJump;
  if (fresh) Answer(s, r);
  states_.clear();
  return fresh;
}

}  // namespace toehold::services
