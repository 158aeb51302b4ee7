// toehold-operator: sends operator commands (footstep plan, start, stop) to the planner,
// and resume (--resume) to the robot seam after a watchdog latched its safe mode.
// Each command carries the simulated time it takes effect at
// (header.stamp_ns; 0 = at once), so lockstep runs stay deterministic: the
// planner holds it until that tick. `--scenario` sends the scenario's
// start command (walking.start_time). The commands are transient-local:
// with --stay the operator keeps serving them to late joiners until a signal.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <tuple>
#include <vector>

#include "toehold/services/scenario.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_steps.hpp"

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-operator: start / stop commands for the walking planner"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH, scenario_name, plan_path;
  double start_at = -1, stop_at = -1, wait_s = 20;
  uint32_t wait_readers = 1;
  bool stay = false, resume = false;
  app.add_option("--urdf", urdf, "robot description (to read the scenario)");
  app.add_option("--scenario", scenario_name, "send the scenario's start command (walking.start_time)");
  app.add_option("--start-at", start_at, "start walking at this simulated time, s (0: now)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--stop-at", stop_at, "stop walking at this simulated time, s (0: now)")->check(CLI::Range(0.0, 1e6));
  app.add_option("--plan", plan_path,
                 "send this footstep plan (YAML: swing_time, footsteps: [{side, position, yaw}]) first");
  app.add_option("--wait-readers", wait_readers,
                 "operator_command readers to wait for before sending (the planner, and a recorder if one runs)")
      ->check(CLI::Range(1, 64));
  app.add_option("--wait", wait_s, "s to wait for the readers to match (the planner; for --resume, the robot seam)")
      ->check(CLI::Range(0.1, 600.0));
  app.add_flag("--resume", resume,
               "release the robot's latched safe mode (toehold-plant/-bridge after a watchdog); torque comes back "
               "with the next valid joint_command (lockstep) or after the re-arming streak (realtime)");
  app.add_flag("--stay", stay, "keep running (serving the commands to late joiners) until a signal");
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("operator", common.log_level);
  return GuardedMain("operator", [&] {
    if (!scenario_name.empty()) {
      const model::Model model = model::Model::FromUrdfFile(urdf);
      const Scenario sc = LoadScenario(ScenarioPath(scenario_name), model);
      if (sc.start_time >= 0 && start_at < 0) start_at = sc.start_time;
    }
    ServiceNode node("operator", common);
    auto topic = MakeTopic<toehold_msg_OperatorCommand>(node.participant(), node.mode());
    dds::Writer<toehold_msg_OperatorCommand> writer(node.participant(), topic);
    FootstepPlan plan;
    if (!plan_path.empty()) {
      plan = LoadFootstepPlan(plan_path);
      spdlog::info("footstep plan '{}': {} steps", plan_path, plan.steps.size());
    }
    const std::vector<toehold_msg_OperatorCommand> commands =
        MakeOperatorCommands(plan_path.empty() ? nullptr : &plan, start_at, stop_at, resume);
    if (commands.empty())
      spdlog::info("no command to send (give --start-at, --stop-at, --resume or a scenario with walking.start_time)");
    if (!commands.empty()) {
      // Every expected reader matched before the first write: a reader that
      // matches between two writes may miss the earlier one despite the
      // transient-local history (seen with a plan followed by a start).
      const auto start = std::chrono::steady_clock::now();
      if (!writer.WaitForSubscribers(wait_readers, std::chrono::milliseconds(static_cast<int64_t>(wait_s * 1e3)))) {
        spdlog::error("operator_command: expected {} readers within {:.1f} s, got {}: is the planner running?",
                      wait_readers, wait_s, writer.MatchedSubscriptions());
        return 4;
      }
      // And the reader each command is for, whatever matched first: an
      // operator that wrote once a recorder matched and exited lost its resume
      // to a robot seam that matched a millisecond later.
      const auto deadline = start + std::chrono::milliseconds(static_cast<int64_t>(wait_s * 1e3));
      const auto resumes = [](const auto& c) { return c.action == toehold_msg_OPERATOR_RESUME; };
      const bool for_robot = std::any_of(commands.begin(), commands.end(), resumes);
      const bool for_planner = !std::all_of(commands.begin(), commands.end(), resumes);
      for (const auto& [needed, role, who] :
           {std::tuple{for_planner, kPlannerRole, "planner"},
            std::tuple{for_robot, kRobotSeamRole, "robot seam (toehold-plant or a bridge)"}}) {
        if (!needed) continue;
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (!writer.WaitForSubscriberRole(role, std::max(left, std::chrono::milliseconds(0)))) {
          spdlog::error(
              "operator_command: expected a reader of the {} (user_data '{}') within {:.1f} s, got {} readers, none "
              "with that role: is it running?",
              who, role, wait_s, writer.MatchedSubscriptions());
          return 4;
        }
      }
      for (const auto& c : commands) {
        writer.Write(c);
        const char* what = c.action == toehold_msg_OPERATOR_START    ? "start"
                           : c.action == toehold_msg_OPERATOR_STOP   ? "stop"
                           : c.action == toehold_msg_OPERATOR_RESUME ? "resume"
                                                                     : "footstep plan";
        spdlog::info("sent {} effective at t = {:.3f} s", what, 1e-9 * static_cast<double>(c.header.stamp_ns));
      }
      if (!writer.WaitForAcks(std::chrono::seconds(5))) {
        spdlog::error("operator_command: expected every reader to acknowledge within 5 s, got a timeout");
        return 4;
      }
    }
    node.SetState(toehold_msg_SERVICE_RUNNING, std::to_string(commands.size()) + " commands sent");
    if (stay) node.Run([](dds_attach_t) {});
    return 0;
  });
}
