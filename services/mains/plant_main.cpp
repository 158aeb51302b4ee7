// toehold-plant: the ODE simulation of the robot behind the robot seam.
// Publishes robot_state and ground_truth every tick, applies joint_command,
// takes sim/perturbation; lockstep (default) or realtime (--realtime).
#include <spdlog/spdlog.h>

#include "toehold/plant/ode_plant.hpp"
#include "toehold/services/robot_service.hpp"
#include "toehold/services/scenario.hpp"

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-plant: ODE simulation of the robot (robot_state, ground_truth <- joint_command)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string scenario_name = "stand";
  std::string urdf = TOEHOLD_URDF_PATH;
  RobotServiceOptions opt;
  double duration = -1;
  app.add_option("--scenario", scenario_name, "scenario name (deploy/scenarios/<name>.yaml) or path");
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--duration", duration, "simulated seconds (default: the scenario's)");
  app.add_option("--safe-timeout", opt.safe_timeout_s, "realtime: seconds without a valid command before damping");
  AddCommandGateOptions(app, opt);
  app.add_option("--wait-state-readers", opt.wait_state_readers,
                 "before tick 0, wait for this many robot_state readers (e.g. estimator and recorder)");
  app.add_option("--wait-truth-readers", opt.wait_truth_readers,
                 "before tick 0, wait for this many ground_truth readers (the recorder)");
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("plant", common.log_level);
  return GuardedMain("plant", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    const Scenario scenario = LoadScenario(ScenarioPath(scenario_name), model);
    opt.duration_s = duration >= 0 ? duration : scenario.duration;
    plant::OdePlant sim(model, scenario.plant);
    spdlog::info(
        "scenario '{}': {} ground, {:.2f} s, contact k = {:.3g} N/m c = {:.3g} N s/m -> ERP {:.4f} CFM {:.3g}, "
        "QuickStep {} iterations, substep {} ms",
        scenario.name, scenario.plant.stairs ? "stairs" : "flat", opt.duration_s, scenario.plant.contact.stiffness,
        scenario.plant.contact.damping, sim.soft_erp(), sim.soft_cfm(), scenario.plant.solver.quickstep_iterations,
        scenario.plant.solver.substep * 1e3);
    if (const std::string w = DurationWarning(scenario, opt.duration_s); !w.empty()) spdlog::warn("{}", w);
    ServiceNode node("plant", common);
    RobotService service(node, sim, model.joint_name_hash(), opt, &sim);
    service.Run();
    spdlog::info("torque clamps {}, max joint-anchor separation {:.2f} um", sim.stats().torque_clamps,
                 sim.stats().max_anchor_separation * 1e6);
    return 0;
  });
}
