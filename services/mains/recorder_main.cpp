// toehold-recorder: records every topic of the wire contract.
#include "toehold/services/plumbing.hpp"

using namespace toehold::services;

int main(int argc, char** argv) {
  PlumbingSpec spec{"recorder", "toehold-recorder: records the DDS traffic of every topic", {}, {}};
  for (const TopicInfo& t : kAllTopics) spec.inputs.push_back(&t);
  return RunPlumbingOnlyMain(argc, argv, spec);
}
