// toehold-planner: walking state machine and foot, CoM-height and ICP references (paper section V)
#include "toehold/services/plumbing.hpp"

using namespace toehold::services;

int main(int argc, char** argv) {
  const PlumbingSpec spec{
      "planner",
      "toehold-planner: walking state machine and foot, CoM-height and ICP references (paper section V)",
      {&TopicOf<toehold_msg_EstimatorState>::kInfo, &TopicOf<toehold_msg_OperatorCommand>::kInfo},
      {&TopicOf<toehold_msg_PlannerReference>::kInfo},
  };
  return RunPlumbingOnlyMain(argc, argv, spec);
}
