// toehold-sim: the whole closed loop in one process, without DDS — plant,
// estimator, planner and controller with the library steps the services
// run, on the same scenario files. The lockstep DDS stack's run, tick for
// tick (a CI test compares their metrics); for sweeps and tuning.
//
//   toehold-sim --scenario stairs_steep -o run.mcap --set walking.swing_time=0.5 --gain k_ic=5
#include <spdlog/spdlog.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "../sim/sim.hpp"
#include "toehold/services/scenario.hpp"
#include "toehold/services/service.hpp"

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  CLI::App app{"toehold-sim: plant -> estimator -> planner -> controller in one process (no DDS), same scenarios"};
  SimOptions opt;
  opt.urdf = TOEHOLD_URDF_PATH;
  std::string log_level = "info", summary_path;
  bool list_gains = false;
  app.add_option("--scenario", opt.scenario, "scenario name (deploy/scenarios/<name>.yaml) or path");
  app.add_option("--set", opt.scenario_overrides,
                 "scenario value, key.path=value (repeatable), e.g. walking.swing_time=0.5");
  app.add_option("--gain", opt.gain_overrides, "controller gain, name=value (repeatable; --list-gains)");
  app.add_flag("--list-gains", list_gains, "print the controller gains --gain takes and exit");
  app.add_option("--urdf", opt.urdf, "robot description");
  app.add_option("-o,--recording", opt.recording, "write the run's MCAP recording here (the stack's topics)");
  app.add_option("--duration", opt.duration, "simulated seconds (default: the scenario's)")
      ->check(CLI::Range(0.001, 3600.0));
  app.add_option("--plan", opt.plan, "operator footstep plan (YAML, as toehold-operator --plan)");
  app.add_option("--start-at", opt.start_at, "start walking at this simulated time, s")->check(CLI::Range(0.0, 1e6));
  app.add_option("--stop-at", opt.stop_at, "stop walking at this simulated time, s")->check(CLI::Range(0.0, 1e6));
  app.add_option("--sole-stiffness", opt.sole_stiffness,
                 "N/m per contact point: the estimator's sole compliance (0: rigid; as toehold-estimator)")
      ->check(CLI::Range(0.0, 1e12));
  app.add_flag("--imu-at-its-point", opt.imu_at_its_point,
               "the estimator integrates the accelerometer at the IMU's point (as toehold-estimator)");
  app.add_option("--settle-dead-reckoning", opt.settle_dead_reckoning,
                 "s: the estimator's settle_dead_reckoning (as toehold-estimator)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--flicker-time", opt.flicker_time, "s: the estimator's flicker_time (as toehold-estimator)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_flag(
      "--pipeline", opt.pipeline,
      "step tick k -> k+1 with the command of tick k-1 (one tick of actuation delay, as toehold-plant --pipeline)");
  app.add_option("--summary", summary_path, "write the run's summary as JSON here");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("sim", log_level);
  if (list_gains) {
    for (const std::string& g : ControllerGainNames()) std::printf("%s\n", g.c_str());
    return 0;
  }
  return GuardedMain("sim", [&] {
    const SimSummary s = RunSim(opt);
    spdlog::info(
        "'{}': {} ticks, {:.3f} s simulated in {:.2f} s wall (realtime factor {:.2f}); planner: {}/{} steps{}; "
        "refused: {} commands, {} robot_state, {} planner inputs, {} controller inputs; {} messages recorded",
        s.scenario, s.ticks, s.sim_seconds, s.wall_seconds, s.sim_seconds / s.wall_seconds, s.steps_completed,
        s.steps_planned, s.planner_fall ? ", fall detected" : "", s.refused_commands, s.estimator_rejected,
        s.planner_rejected, s.controller_rejected, s.recorded);
    if (!summary_path.empty()) {
      nlohmann::json j = {{"scenario", s.scenario},
                          {"ticks", s.ticks},
                          {"sim_seconds", s.sim_seconds},
                          {"wall_seconds", s.wall_seconds},
                          {"steps_planned", s.steps_planned},
                          {"steps_completed_planner", s.steps_completed},
                          {"planner_fall", s.planner_fall},
                          {"refused_commands", s.refused_commands},
                          {"recorded", s.recorded}};
      FILE* f = std::fopen(summary_path.c_str(), "w");
      if (!f) throw std::runtime_error("--summary: cannot write " + summary_path);
      const std::string text = j.dump(2) + "\n";
      const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
      if (std::fclose(f) != 0 || !ok) throw std::runtime_error("--summary: writing " + summary_path + " failed");
    }
    return 0;
  });
}
