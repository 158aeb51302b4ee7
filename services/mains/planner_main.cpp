// toehold-planner: the walking state machine and its references (paper
// section V). So far the halt state: both feet flat, constant CoM height,
// ICP at the support-polygon centre, upper body at zero. Operator start and
// stop commands are received and logged; walking lands with its issue.
// Publishes planner_reference for every estimator_state tick.
#include "toehold/planner/planner.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_messages.hpp"

#include <spdlog/spdlog.h>

#include <cstring>

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-planner: walking state machine and references (halt so far; walking comes next)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH;
  planner::PlannerConfig cfg;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--com-height", cfg.com_height, "CoM height above the soles in halt, m")->check(CLI::Range(0.5, 1.5));
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("planner", common.log_level);
  return GuardedMain("planner", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    planner::Planner planner(model, cfg);
    ServiceNode node("planner", common);
    auto est_topic = MakeTopic<toehold_msg_EstimatorState>(node.participant(), node.mode());
    auto op_topic = MakeTopic<toehold_msg_OperatorCommand>(node.participant(), node.mode());
    auto out_topic = MakeTopic<toehold_msg_PlannerReference>(node.participant(), node.mode());
    dds::Reader<toehold_msg_EstimatorState> est_reader(node.participant(), est_topic);
    dds::Reader<toehold_msg_OperatorCommand> op_reader(node.participant(), op_topic);
    dds::Writer<toehold_msg_PlannerReference> writer(node.participant(), out_topic);
    node.Attach(est_reader, 1);
    node.Attach(op_reader, 2);
    RateLimitedWarning refused("estimator_state refused");
    toehold_msg_EstimatorState s;
    toehold_msg_OperatorCommand op;
    toehold_msg_PlannerReference out{};
    planner::PlannerInput input;
    bool have_tick = false, have_plan = false;
    uint64_t last_tick = 0, seq = 0;
    node.SetState(toehold_msg_SERVICE_RUNNING, "halt");
    node.Run([&](dds_attach_t token) {
      if (token == 2) {
        while (op_reader.Take(op)) {
          if (op.action == toehold_msg_OPERATOR_START) spdlog::info("{}", planner.Start());
          else if (op.action == toehold_msg_OPERATOR_STOP) spdlog::info("{}", planner.Stop());
          else if (op.action == toehold_msg_OPERATOR_FOOTSTEP_PLAN) spdlog::warn("footstep plan received: walking is not implemented yet");
        }
        return;
      }
      while (est_reader.Take(s)) {
        if (have_tick && s.header.tick == last_tick) {
          if (have_plan) writer.Write(out);
          continue;
        }
        if (have_tick && s.header.tick < last_tick) {
          node.CountRejected();
          refused.Report("tick: expected > " + std::to_string(last_tick) + ", got " + std::to_string(s.header.tick));
          continue;
        }
        have_tick = true;
        last_tick = s.header.tick;
        const std::string bad = s.valid ? CheckFinite(s) : "estimator marked it invalid";
        if (!bad.empty()) {
          node.CountRejected();
          refused.Report(bad);
          if (!have_plan) continue;  // nothing to hold yet: the controller stays safe
        } else {
          FromMessage(s, input);
          ToMessage(planner.Update(input), out);
          have_plan = true;
        }
        out.header = s.header;
        out.header.seq = ++seq;
        writer.Write(out);
        node.NoteTick(last_tick);
      }
    });
    return 0;
  });
}
