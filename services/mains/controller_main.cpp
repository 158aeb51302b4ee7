// toehold-controller: the paper's momentum-based controller (section IV):
// joint torques from estimator_state and planner_reference, every tick.
// Lockstep: tick k is computed when the estimator_state and the
// planner_reference of tick k are both there. An invalid or non-finite
// input, a stale reference, or an infeasible wrench (no foot in support)
// sends joint damping for that tick instead — never NaN torques.
#include "toehold/controller/controller.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_messages.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstring>

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-controller: momentum + ICP force control (paper section IV) -> joint_command"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH;
  controller::Gains gains;
  int max_reference_age = 50;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--k-ic", gains.k_ic, "ICP feedback gain, 1/s");
  app.add_option("--max-cmp-offset", gains.max_cmp_offset, "m, largest CMP offset from the pseudo-CoP (eq. 19)")
      ->check(CLI::Range(0.0, 0.3));
  app.add_option("--k-tilt", gains.k_tilt, "pelvis roll/pitch stiffness through the CMP offset (low gain, paper VI-C)")
      ->check(CLI::Range(0.0, 200.0));
  app.add_option("--max-reference-age", max_reference_age, "realtime: ticks a planner_reference stays usable");
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("controller", common.log_level);
  return GuardedMain("controller", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    controller::MomentumController ctrl(model, gains);
    ServiceNode node("controller", common);
    auto est_topic = MakeTopic<toehold_msg_EstimatorState>(node.participant(), node.mode());
    auto ref_topic = MakeTopic<toehold_msg_PlannerReference>(node.participant(), node.mode());
    auto cmd_topic = MakeTopic<toehold_msg_JointCommand>(node.participant(), node.mode());
    auto diag_topic = MakeTopic<toehold_msg_ControllerDiagnostics>(node.participant(), node.mode());
    dds::Reader<toehold_msg_EstimatorState> est_reader(node.participant(), est_topic);
    dds::Reader<toehold_msg_PlannerReference> ref_reader(node.participant(), ref_topic);
    dds::Writer<toehold_msg_JointCommand> cmd_writer(node.participant(), cmd_topic);
    dds::Writer<toehold_msg_ControllerDiagnostics> diag_writer(node.participant(), diag_topic);
    node.Attach(est_reader, 1);
    node.Attach(ref_reader, 2);
    const bool lockstep = node.mode() == TimeMode::kLockstep;
    RateLimitedWarning refused("input refused"), safe_warning("safe damping");
    // Pending inputs by tick, in storage reserved once: the loop allocates nothing.
    TickBuffer<toehold_msg_EstimatorState> states(64);
    TickBuffer<toehold_msg_PlannerReference> refs(64);
    toehold_msg_JointCommand cmd{};
    toehold_msg_ControllerDiagnostics diag{};
    Eigen::VectorXd q = model.NeutralConfiguration(), v = Eigen::VectorXd::Zero(model.nv());
    controller::Reference ref;
    TickGate done;  // the last tick answered
    uint64_t seq = 0;
    bool was_safe = true;

    auto send = [&](const toehold_msg_EstimatorState& s, const toehold_msg_PlannerReference* r) {
      const auto t0 = std::chrono::steady_clock::now();
      std::memset(&cmd, 0, sizeof cmd);
      std::memset(&diag, 0, sizeof diag);
      const char* reason = nullptr;
      std::string detail;
      if (!s.valid) {
        reason = "the estimator marked this tick invalid";
      } else if (!r) {
        reason = "no planner_reference for this tick";
      } else if (!(detail = CheckFinite(s)).empty() || !(detail = CheckFinite(*r)).empty()) {
        reason = "non-finite input";
      } else {
        FromMessage(s, q, v);
        FromMessage(*r, ref);
        if (!ctrl.Compute(q, v, ref)) reason = ctrl.diagnostics().reason;
      }
      const double compute_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
      cmd.header = s.header;
      cmd.header.seq = ++seq;
      cmd.joint_name_hash = model.joint_name_hash();
      if (reason) {
        cmd.mode = toehold_msg_COMMAND_DAMPING;
        cmd.damping = gains.damping;
        safe_warning.Report(std::string(reason) + (detail.empty() ? "" : ": " + detail));
        if (!was_safe) node.SetState(toehold_msg_SERVICE_SAFE, reason);
        was_safe = true;
      } else {
        cmd.mode = toehold_msg_COMMAND_TORQUE;
        for (int j = 0; j < kNumJoints; ++j) cmd.tau[j] = ctrl.tau()(j);
        ToMessage(ctrl.diagnostics(), diag);
        if (was_safe) node.SetState(toehold_msg_SERVICE_RUNNING, "");
        was_safe = false;
      }
      cmd_writer.Write(cmd);
      diag.header = cmd.header;
      diag.mode = cmd.mode;
      diag.compute_time_us = compute_us;  // the controller's own work, not DDS
      diag.rejected_inputs = node.rejected_inputs();
      diag_writer.Write(diag);
      done.Accept(s.header.tick);
      node.NoteTick(s.header.tick);
    };

    auto process = [&] {
      // Drop what is older than the last tick handled.
      if (done.have()) states.EraseBefore(done.last());
      if (states.empty()) return;
      if (lockstep) {
        while (!states.empty()) {
          const toehold_msg_EstimatorState& s = states.oldest();
          if (done.Check(s.header.tick) == TickGate::Verdict::kRepeat) {  // the chain re-sent this tick: re-send our answer
            cmd_writer.Write(cmd);
            states.PopOldest();
            continue;
          }
          const toehold_msg_PlannerReference* r = refs.Find(s.header.tick);
          if (s.valid && !r) break;  // wait for the planner's tick k
          send(s, r);
          states.PopOldest();
        }
        return;
      }
      // Realtime: the newest state with the newest reference that is recent enough.
      const auto& s = states.newest();
      const toehold_msg_PlannerReference* r = nullptr;
      if (!refs.empty() && refs.newest().header.tick + static_cast<uint64_t>(max_reference_age) >= s.header.tick) r = &refs.newest();
      if (done.Check(s.header.tick) == TickGate::Verdict::kNew) send(s, r);
      states.clear();
    };

    node.Run([&](dds_attach_t token) {
      if (token == 1) {
        toehold_msg_EstimatorState s;
        while (est_reader.Take(s)) {
          if (done.Check(s.header.tick) == TickGate::Verdict::kStale) {
            node.CountRejected();
            refused.Report("estimator_state " + done.StaleReason(s.header.tick));
            continue;
          }
          states.Put(s);
        }
      } else {
        toehold_msg_PlannerReference r;
        while (ref_reader.Take(r)) refs.Put(r);
      }
      process();
    });
    return 0;
  });
}
