// One service's work on one input sample, with no DDS: what toehold-estimator,
// toehold-planner and toehold-controller do between taking a sample and
// writing theirs, so that the service mains only move samples and
// toehold-sim runs the very same steps in one process.
//
// Each step owns its tick discipline (TickGate: a repeated tick is answered
// from the cached output, an older one is refused; in lockstep only the next
// tick is new), its input checks and its refusal count (what the service
// reports in service_status). A refusal is logged rate-limited with what was
// expected and what was got. A tick the gate refuses is never taken: a corrupt
// one must not make the source's later samples stale.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "toehold.h"
#include "toehold/controller/controller.hpp"
#include "toehold/estimator/estimator.hpp"
#include "toehold/planner/planner.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/scenario.hpp"
#include "toehold/services/tick.hpp"

namespace toehold::services {

// What a step's caller does after offering it one sample.
enum class StepOutcome {
  kPublish,  // a new output for this tick: write output()
  kRepeat,   // the input repeated the last tick: write output() again (unchanged)
  kNone,     // nothing to write (the sample was refused and counted, or nothing to say yet)
};

// robot_state -> estimator_state. A robot_state that cannot be trusted (wrong
// joint-name hash, frozen sensor, non-finite values, a refusal of the
// estimator) gives an estimator_state with valid = false for its tick, so the
// controller damps instead of the chain stalling; a stale tick, or in
// lockstep one past the next, gives nothing.
class EstimatorStep {
 public:
  EstimatorStep(const model::Model& model, const estimator::EstimatorConfig& config, int frozen_limit = 50,
                bool lockstep = true);
  StepOutcome Process(const toehold_msg_RobotState& s);
  // The world frame from a planner reference's feet (Estimator::SetWorldAnchor:
  // the feet not free support the robot), for an estimator started again
  // mid-run; a reference with no foot in support is refused (false).
  bool AnchorWorld(const toehold_msg_PlannerReference& ref);
  const toehold_msg_EstimatorState& output() const { return out_; }
  uint64_t rejected() const { return refused_.total(); }

 private:
  const model::Model& model_;
  estimator::Estimator est_;
  int frozen_limit_;
  TickGate gate_;
  estimator::SensorInput input_;
  toehold_msg_RobotState last_valid_{};
  toehold_msg_EstimatorState out_{};
  uint64_t seq_ = 0;
  int identical_ = 0;
  RateLimitedWarning refused_{"robot_state refused"};
};

// operator_command + estimator_state -> planner_reference. Operator commands
// wait for the simulated time they carry (header.stamp_ns, 0 = now) and take
// effect at the first estimator tick at or after it, so a lockstep run applies
// them at the same tick every time.
class PlannerStep {
 public:
  PlannerStep(const model::Model& model, const planner::PlannerConfig& config, bool lockstep = true);
  // Queues a command; refuses (counted, logged) one with a negative stamp,
  // and one written (`written_ns`, its DDS source timestamp, wall clock)
  // before the time RefuseCommandsWrittenBefore gave.
  void Offer(const toehold_msg_OperatorCommand& op, int64_t written_ns = 0);
  // A planner started again after its predecessor died (deploy/launch's
  // TOEHOLD_RESTART): the operator's commands written before `wall_ns` (this
  // process's start) were its predecessor's, consumed or not, and reach this
  // one only as the topic's transient-local history: they are refused, not
  // replayed (a START would walk the scenario's footsteps again from where
  // the robot stands). 0: every command taken (a first start).
  void RefuseCommandsWrittenBefore(int64_t wall_ns) { written_before_ns_ = wall_ns; }
  // The robot may be mid-walk: planner::Planner::TakeOverMidWalk.
  void TakeOverMidWalk() { planner_.TakeOverMidWalk(); }
  StepOutcome Process(const toehold_msg_EstimatorState& s);
  const toehold_msg_PlannerReference& output() const { return out_; }
  const planner::Planner& planner() const { return planner_; }
  uint64_t rejected() const { return refused_.total(); }
  // After a kPublish: the walking state changed, or the progress line is due
  // (every 0.5 s of simulated time); progress() says where the walk is.
  bool state_changed() const { return state_changed_; }
  bool progress_due() const { return progress_due_; }
  const std::string& progress() const { return progress_; }

