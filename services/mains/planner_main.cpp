// toehold-planner: the walking state machine and its references (paper
// section V). Publishes planner_reference for every estimator_state tick.
// Footsteps and timing come from the scenario's `walking` section (stairs
// from its world) or from an operator footstep plan; operator commands
// carry the simulated time they take effect at (header.stamp_ns, 0 = now),
// so a lockstep run applies them at the same tick every time.
#include <spdlog/spdlog.h>

#include "toehold/services/scenario.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_steps.hpp"

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-planner: walking state machine and references (paper section V)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH, scenario_name;
  planner::PlannerConfig cfg;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--scenario", scenario_name, "scenario (name or path) whose `walking` section and stairs to use");
  app.add_option("--com-height", cfg.com_height, "CoM height above the soles in halt, m")->check(CLI::Range(0.5, 1.5));
  uint32_t wait_readers = 0;
  app.add_option("--wait-readers", wait_readers,
                 "before the first planner_reference, wait for this many readers (controller, recorder)")
      ->check(CLI::Range(0, 64));
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("planner", common.log_level);
  return GuardedMain("planner", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    if (!scenario_name.empty()) {
      const Scenario sc = LoadScenario(ScenarioPath(scenario_name), model);
      cfg.walking = sc.walking;
      spdlog::info("scenario '{}': {} steps on {}, swing {:.2f} s, transfer {:.2f} s", sc.name, cfg.walking.steps,
                   cfg.walking.stairs ? "stairs" : "flat ground", cfg.walking.swing_time, cfg.walking.transfer_time);
    }
    // A new source of estimator_state (the estimator started again after the
    // robot or plant restarted): the planner too, halted where the robot stands.
    // Started again by deploy/launch after a death (TOEHOLD_RESTART): the operator's earlier commands were the
    // dead planner's (PlannerStep::RefuseCommandsWrittenBefore).
    const int restart = RestartNumber();
    const int64_t started_ns = restart > 0 ? dds_time() : 0;
    if (restart > 0) {
      spdlog::info("started again (TOEHOLD_RESTART={}): operator commands written before now are not replayed",
                   restart);
    }
    // Started again, or made again for a new source (a restarted estimator, plant or bridge), the planner takes
    // the robot over as it is: mid-walk the step in progress is finished (Planner::TakeOverMidWalk). A first
    // start stands the robot up.
    bool take_over = restart > 0;
    RestartableStep<PlannerStep> step([&](std::optional<PlannerStep>& s) {
      s.emplace(model, cfg, /*lockstep=*/!common.realtime);
      s->RefuseCommandsWrittenBefore(started_ns);
      if (take_over) s->TakeOverMidWalk();
      take_over = true;
    });
    ServiceNode node("planner", common);
    auto est_topic = MakeTopic<toehold_msg_EstimatorState>(node.participant(), node.mode());
    auto op_topic = MakeTopic<toehold_msg_OperatorCommand>(node.participant(), node.mode());
    auto out_topic = MakeTopic<toehold_msg_PlannerReference>(node.participant(), node.mode());
    SourceReader<toehold_msg_EstimatorState> est_reader(node.participant(), est_topic);
    dds::Reader<toehold_msg_OperatorCommand> op_reader(node.participant(), op_topic,
                                                       dds::Qos::RoleReader(op_topic.profile(), kPlannerRole));
    // Durable: an estimator started again takes its world frame from the last reference's feet.
    const auto durable = [&] { return dds::Qos::DurableWriter(out_topic.profile()); };
    dds::Writer<toehold_msg_PlannerReference> writer(node.participant(), out_topic, durable());
    node.Attach(est_reader.reader(), 1);
    node.Attach(op_reader, 2);
    toehold_msg_EstimatorState s;
    toehold_msg_OperatorCommand op;
    bool waited = false;
    node.SetState(toehold_msg_SERVICE_RUNNING, "halt");
    node.Run([&](dds_attach_t token) {
      if (token == 2) {
        dds_sample_info_t info;
        while (op_reader.Take(op, &info)) step->Offer(op, info.source_timestamp);
      } else {
        while (est_reader.Take(s)) {
          if (est_reader.NewSource()) {
            step.Restart();
            writer = dds::Writer<toehold_msg_PlannerReference>(node.participant(), out_topic, durable());
            waited = false;
          }
          const StepOutcome outcome = step->Process(s);
          if (outcome == StepOutcome::kNone) continue;
          WaitForReadersOnce(writer, wait_readers, waited, "planner_reference");
          writer.Write(step->output());
          if (outcome == StepOutcome::kRepeat) continue;
          if (step->state_changed()) {
            const bool fault = step->planner().fallen();
            node.SetState(fault ? toehold_msg_SERVICE_FAULT : toehold_msg_SERVICE_RUNNING,
                          (fault ? "fall detected (" + step->planner().fall_reason() + "): " : "") + step->progress());
          }
          node.NoteTick(s.header.tick);
        }
      }
      node.SetRejected(step.rejected() + est_reader.refused());
    });
    return 0;
  });
}
