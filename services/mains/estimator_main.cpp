// toehold-estimator: floating-base state, CoM, momentum and ICP from
// robot_state alone (never ground_truth); publishes estimator_state for
// every tick. A robot_state that cannot be trusted (NaN, wrong joint-name
// hash, frozen, stale or out of order) is refused and counted; for its
// tick an estimator_state with valid = false goes out so the controller
// falls back to its safe mode instead of the chain stalling.
#include "toehold/estimator/estimator.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_messages.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstring>

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-estimator: floating base, CoM, momentum, ICP from robot_state (never ground_truth)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH;
  estimator::EstimatorConfig cfg;
  int frozen_limit = 50;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--frozen-ticks", frozen_limit, "identical sensor values for this many ticks = frozen sensor");
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("estimator", common.log_level);
  return GuardedMain("estimator", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    estimator::Estimator est(model, cfg);
    ServiceNode node("estimator", common);
    auto in_topic = MakeTopic<toehold_msg_RobotState>(node.participant(), node.mode());
    auto out_topic = MakeTopic<toehold_msg_EstimatorState>(node.participant(), node.mode());
    dds::Reader<toehold_msg_RobotState> reader(node.participant(), in_topic);
    dds::Writer<toehold_msg_EstimatorState> writer(node.participant(), out_topic);
    node.Attach(reader, 1);
    RateLimitedWarning refused("robot_state refused");
    estimator::SensorInput input;
    toehold_msg_RobotState s, last_accepted{};
    toehold_msg_EstimatorState out{};
    TickGate gate;
    uint64_t seq = 0;
    int identical = 0;
    node.SetState(toehold_msg_SERVICE_RUNNING, "");
    node.Run([&](dds_attach_t) {
      while (reader.Take(s)) {
        const TickGate::Verdict verdict = gate.Check(s.header.tick);
        if (verdict == TickGate::Verdict::kRepeat) {
          writer.Write(out);  // the robot re-sent this tick: so do we
          continue;
        }
        if (verdict == TickGate::Verdict::kStale) {
          node.CountRejected();
          refused.Report(gate.StaleReason(s.header.tick));
          continue;
        }
        std::string why;
        if (s.joint_name_hash != model.joint_name_hash()) {
          why = "joint-name hash: expected " + std::to_string(model.joint_name_hash()) + ", got " +
                std::to_string(s.joint_name_hash) + " (the robot's joint list differs from the URDF)";
        }
        // Frozen sensor: positions that do not change while the velocities say
        // they should (a robot truly at rest reports zero velocity).
        double speed = 0;
        for (double x : s.qd) speed = std::max(speed, std::abs(x));
        if (why.empty() && gate.have() && speed > 1e-6 && std::memcmp(s.q, last_accepted.q, sizeof s.q) == 0) {
          if (++identical >= frozen_limit) {
            why = "joint positions unchanged for " + std::to_string(identical) + " ticks while velocities reach " +
                  std::to_string(speed) + " rad/s (frozen sensor)";
          }
        } else {
          identical = 0;
        }
        if (why.empty()) {
          FromMessage(s, input);
          if (!est.Update(input)) why = est.why();
        }
        std::memset(&out, 0, sizeof out);
        if (why.empty()) {
          ToMessage(est.output(), out);
        } else {
          node.CountRejected();
          refused.Report(why);
          out.valid = false;
        }
        out.header = s.header;
        out.header.seq = ++seq;
        writer.Write(out);
        gate.Accept(s.header.tick);
        last_accepted = s;
        node.NoteTick(s.header.tick);
      }
    });
    return 0;
  });
}
