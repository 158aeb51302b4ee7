// Scenario files (deploy/scenarios/*.yaml): the world, the robot's initial
// state, sensor noise, perturbations, model mismatch and run length.
// Validation is strict: an unknown key, a wrong type, an out-of-range value
// or a missing required field throws ScenarioError naming the file, the key
// path and what was expected.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "toehold/estimator/estimator.hpp"
#include "toehold/model/model.hpp"
#include "toehold/planner/planner.hpp"
#include "toehold/plant/simulation.hpp"

namespace toehold::services {

class ScenarioError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string path;
  double duration = 5.0;  // s of simulated time
  plant::PlantConfig plant;
  // The `walking` section: the planner's footsteps and timing (stairs from
  // world.stairs) and when the operator's start command comes (< 0: never).
  planner::WalkingConfig walking;
  double start_time = -1;  // s of simulated time
  // s of simulated time: when the walk the start command begins ends
  // nominally (Planner::NominalWalkTime after start_time; 0: no walk).
  // `duration: auto` is this and kSettleAfterWalk; a duration that ends
  // before it may stop the run mid-walk (DurationWarning).
  double walk_end = 0;
};

// s the robot stands on its last footsteps in a `duration: auto` run.
inline constexpr double kSettleAfterWalk = 2.0;

// "" when the run of `duration` s lets the scenario's walk end; else a
// warning that it may stop mid-walk, with both times.
std::string DurationWarning(const Scenario& scenario, double duration);

// Where the robot starts, horizontally (robot.pelvis_position x, y): the
// estimator's world frame is set there, so that the footsteps and the stairs,
// given in the world frame, are where the robot finds them.
Eigen::Vector2d StartPelvisXy(const Scenario& scenario);

// What the estimator takes from a scenario: its world frame
// (StartPelvisXy) and its IMU's noise, the `sensors` section's
// imu_orientation and imu_angular_velocity standard deviations, for the
// attitude filter (EstimatorConfig::imu_orientation_noise).
void ConfigureEstimator(const Scenario& scenario, estimator::EstimatorConfig& config);

// Parses and validates; `model` resolves joint names and the initial height.
Scenario LoadScenario(const std::string& path, const model::Model& model);
Scenario ParseScenario(const std::string& yaml_text, const std::string& source, const model::Model& model);

// The scenario file with values replaced or added before it is validated:
// each assignment is "key.path=value", the path through mappings (and list
// indices: "world.stairs.0.rise"), the value in YAML ("0.3", "[0.1, 0, 0]",
// "collide"). Throws ScenarioError on a malformed assignment or a path
// through a scalar. An unknown key then fails validation as in the file.
std::string OverrideScenario(const std::string& yaml_text, const std::vector<std::string>& assignments,
                             const std::string& source);
Scenario LoadScenario(const std::string& path, const model::Model& model, const std::vector<std::string>& assignments);

// A footstep plan for the operator to send (OPERATOR_FOOTSTEP_PLAN):
//   swing_time: 0.5            # optional, s (0 keeps the planner's)
//   footsteps:                 # alternating feet, sole frame targets in world
//     - {side: right, position: [0.25, -0.1, 0.0], yaw: 0.0}
struct FootstepPlan {
  std::vector<planner::Footstep> steps;
  double swing_time = 0;
};
FootstepPlan LoadFootstepPlan(const std::string& path);
FootstepPlan ParseFootstepPlan(const std::string& yaml_text, const std::string& source);

// Where the project's scenarios are, and `name` -> its file (a path is kept).
std::string ScenarioPath(const std::string& name_or_path);

}  // namespace toehold::services
