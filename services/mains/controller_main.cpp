// toehold-controller: momentum and ICP based force control (paper section IV): joint torques
#include "toehold/services/plumbing.hpp"

using namespace toehold::services;

int main(int argc, char** argv) {
  const PlumbingSpec spec{
      "controller",
      "toehold-controller: momentum and ICP based force control (paper section IV): joint torques",
      {&TopicOf<toehold_msg_EstimatorState>::kInfo, &TopicOf<toehold_msg_PlannerReference>::kInfo},
      {&TopicOf<toehold_msg_JointCommand>::kInfo, &TopicOf<toehold_msg_ControllerDiagnostics>::kInfo},
  };
  return RunPlumbingOnlyMain(argc, argv, spec);
}
