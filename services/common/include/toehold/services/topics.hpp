// The one place that names topics: topic string, IDL type and QoS kind.
// Nothing else in the project types a topic name.
#pragma once

#include <array>
#include <string_view>

#include "toehold.h"
#include "toehold/dds/dds.hpp"

namespace toehold::services {

// Per-tick streams take the lockstep or realtime profile depending on how
// the stack runs; the other kinds have one profile each.
enum class TopicKind { kStream, kCommand, kStatus };

enum class TimeMode { kLockstep, kRealtime };

constexpr dds::QosProfile ProfileFor(TopicKind kind, TimeMode mode) {
  switch (kind) {
    case TopicKind::kStream:
      return mode == TimeMode::kLockstep ? dds::QosProfile::kLockstep : dds::QosProfile::kRealtime;
    case TopicKind::kCommand:
      return dds::QosProfile::kCommand;
    case TopicKind::kStatus:
      return dds::QosProfile::kStatus;
  }
  return dds::QosProfile::kLockstep;
}

struct TopicInfo {
  std::string_view name;
  std::string_view type_name;  // fully scoped IDL name, e.g. toehold::msg::RobotState
  const dds_topic_descriptor_t* descriptor;
  TopicKind kind;
};

template <class T>
struct TopicOf;  // specialised once per message type below

#define TOEHOLD_TOPIC(Type, Name, Kind)                                                               \
  template <>                                                                                         \
  struct TopicOf<toehold_msg_##Type> {                                                                \
    static constexpr TopicInfo kInfo{Name, "toehold::msg::" #Type, &toehold_msg_##Type##_desc, Kind}; \
  };

TOEHOLD_TOPIC(RobotState, "toehold/robot_state", TopicKind::kStream)
TOEHOLD_TOPIC(GroundTruth, "toehold/ground_truth", TopicKind::kStream)
TOEHOLD_TOPIC(EstimatorState, "toehold/estimator_state", TopicKind::kStream)
TOEHOLD_TOPIC(PlannerReference, "toehold/planner_reference", TopicKind::kStream)
TOEHOLD_TOPIC(JointCommand, "toehold/joint_command", TopicKind::kStream)
TOEHOLD_TOPIC(ControllerDiagnostics, "toehold/controller_diagnostics", TopicKind::kStream)
TOEHOLD_TOPIC(OperatorCommand, "toehold/operator_command", TopicKind::kCommand)
TOEHOLD_TOPIC(ServiceStatus, "toehold/service_status", TopicKind::kStatus)
TOEHOLD_TOPIC(Perturbation, "toehold/sim/perturbation", TopicKind::kCommand)
#undef TOEHOLD_TOPIC

// Every topic of the wire contract, for the recorder and the player.
inline constexpr std::array<TopicInfo, 9> kAllTopics{
    TopicOf<toehold_msg_RobotState>::kInfo,      TopicOf<toehold_msg_GroundTruth>::kInfo,
    TopicOf<toehold_msg_EstimatorState>::kInfo,  TopicOf<toehold_msg_PlannerReference>::kInfo,
    TopicOf<toehold_msg_JointCommand>::kInfo,    TopicOf<toehold_msg_ControllerDiagnostics>::kInfo,
    TopicOf<toehold_msg_OperatorCommand>::kInfo, TopicOf<toehold_msg_ServiceStatus>::kInfo,
    TopicOf<toehold_msg_Perturbation>::kInfo,
};

// Who reads operator_command, in each reader's QoS user_data
// (dds::Qos::RoleReader): toehold-operator waits for the reader its command
// is for, not for any reader. A resume sent once the recorder matched, by an
// operator that exits at once, was lost to a robot seam that matched a
// millisecond later (6 of 20 restarted realtime bridges never resumed).
inline constexpr std::string_view kPlannerRole = "toehold.planner";
inline constexpr std::string_view kRobotSeamRole = "toehold.robot_seam";  // toehold-plant, a robot bridge

// Nullptr when no topic has that name.
const TopicInfo* FindTopic(std::string_view name);

inline dds::Topic MakeTopic(const dds::Participant& participant, const TopicInfo& info, TimeMode mode) {
  return dds::Topic(participant, info.descriptor, std::string(info.name), ProfileFor(info.kind, mode));
}

template <class T>
dds::Topic MakeTopic(const dds::Participant& participant, TimeMode mode) {
  return MakeTopic(participant, TopicOf<T>::kInfo, mode);
}

}  // namespace toehold::services
