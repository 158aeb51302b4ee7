// toehold-controller: the paper's momentum-based controller (section IV):
// joint torques from estimator_state and planner_reference, every tick.
// Lockstep: tick k is computed when the estimator_state and the
// planner_reference of tick k are both there. An invalid or non-finite
// input, a stale reference, or an infeasible wrench (no foot in support)
// sends joint damping for that tick instead — never NaN torques.
#include "toehold/services/service.hpp"
#include "toehold/services/stack_steps.hpp"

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
  app.add_option("--k-tilt", gains.k_tilt,
                 "1/s^2: pelvis roll/pitch stiffness through the CMP offset, per unit of the robot's composite "
                 "inertia (low gain, paper VI-C)")
      ->check(CLI::Range(0.0, 200.0));
  app.add_option(
         "--friction-coefficient", gains.friction_coefficient,
         "the ground friction counted on: each foot's normal torque stays within the friction torque about its CoP")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--limit-deceleration", gains.limit_deceleration,
                 "rad/s^2: swing-leg hips and knees brake at this rate to stop short of their limits (0: off)")
      ->check(CLI::Range(0.0, 1e4));
  bool dls_at_origin = false;
  app.add_flag("--dls-at-origin", dls_at_origin,
               "the legs' damped least squares at the world origin, as the gait was first tuned, not at the sole "
               "(the leg's own singular values, the default)");
  app.add_option("--max-reference-age", max_reference_age, "realtime: ticks a planner_reference stays usable");
  uint32_t wait_readers = 0, wait_diagnostics_readers = 0;
  app.add_option("--wait-readers", wait_readers,
                 "before the first joint_command, wait for this many readers (the robot seam, the recorder)");
  app.add_option("--wait-diagnostics-readers", wait_diagnostics_readers,
                 "before the first controller_diagnostics, wait for this many readers (the recorder)");
  bool pipeline = false;
  app.add_flag(
      "--pipeline", pipeline,
      "the plant runs pipelined (toehold-plant --pipeline): control the state one tick ahead, when the torques act");
  CLI11_PARSE(app, argc, argv);
  if (pipeline) gains.actuation_delay = kPipelineActuationDelay;
  if (dls_at_origin) gains.dls_at_sole = false;
  SetUpLogging("controller", common.log_level);
  return GuardedMain("controller", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    ServiceNode node("controller", common);
    // A new source of estimator_state or planner_reference (started again
    // after the robot or plant restarted): the joins start again, and
    // joint_command goes out on a new writer (the robot's seam takes it).
    RestartableStep<ControllerStep> step([&](std::optional<ControllerStep>& s) {
      s.emplace(model, gains, node.mode() == TimeMode::kLockstep, max_reference_age);
    });
    auto est_topic = MakeTopic<toehold_msg_EstimatorState>(node.participant(), node.mode());
    auto ref_topic = MakeTopic<toehold_msg_PlannerReference>(node.participant(), node.mode());
    auto cmd_topic = MakeTopic<toehold_msg_JointCommand>(node.participant(), node.mode());
    auto diag_topic = MakeTopic<toehold_msg_ControllerDiagnostics>(node.participant(), node.mode());
    SourceReader<toehold_msg_EstimatorState> est_reader(node.participant(), est_topic);
    SourceReader<toehold_msg_PlannerReference> ref_reader(node.participant(), ref_topic);
    dds::Writer<toehold_msg_JointCommand> cmd_writer(node.participant(), cmd_topic);
    dds::Writer<toehold_msg_ControllerDiagnostics> diag_writer(node.participant(), diag_topic);
    node.Attach(est_reader.reader(), 1);
    node.Attach(ref_reader.reader(), 2);
    toehold_msg_EstimatorState s;
    toehold_msg_PlannerReference r;
    bool was_safe = true;
    // The recorder's readers match in any order, and lockstep QoS is
    // volatile: a command written before its reader matched is never
    // recorded (seen under DDS Security on a loaded machine: the first 36
    // ticks' commands missing, counted as stepped without one).
    bool waited = false, diag_waited = false;
    auto new_session = [&] {
      step.Restart();
      cmd_writer = dds::Writer<toehold_msg_JointCommand>(node.participant(), cmd_topic);
      diag_writer = dds::Writer<toehold_msg_ControllerDiagnostics>(node.participant(), diag_topic);
      waited = diag_waited = false;
    };
    node.Run([&](dds_attach_t token) {
      if (token == 1) {
        while (est_reader.Take(s)) {
          if (est_reader.NewSource()) new_session();
          step->OfferState(s);
        }
      } else {
        while (ref_reader.Take(r)) {
          if (ref_reader.NewSource()) new_session();
          step->OfferReference(r);
        }
      }
      step->Process([&](const ControllerStep::Output& out) {
        WaitForReadersOnce(cmd_writer, wait_readers, waited, "joint_command");
        cmd_writer.Write(*out.command);
        if (!out.diagnostics) return;  // a re-sent answer
        WaitForReadersOnce(diag_writer, wait_diagnostics_readers, diag_waited, "controller_diagnostics");
        diag_writer.Write(*out.diagnostics);
        if (step->safe() != was_safe) {
          node.SetState(step->safe() ? toehold_msg_SERVICE_SAFE : toehold_msg_SERVICE_RUNNING, step->safe_reason());
          was_safe = step->safe();
        }
        node.NoteTick(out.command->header.tick);
      });
      node.SetRejected(step.rejected() + est_reader.refused() + ref_reader.refused());
    });
    return 0;
  });
}