 private:
  void Apply(const toehold_msg_OperatorCommand& c);

  planner::PlannerConfig config_;
  planner::Planner planner_;
  std::vector<toehold_msg_OperatorCommand> pending_;  // sorted by stamp, reserved once
  TickGate gate_;
  planner::PlannerInput input_;
  toehold_msg_PlannerReference out_{};
  bool have_plan_ = false, state_changed_ = false, progress_due_ = false;
  uint64_t seq_ = 0;
  int64_t now_ns_ = 0, next_progress_ns_ = 0;
  int64_t written_before_ns_ = 0;
  std::string progress_;
  RateLimitedWarning refused_{"planner input refused"};
};

// The operator's commands, in the order sent: RESUME (at once, for the robot
// seam, when `resume`), the footstep plan (if any, at once), START at
// `start_at` and STOP at `stop_at` (s of simulated time; < 0: not sent).
// toehold-operator sends them; toehold-sim offers them itself.
std::vector<toehold_msg_OperatorCommand> MakeOperatorCommands(const FootstepPlan* plan, double start_at, double stop_at,
                                                              bool resume = false);

// A footstep plan from the wire; empty string when it is usable. Each
// footstep must be within a step's reach of the sole standing while it swings
// (the step before, or for the first one `feet`, the robot's soles now, when
// given): a plan out of reach is not walked, it is refused.
std::string ReadFootstepPlan(const toehold_msg_OperatorCommand& op, std::vector<planner::Footstep>& plan,
                             const std::array<model::Transform, 2>* feet = nullptr);

// estimator_state + planner_reference -> joint_command (+ controller_diagnostics).
// Lockstep: tick k is answered when the estimator_state and the
// planner_reference of tick k are both there (an invalid estimator_state is
// answered at once, with damping). Realtime: the newest state with the newest
// reference no older than max_reference_age ticks. An invalid or non-finite
// input, a missing reference or an infeasible wrench gives joint damping for
// that tick — never NaN torques.
class ControllerStep {
 public:
  struct Output {
    const toehold_msg_JointCommand* command = nullptr;
    const toehold_msg_ControllerDiagnostics* diagnostics = nullptr;  // nullptr: a re-sent command
  };
  ControllerStep(const model::Model& model, const controller::Gains& gains, bool lockstep, int max_reference_age = 50);
  // Refuses (counted) a state older than the last tick answered, or (lockstep) past the next.
  void OfferState(const toehold_msg_EstimatorState& s);
  void OfferReference(const toehold_msg_PlannerReference& r);
  // Answers what can be answered now; `send` gets each output in tick order.
  template <class Send>
  void Process(Send&& send) {
    while (Next()) send(Output{&cmd_, resent_ ? nullptr : &diag_});
  }
  bool safe() const { return was_safe_; }
  const char* safe_reason() const { return safe_reason_; }
  uint64_t rejected() const { return refused_.total(); }

 private:
  bool Next();  // one more output in cmd_/diag_ (resent_: a repeat of the last command)
  void Answer(const toehold_msg_EstimatorState& s, const toehold_msg_PlannerReference* r);

  controller::MomentumController ctrl_;
  bool lockstep_;
  int max_reference_age_;
  TickBuffer<toehold_msg_EstimatorState> states_{64};
  TickBuffer<toehold_msg_PlannerReference> refs_{64};
  toehold_msg_JointCommand cmd_{};
  toehold_msg_ControllerDiagnostics diag_{};
  Eigen::VectorXd q_, v_;
  controller::Reference ref_;
  TickGate done_;
  // Lockstep: the ticks offered, apart from those answered. Pipelined
  // (toehold-plant --pipeline) state k+1 can arrive while tick k still
  // waits for the planner: the next state is the last offered + 1.
  TickGate offered_ = TickGate::Lockstep();
  uint64_t seq_ = 0;
  bool was_safe_ = true, resent_ = false;
  const char* safe_reason_ = "no input yet";
  RateLimitedWarning refused_{"controller input refused"}, safe_warning_{"safe damping"};
};

}  // namespace toehold::services
