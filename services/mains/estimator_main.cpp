// toehold-estimator: floating-base, CoM, momentum and ICP estimation from robot_state
#include "toehold/services/plumbing.hpp"

using namespace toehold::services;

int main(int argc, char** argv) {
  const PlumbingSpec spec{
      "estimator",
      "toehold-estimator: floating-base, CoM, momentum and ICP estimation from robot_state",
      {&TopicOf<toehold_msg_RobotState>::kInfo},
      {&TopicOf<toehold_msg_EstimatorState>::kInfo},
  };
  return RunPlumbingOnlyMain(argc, argv, spec);
}
