// toehold-test-controller: a process that plays the controller for plant
// and bridge tests over DDS. Lockstep: answers every robot_state tick with a
// joint_command of the same tick (re-sends it when the same tick comes
// again); realtime: answers every arrival. Torques: RNEA gravity
// compensation plus a stabilising PD (--gravity-comp) or joint damping.
// Can inject command faults at chosen ticks, dump the robot_state CDR
// stream, and write a JSON summary of what the ground truth did.
#include <dds/ddsi/ddsi_serdata.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "standing_controller.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/service.hpp"

using namespace toehold;
using namespace toehold::services;

namespace {

struct Fault {
  std::string kind;  // nan, inf, wrong-hash, stale, future, bad-mode, negative-damping, duplicate, drop, delay
  uint64_t tick;
};

Fault ParseFault(const std::string& text) {
  const auto at = text.find('@');
  if (at == std::string::npos) throw std::invalid_argument("--fault: expected KIND@TICK, got '" + text + "'");
  return {text.substr(0, at), std::stoull(text.substr(at + 1))};
}

}  // namespace

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-test-controller: controller stand-in for plant and bridge tests"};
  CommonOptions common;
  AddCommonOptions(app, common);
  bool gravity_comp = false;
  std::string dump_path, summary_path;
  std::vector<std::string> fault_texts;
  uint64_t stop_after = 0;
  double delay_ms = 0;
  double constant_torque = 0;
  app.add_option("--constant-torque", constant_torque, "send this torque on every joint (instead of damping)");
  app.add_flag("--gravity-comp", gravity_comp, "RNEA gravity compensation + PD (needs ground_truth)");
  app.add_option("--dump", dump_path, "write each tick's first robot_state CDR sample here");
  app.add_option("--summary", summary_path, "write a JSON summary at exit");
  app.add_option("--fault", fault_texts,
                 "KIND@TICK: nan, inf, wrong-hash, stale, future, bad-mode, negative-damping, "
                 "duplicate, drop, delay");
  app.add_option("--delay-ms", delay_ms, "how late a 'delay' fault sends");
  app.add_option("--stop-after", stop_after, "stop sending commands after this tick (0: never)");
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("test-controller", common.log_level);
  return GuardedMain("test-controller", [&]() -> int {
    std::multimap<uint64_t, std::string> faults;
    for (const auto& t : fault_texts) {
      const Fault f = ParseFault(t);
      faults.emplace(f.tick, f.kind);
    }
    const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
    ServiceNode node("test-controller", common);
    auto state_topic = MakeTopic<toehold_msg_RobotState>(node.participant(), node.mode());
    auto truth_topic = MakeTopic<toehold_msg_GroundTruth>(node.participant(), node.mode());
    auto command_topic = MakeTopic<toehold_msg_JointCommand>(node.participant(), node.mode());
    dds::RawReader state_reader(node.participant(), state_topic);
    dds::Reader<toehold_msg_GroundTruth> truth_reader(node.participant(), truth_topic);
    dds::Writer<toehold_msg_JointCommand> command_writer(node.participant(), command_topic);
    node.Attach(state_reader, 1);
    node.Attach(truth_reader, 2);

    std::ofstream dump;
    if (!dump_path.empty()) dump.open(dump_path, std::ios::binary);
    std::map<uint64_t, toehold_msg_GroundTruth> truths;
    std::optional<testkit::StandingController> standing;
    std::optional<toehold_msg_GroundTruth> first_truth, last_truth;
    uint32_t max_non_foot = 0;
    uint64_t last_tick = 0, commands = 0, samples = 0;
    bool have_tick = false;
    toehold_msg_JointCommand cmd{};
    std::vector<std::pair<std::chrono::steady_clock::time_point, toehold_msg_JointCommand>> delayed;
    double max_pelvis_drift = 0;

    // Lockstep: a tick is handled once all its inputs are there (the state,
    // and with --gravity-comp the first tick's ground truth).
    std::optional<std::pair<toehold_msg_RobotState, std::vector<uint8_t>>> pending;
    auto handle_state = [&](const toehold_msg_RobotState& s, const uint8_t* cdr, uint32_t cdr_size) {
      const uint64_t tick = s.header.tick;
      if (gravity_comp && !standing && !truths.count(tick) && !(have_tick && tick <= last_tick)) {
        pending.emplace(s, std::vector<uint8_t>(cdr, cdr + cdr_size));
        return;
      }
      ++samples;
      const bool repeat = have_tick && tick == last_tick;
      if (have_tick && tick < last_tick) return;  // old sample
      if (repeat) {
        // The plant is still waiting for this tick (our command was lost): send it again.
        if (node.mode() == TimeMode::kLockstep) command_writer.Write(cmd);
        return;
      }
      if (dump.is_open()) dump.write(reinterpret_cast<const char*>(cdr), cdr_size);
      have_tick = true;
      last_tick = tick;
      if (stop_after > 0 && tick > stop_after) return;
      std::memset(&cmd, 0, sizeof cmd);
      cmd.header.tick = tick;
      cmd.header.stamp_ns = s.header.stamp_ns;
      cmd.header.seq = ++commands;
      cmd.joint_name_hash = model.joint_name_hash();
      cmd.mode = toehold_msg_COMMAND_DAMPING;
      cmd.damping = 5.0;
      if (constant_torque != 0) {
        cmd.mode = toehold_msg_COMMAND_TORQUE;
        for (double& t : cmd.tau) t = constant_torque;
      }
      const Eigen::Map<const Eigen::VectorXd> q(s.q, kNumJoints), qd(s.qd, kNumJoints);
      if (gravity_comp && q.allFinite()) {
        if (!standing) {
          auto it = truths.find(tick);
          if (it != truths.end()) {
            Eigen::VectorXd q_ref = model.NeutralConfiguration();
            const auto& p = it->second.pelvis;
            q_ref.head<3>() << p.position.x, p.position.y, p.position.z;
            q_ref.segment<4>(3) << p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w;
            q_ref.tail(kNumJoints) = q;
            standing.emplace(model, q_ref);
          }
        }
        if (standing) {
          cmd.mode = toehold_msg_COMMAND_TORQUE;
          const Eigen::VectorXd tau = standing->Torque(q, qd);
          for (int j = 0; j < kNumJoints; ++j) cmd.tau[j] = tau(j);
        }
      }
      bool send = true;
      // Each fault fires once, on the first command at or after its tick (on
      // the wall clock a controller that lags may never see that very tick).
      std::vector<std::string> due;
      while (!faults.empty() && faults.begin()->first <= tick) {
        due.push_back(faults.begin()->second);
        faults.erase(faults.begin());
      }
      for (const std::string& kind : due) {
        toehold_msg_JointCommand bad = cmd;
        if (kind == "nan")
          bad.tau[3] = std::nan("");
        else if (kind == "inf")
          bad.tau[0] = INFINITY;
        else if (kind == "wrong-hash")
          bad.joint_name_hash ^= 1;
        else if (kind == "stale")
          bad.header.tick = tick - 1;
        else if (kind == "future")
          bad.header.tick = tick + 5;
        else if (kind == "bad-mode")
          bad.mode = static_cast<toehold_msg_CommandMode>(7);
        else if (kind == "negative-damping") {
          bad.mode = toehold_msg_COMMAND_DAMPING;
          bad.damping = -3;
        } else if (kind == "duplicate") {
          command_writer.Write(cmd);
        } else if (kind == "drop") {
          send = false;
          continue;
        } else if (kind == "delay") {
          delayed.emplace_back(std::chrono::steady_clock::now() + std::chrono::microseconds(int64_t(delay_ms * 1e3)),
                               cmd);
          send = false;
          continue;
        } else {
          throw std::invalid_argument("--fault: unknown kind '" + kind + "'");
        }
        if (kind != "duplicate") {
          command_writer.Write(bad);
          // A faulty command for the current tick makes the plant step in damping:
          // the good one would then be stale, so it is not sent.
          if (bad.header.tick == tick && node.mode() == TimeMode::kLockstep) send = false;
        }
      }
      if (send) command_writer.Write(cmd);
    };

    node.SetState(toehold_msg_SERVICE_RUNNING, gravity_comp ? "gravity compensation" : "damping");
    node.Run(
        [&](dds_attach_t token) {
          if (token == 2) {
            toehold_msg_GroundTruth g;
            while (truth_reader.Take(g)) {
              if (!first_truth) first_truth = g;
              last_truth = g;
              max_non_foot = std::max(max_non_foot, g.non_foot_contact_count);
              const double dx = g.pelvis.position.x - first_truth->pelvis.position.x;
              const double dy = g.pelvis.position.y - first_truth->pelvis.position.y;
              const double dz = g.pelvis.position.z - first_truth->pelvis.position.z;
              max_pelvis_drift = std::max(max_pelvis_drift, std::sqrt(dx * dx + dy * dy + dz * dz));
              truths[g.header.tick] = g;
              while (truths.size() > 64) truths.erase(truths.begin());
            }
            if (pending && truths.count(pending->first.header.tick)) {
              auto p = std::move(*pending);
              pending.reset();
              handle_state(p.first, p.second.data(), static_cast<uint32_t>(p.second.size()));
            }
            return;
          }
          ddsi_serdata* batch[8];
          dds_sample_info_t infos[8];
          dds_return_t n;
          while ((n = dds::Check(dds_takecdr(state_reader.handle(), batch, 8, infos, DDS_ANY_STATE), "dds_takecdr")) >
                 0) {
            for (dds_return_t k = 0; k < n; ++k) {
              if (infos[k].valid_data) {
                const uint32_t size = ddsi_serdata_size(batch[k]);
                std::vector<uint8_t> bytes(size);
                ddsi_serdata_to_ser(batch[k], 0, size, bytes.data());
                toehold_msg_RobotState s;
                std::memset(&s, 0, sizeof s);
                ddsi_serdata_to_sample(batch[k], &s, nullptr, nullptr);
                // Ground truth of this tick arrives first in lockstep; take it now.
                toehold_msg_GroundTruth g;
                while (truth_reader.Take(g))
                  truths[g.header.tick] = g, last_truth = g, first_truth = first_truth ? first_truth : std::optional(g);
                handle_state(s, bytes.data(), size);
              }
              ddsi_serdata_unref(batch[k]);
            }
          }
        },
        [&] {
          const auto now = std::chrono::steady_clock::now();
          for (auto it = delayed.begin(); it != delayed.end();) {
            if (it->first <= now) {
              command_writer.Write(it->second);
              it = delayed.erase(it);
            } else {
              ++it;
            }
          }
        },
        [&]() -> std::chrono::nanoseconds {
          if (delayed.empty()) return std::chrono::milliseconds(100);
          return std::max(std::chrono::nanoseconds(0), delayed.front().first - std::chrono::steady_clock::now());
        });
    if (!summary_path.empty()) {
      nlohmann::json j;
      j["samples"] = samples;
      j["last_tick"] = last_tick;
      j["commands"] = commands;
      j["max_non_foot_contacts"] = max_non_foot;
      j["max_pelvis_drift_m"] = max_pelvis_drift;
      if (first_truth && last_truth) {
        j["pelvis_z_start"] = first_truth->pelvis.position.z;
        j["pelvis_z_end"] = last_truth->pelvis.position.z;
        j["com_z_end"] = last_truth->com.z;
      }
      std::ofstream(summary_path) << j.dump(2) << "\n";
    }
    return 0;
  });
}
