// Interim service body for services whose algorithm arrives in a later
// issue: it subscribes to the service's inputs, creates writers for its
// outputs (so discovery and QoS matching are real), counts what arrives and
// publishes service_status — and publishes no algorithm output at all.
#pragma once

#include "toehold/services/service.hpp"

#include <string>
#include <vector>

namespace toehold::services {

struct PlumbingSpec {
  std::string service;      // e.g. "estimator"
  std::string description;  // --help text
  std::vector<const TopicInfo*> inputs;
  std::vector<const TopicInfo*> outputs;
};

int RunPlumbingOnlyMain(int argc, char** argv, const PlumbingSpec& spec);

}  // namespace toehold::services
