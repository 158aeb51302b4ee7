// toehold-planner: the walking state machine and its references (paper
// section V). Publishes planner_reference for every estimator_state tick.
// Footsteps and timing come from the scenario's `walking` section (stairs
// from its world) or from an operator footstep plan; operator commands
// carry the simulated time they take effect at (header.stamp_ns, 0 = now),
// so a lockstep run applies them at the same tick every time.
#include "toehold/planner/planner.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/scenario.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_messages.hpp"
#include "toehold/services/wire_conversions.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

using namespace toehold;
using namespace toehold::services;

namespace {

// A footstep plan from the wire; empty string when it is usable.
std::string ReadPlan(const toehold_msg_OperatorCommand& op, std::vector<planner::Footstep>& plan) {
  if (op.footstep_count > 32) return "footstep_count: expected <= 32, got " + std::to_string(op.footstep_count);
  for (uint32_t i = 0; i < op.footstep_count; ++i) {
    const toehold_msg_Footstep& f = op.footsteps[i];
    if (f.side != toehold_msg_SUPPORT_LEFT && f.side != toehold_msg_SUPPORT_RIGHT) {
      return "footsteps[" + std::to_string(i) + "].side: expected SUPPORT_LEFT or SUPPORT_RIGHT, got " + std::to_string(f.side);
    }
    const model::Transform X = wire::Get(f.pose);
    if (!X.p.allFinite() || !X.R.allFinite()) return "footsteps[" + std::to_string(i) + "].pose: expected finite, got NaN or inf";
    planner::Footstep step;
    step.foot = f.side == toehold_msg_SUPPORT_LEFT ? 0 : 1;
    step.sole = X.p;
    step.yaw = model::Yaw(X.R);
    plan.push_back(step);
  }
  if (!(op.swing_time >= 0) || op.swing_time > 5) return "swing_time: expected 0 (keep) or (0, 5] s, got " + std::to_string(op.swing_time);
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-planner: walking state machine and references (paper section V)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH, scenario_name;
  planner::PlannerConfig cfg;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--scenario", scenario_name, "scenario (name or path) whose `walking` section and stairs to use");
  app.add_option("--com-height", cfg.com_height, "CoM height above the soles in halt, m")->check(CLI::Range(0.5, 1.5));
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("planner", common.log_level);
  return GuardedMain("planner", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    if (!scenario_name.empty()) {
      const Scenario sc = LoadScenario(ScenarioPath(scenario_name), model);
      cfg.walking = sc.walking;
      spdlog::info("scenario '{}': {} steps on {}, swing {:.2f} s, transfer {:.2f} s", sc.name, cfg.walking.steps,
                   cfg.walking.stairs ? "stairs" : "flat ground", cfg.walking.swing_time, cfg.walking.transfer_time);
    }
    planner::Planner planner(model, cfg);
    ServiceNode node("planner", common);
    auto est_topic = MakeTopic<toehold_msg_EstimatorState>(node.participant(), node.mode());
    auto op_topic = MakeTopic<toehold_msg_OperatorCommand>(node.participant(), node.mode());
    auto out_topic = MakeTopic<toehold_msg_PlannerReference>(node.participant(), node.mode());
    dds::Reader<toehold_msg_EstimatorState> est_reader(node.participant(), est_topic);
    dds::Reader<toehold_msg_OperatorCommand> op_reader(node.participant(), op_topic);
    dds::Writer<toehold_msg_PlannerReference> writer(node.participant(), out_topic);
    node.Attach(est_reader, 1);
    node.Attach(op_reader, 2);
    RateLimitedWarning refused("estimator_state refused");
    toehold_msg_EstimatorState s;
    toehold_msg_OperatorCommand op;
    toehold_msg_PlannerReference out{};
    planner::PlannerInput input;
    std::vector<toehold_msg_OperatorCommand> pending;  // waiting for their stamp
    pending.reserve(16);
    TickGate gate;
    bool have_plan = false;
    uint64_t seq = 0;
    int64_t now_ns = 0, next_progress_ns = 0;
    auto apply = [&](const toehold_msg_OperatorCommand& c) {
      if (c.header.stamp_ns > 0 && c.header.stamp_ns < now_ns) {
        spdlog::warn("operator command {} applied {:.3f} s late (stamped {:.3f} s)", static_cast<int>(c.action),
                     1e-9 * static_cast<double>(now_ns - c.header.stamp_ns), 1e-9 * static_cast<double>(c.header.stamp_ns));
      }
      if (c.action == toehold_msg_OPERATOR_START) {
        spdlog::info("t = {:.3f} s: {}", 1e-9 * static_cast<double>(now_ns), planner.Start());
      } else if (c.action == toehold_msg_OPERATOR_STOP) {
        spdlog::info("t = {:.3f} s: {}", 1e-9 * static_cast<double>(now_ns), planner.Stop());
      } else if (c.action == toehold_msg_OPERATOR_FOOTSTEP_PLAN) {
        std::vector<planner::Footstep> plan;
        const std::string bad = ReadPlan(c, plan);
        if (!bad.empty()) {
          node.CountRejected();
          spdlog::error("footstep plan refused: {}", bad);
          return;
        }
        spdlog::info("{}", planner.SetFootsteps(std::move(plan), c.swing_time));
      }
    };
    node.SetState(toehold_msg_SERVICE_RUNNING, "halt");
    node.Run([&](dds_attach_t token) {
      if (token == 2) {
        while (op_reader.Take(op)) {
          // No de-duplication by seq: DDS delivers each sample once per reader,
          // and a late joiner may get the writer's history after a live sample.
          if (op.action == toehold_msg_OPERATOR_NONE) continue;
          if (op.header.stamp_ns < 0) {
            node.CountRejected();
            spdlog::error("operator command refused: stamp_ns: expected >= 0 (0 = now), got {}", op.header.stamp_ns);
            continue;
          }
          spdlog::info("operator command {} (seq {}) received, effective at t = {:.3f} s", static_cast<int>(op.action),
                       op.header.seq, 1e-9 * static_cast<double>(op.header.stamp_ns));
          pending.push_back(op);
          std::stable_sort(pending.begin(), pending.end(), [](const auto& a, const auto& b) { return a.header.stamp_ns < b.header.stamp_ns; });
        }
        return;
      }
      while (est_reader.Take(s)) {
        const TickGate::Verdict verdict = gate.Check(s.header.tick);
        if (verdict == TickGate::Verdict::kRepeat) {
          if (have_plan) writer.Write(out);  // the chain re-sent this tick: so do we
          continue;
        }
        if (verdict == TickGate::Verdict::kStale) {
          node.CountRejected();
          refused.Report(gate.StaleReason(s.header.tick));
          continue;
        }
        gate.Accept(s.header.tick);
        const std::string bad = s.valid ? CheckFinite(s) : "estimator marked it invalid";
        if (!bad.empty()) {
          node.CountRejected();
          refused.Report(bad);
          if (!have_plan) continue;  // nothing to hold yet: the controller stays safe
        } else {
          now_ns = s.header.stamp_ns;
          size_t due = 0;
          while (due < pending.size() && pending[due].header.stamp_ns <= now_ns) apply(pending[due++]);
          pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(due));
          FromMessage(s, input);
          const planner::WalkingState before = planner.state();
          ToMessage(planner.Update(input), out);
          // Progress (deploy/run shows it as one line): at every state change and every 0.5 s.
          if (planner.state() != before || now_ns >= next_progress_ns) {
            static constexpr const char* kNames[] = {"halt", "transfer", "single support"};
            const std::string what = std::string(kNames[static_cast<int>(planner.state())]) + ", " +
                                     std::to_string(out.steps_completed) + "/" + std::to_string(out.steps_planned) + " steps";
            if (planner.fallen() && planner.state() != before) {
              spdlog::error("t = {:.3f} s: fall detected (CoM height off z_d by more than {:.2f} m): walking ended in halt",
                            1e-9 * static_cast<double>(now_ns), cfg.walking.fall_height_error);
              node.SetState(toehold_msg_SERVICE_FAULT, "fall detected: " + what);
            } else if (planner.state() != before) {
              node.SetState(toehold_msg_SERVICE_RUNNING, what);
            }
            spdlog::info("progress t = {:.3f} s: {}", 1e-9 * static_cast<double>(now_ns), what);
            next_progress_ns = (now_ns / 500'000'000 + 1) * 500'000'000;
          }
          have_plan = true;
        }
        out.header = s.header;
        out.header.seq = ++seq;
        writer.Write(out);
        node.NoteTick(s.header.tick);
      }
    });
    return 0;
  });
}
