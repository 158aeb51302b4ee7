// toehold-plant: ODE simulation of the robot: publishes robot_state and ground_truth, applies joint_command
#include "toehold/services/plumbing.hpp"

using namespace toehold::services;

int main(int argc, char** argv) {
  const PlumbingSpec spec{
      "plant",
      "toehold-plant: ODE simulation of the robot: publishes robot_state and ground_truth, applies joint_command",
      {&TopicOf<toehold_msg_JointCommand>::kInfo, &TopicOf<toehold_msg_Perturbation>::kInfo},
      {&TopicOf<toehold_msg_RobotState>::kInfo, &TopicOf<toehold_msg_GroundTruth>::kInfo},
  };
  return RunPlumbingOnlyMain(argc, argv, spec);
}
