// toehold-sim's loop: plant -> estimator -> planner -> controller -> plant in
// one process, tick after tick, with the library steps the services run
// (EstimatorStep, PlannerStep, ControllerStep, the robot seam's command
// checks) and the same scenario files — the lockstep DDS stack's run
// without DDS. The recording, if asked for, has the stack's topics and
// schemas, so deploy/analyze and every other reader take it as they take
// the recorder's.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "toehold/controller/controller.hpp"
#include "toehold/estimator/estimator.hpp"

namespace toehold::services {

struct SimOptions {
  std::string scenario = "stand";               // name (deploy/scenarios/<name>.yaml) or path
  std::vector<std::string> scenario_overrides;  // "key.path=value", applied before validation
  std::vector<std::string> gain_overrides;      // "name=value" on controller::Gains (ControllerGainNames())
  std::string urdf;
  std::string recording;               // MCAP file to write; empty: none
  double duration = -1;                // s; < 0: the scenario's
  std::string plan;                    // operator footstep plan file (toehold-operator --plan)
  double start_at = -1, stop_at = -1;  // s; < 0: the scenario's start, no stop
  double safe_damping = 8.0;           // N m s/rad, the robot seam's damping before the first command
  bool pipeline = false;               // step k -> k+1 with the command of tick k-1 (toehold-plant --pipeline)
  double sole_stiffness = 0;           // N/m, the estimator's sole compliance (toehold-estimator --sole-stiffness)
  bool imu_at_its_point = false;       // toehold-estimator --imu-at-its-point
  double settle_dead_reckoning = 0;    // s, toehold-estimator --settle-dead-reckoning
  double flicker_time = estimator::EstimatorConfig{}.flicker_time;  // s, toehold-estimator --flicker-time
};

struct SimSummary {
  std::string scenario;
  uint64_t ticks = 0;  // states 0..last
  double sim_seconds = 0, wall_seconds = 0;
  int steps_planned = 0, steps_completed = 0;  // the planner's count (deploy/analyze counts landed steps)
  bool planner_fall = false;                   // the planner's fall detection fired
  uint64_t refused_commands = 0, estimator_rejected = 0, planner_rejected = 0, controller_rejected = 0;
  uint64_t recorded = 0;  // messages written to the recording
};

// Runs the scenario to its end. Throws ScenarioError on a bad scenario or
// override, std::runtime_error when the chain cannot answer a tick.
SimSummary RunSim(const SimOptions& options);

// controller::Gains by name, for overrides and sweeps: "k_ic=3.5".
std::vector<std::string> ControllerGainNames();
void SetControllerGain(controller::Gains& gains, const std::string& assignment);

}  // namespace toehold::services
