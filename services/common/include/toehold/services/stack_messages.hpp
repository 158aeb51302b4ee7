// Conversions between the wire types and the estimator, planner and
// controller libraries' plain types.
#pragma once

#include "toehold.h"
#include "toehold/controller/controller.hpp"
#include "toehold/estimator/estimator.hpp"
#include "toehold/planner/planner.hpp"

namespace toehold::services {

void FromMessage(const toehold_msg_RobotState& in, estimator::SensorInput& out);
void ToMessage(const estimator::EstimatorOutput& in, toehold_msg_EstimatorState& out);
// The estimated configuration and velocity in the model's convention.
void FromMessage(const toehold_msg_EstimatorState& in, Eigen::VectorXd& q, Eigen::VectorXd& v);
void FromMessage(const toehold_msg_EstimatorState& in, planner::PlannerInput& out);
void ToMessage(const planner::Reference& in, toehold_msg_PlannerReference& out);
// The pelvis yaw the controller holds is midway between the feet's yaws,
// along the shorter arc (feet at +179 and -179 degrees face 180, not 0).
double MidYaw(double a, double b);
void FromMessage(const toehold_msg_PlannerReference& in, controller::Reference& out);
void ToMessage(const controller::Diagnostics& in, toehold_msg_ControllerDiagnostics& out);

// Why a sample cannot be trusted (empty when it can): non-finite numbers anywhere.
std::string CheckFinite(const toehold_msg_EstimatorState& s);
std::string CheckFinite(const toehold_msg_PlannerReference& s);

}  // namespace toehold::services
