// toehold-bridge-mock: a stand-in for a real-robot bridge. Speaks the robot
// seam's topics (robot_state <- joint_command) with a joint-space model and
// injects faults into what it publishes, to prove consumers refuse them.
#include <spdlog/spdlog.h>

#include "toehold/plant/mock_robot.hpp"
#include "toehold/services/robot_service.hpp"

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-bridge-mock: mock robot bridge with fault injection (robot_state <- joint_command)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH;
  RobotServiceOptions opt;
  opt.lockstep_timeout_s = 0.1;      // a robot does not stop while the stack is silent
  opt.resume_after_watchdog = true;  // and after it was, an operator looks before torque comes back
  SensorFaults faults;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--duration", opt.duration_s, "seconds to run (0: until SIGINT)");
  app.add_option("--safe-timeout", opt.safe_timeout_s, "realtime: seconds without a valid command before damping");
  AddCommandGateOptions(app, opt);
  AddSensorFaultOptions(app, faults);
  app.add_option("--wait-state-readers", opt.wait_state_readers,
                 "before tick 0, wait for this many robot_state readers (e.g. estimator and recorder)");
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("bridge-mock", common.log_level);
  return GuardedMain("bridge-mock", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    plant::MockRobot robot(model);
    ServiceNode node("bridge-mock", common);
    if (faults.any()) spdlog::warn("fault injection on: robot_state will carry faults");
    RobotService service(node, robot, model.joint_name_hash(), opt, nullptr, faults);
    service.Run();
    spdlog::info("torque clamps {} (joint-ticks saturated at the URDF effort limit)", robot.torque_clamps());
    return 0;
  });
}
