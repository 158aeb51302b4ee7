// The list of wire types, for tests that do the same thing to each.
#pragma once

#include <tuple>

#include "toehold/services/topics.hpp"

namespace toehold::testkit {

using AllWireTypes =
    std::tuple<toehold_msg_RobotState, toehold_msg_GroundTruth, toehold_msg_EstimatorState,
               toehold_msg_PlannerReference, toehold_msg_JointCommand, toehold_msg_ControllerDiagnostics,
               toehold_msg_OperatorCommand, toehold_msg_ServiceStatus, toehold_msg_Perturbation>;

template <class F>
void ForEachWireType(F&& f) {
  std::apply([&](auto... tag) { (f(tag), ...); }, AllWireTypes{});
}

}  // namespace toehold::testkit
