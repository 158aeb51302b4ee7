#include "sim.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <stdexcept>
#include <utility>

#include "../recorder/scenario_record.hpp"
#include "toehold/plant/ode_plant.hpp"
#include "toehold/services/recording.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/scenario.hpp"
#include "toehold/services/stack_steps.hpp"

namespace toehold::services {

namespace {

struct GainField {
  const char* name;
  double controller::Gains::*field;
  bool controller::Gains::*flag = nullptr;  // a switch instead (field null): true / false
};

constexpr auto kGainFields = std::to_array<GainField>({
    {"k_ic", &controller::Gains::k_ic},
    {"k_z", &controller::Gains::k_z},
    {"b_z", &controller::Gains::b_z},
    {"f_z_min_fraction", &controller::Gains::f_z_min_fraction},
    {"f_z_max_fraction", &controller::Gains::f_z_max_fraction},
    {"min_pendulum_length", &controller::Gains::min_pendulum_length},
    {"min_com_height", &controller::Gains::min_com_height},
    {"max_cmp_offset", &controller::Gains::max_cmp_offset},
    {"toe_line_margin", &controller::Gains::toe_line_margin},
    {"flat_corner_margin", &controller::Gains::flat_corner_margin},
    {"contact_radius", &controller::Gains::contact_radius},
    {"k_yaw", &controller::Gains::k_yaw},
    {"b_yaw", &controller::Gains::b_yaw},
    {"friction_coefficient", &controller::Gains::friction_coefficient},
    {"k_tilt", &controller::Gains::k_tilt},
    {"b_tilt", &controller::Gains::b_tilt},
    {"k_u", &controller::Gains::k_u},
    {"b_u", &controller::Gains::b_u},
    {"kp_foot", &controller::Gains::kp_foot},
    {"kd_foot", &controller::Gains::kd_foot},
    {"kp_foot_rot", &controller::Gains::kp_foot_rot},
    {"kd_foot_rot", &controller::Gains::kd_foot_rot},
    {"dls_epsilon", &controller::Gains::dls_epsilon},
    {"dls_lambda_max", &controller::Gains::dls_lambda_max},
    {"dls_at_sole", nullptr, &controller::Gains::dls_at_sole},
    {"cop_on_edge", &controller::Gains::cop_on_edge},
    {"limit_swing_ankles", nullptr, &controller::Gains::limit_swing_ankles},
    {"limit_upper_body", nullptr, &controller::Gains::limit_upper_body},
    {"escape_gain", &controller::Gains::escape_gain},
    {"escape_knee_angle", &controller::Gains::escape_knee_angle},
    {"limit_deceleration", &controller::Gains::limit_deceleration},
    {"limit_margin", &controller::Gains::limit_margin},
    {"limit_time_constant", &controller::Gains::limit_time_constant},
    {"limit_touch_speed", &controller::Gains::limit_touch_speed},
    {"damping", &controller::Gains::damping},
    {"actuation_delay", &controller::Gains::actuation_delay},
});

}  // namespace

std::vector<std::string> ControllerGainNames() {
  std::vector<std::string> names;
  for (const GainField& g : kGainFields) {
    names.emplace_back(g.name);
  }
  return names;
}

void SetControllerGain(controller::Gains& gains, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  const std::string name = assignment.substr(0, eq);
  if (eq == std::string::npos) throw ScenarioError("controller gain '" + assignment + "': expected name=value");
  for (const GainField& g : kGainFields) {
    if (name != g.name) continue;
    const std::string text = assignment.substr(eq + 1);
    if (g.flag != nullptr) {
      if (text != "true" && text != "false") {
        throw ScenarioError("controller gain '" + name + "': expected true or false, got '" + text + "'");
      }
      gains.*g.flag = text == "true";
      return;
    }
    size_t used = 0;
    double value = 0;
    try {
      value = std::stod(assignment.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != assignment.size() - eq - 1 || !std::isfinite(value)) {
      throw ScenarioError("controller gain '" + name + "': expected a finite number, got '" +
                          assignment.substr(eq + 1) + "'");
    }
    gains.*g.field = value;
    return;
  }
  std::string known;
  for (const std::string& n : ControllerGainNames()) known += (known.empty() ? "" : ", ") + n;
  throw ScenarioError("controller gain '" + name + "': no such gain (known: " + known + ")");
}

namespace {

// The recording of a sim run: the stack's topics, stamped with the wall
// clock at which the loop produced each sample (as the recorder stamps
// receipt), so realtime factors read the same way.
class SimRecording {
 public:
  // `scenario`: the toehold.scenario metadata record's values (first in the file).
  SimRecording(const std::string& path, const std::map<std::string, std::string>& scenario) {
    mcap::Writer::Options options;
    options.library = "toehold-sim";
    writer_.Open(path, options);
    writer_.AddMetadata(kScenarioMetadataName, scenario);
    RecordingChannels channels;
    for (const TopicInfo& info : kAllTopics) {
      streams_.push_back(Stream{&info, channels.Add(writer_, info, TimeMode::kLockstep),
                                std::make_unique<CdrEncoder>(*info.descriptor), 0});
    }
  }
  template <class T>
  void Write(const T& sample) {
    Stream& s = Find(TopicOf<T>::kInfo.name);
    const std::vector<uint8_t>& cdr = s.encoder->Encode(&sample);
    const uint64_t now = static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count());
    writer_.Write(s.channel, static_cast<uint32_t>(++s.count), now, now, cdr.data(), cdr.size());
    ++recorded_;
  }
  void Close() { writer_.Close(); }
  uint64_t recorded() const { return recorded_; }

 private:
  struct Stream {
    const TopicInfo* info;
    uint16_t channel;
    std::unique_ptr<CdrEncoder> encoder;
    uint64_t count;
  };
  Stream& Find(std::string_view topic) {
    for (Stream& s : streams_) {
      if (s.info->name == topic) return s;
    }
    throw std::logic_error("no stream for " + std::string(topic));
  }
  mcap::Writer writer_;
  std::vector<Stream> streams_;
  uint64_t recorded_ = 0;
};

}  // namespace

SimSummary RunSim(const SimOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  const model::Model model = model::Model::FromUrdfFile(opt.urdf);
  const Scenario scenario = LoadScenario(ScenarioPath(opt.scenario), model, opt.scenario_overrides);
  controller::Gains gains;
  if (opt.pipeline) gains.actuation_delay = kPipelineActuationDelay;
  for (const std::string& g : opt.gain_overrides) SetControllerGain(gains, g);
  const double duration = opt.duration >= 0 ? opt.duration : scenario.duration;

  plant::OdePlant robot(model, scenario.plant);
  planner::PlannerConfig planner_config;
  planner_config.walking = scenario.walking;
  estimator::EstimatorConfig estimator_config;
  estimator_config.sole_stiffness = opt.sole_stiffness;
  estimator_config.imu_at_its_point = opt.imu_at_its_point;
  estimator_config.settle_dead_reckoning = opt.settle_dead_reckoning;
  estimator_config.flicker_time = opt.flicker_time;
  ConfigureEstimator(scenario, estimator_config);
  EstimatorStep estimator(model, estimator_config);
  PlannerStep planner(model, planner_config);
  ControllerStep controller(model, gains, /*lockstep=*/true);
  std::unique_ptr<SimRecording> recording;
  if (!opt.recording.empty()) {
    recording = std::make_unique<SimRecording>(
        opt.recording, ScenarioMetadata(scenario, opt.scenario, opt.scenario_overrides, opt.urdf));
  }
  auto record = [&](const auto& sample) {
    if (recording) recording->Write(sample);
  };
  spdlog::info("scenario '{}': {} ground, {:.2f} s, {} steps, controller gains {} overridden", scenario.name,
               scenario.plant.stairs ? "stairs" : "flat", duration, scenario.walking.steps, opt.gain_overrides.size());
  if (const std::string w = DurationWarning(scenario, duration); !w.empty()) spdlog::warn("{}", w);

  // The operator's commands, as toehold-operator sends them.
  FootstepPlan plan;
  if (!opt.plan.empty()) plan = LoadFootstepPlan(opt.plan);
  const double start_at = opt.start_at >= 0 ? opt.start_at : scenario.start_time;
  for (const toehold_msg_OperatorCommand& c :
       MakeOperatorCommands(opt.plan.empty() ? nullptr : &plan, start_at, opt.stop_at)) {
    record(c);
    planner.Offer(c);
  }

  // The robot seam (RobotService in lockstep): damping until the first
  // command, the state of tick k, the command of tick k, one step.
  const uint64_t hash = model.joint_name_hash();
  plant::JointCommandIn damping;
  damping.mode = plant::CommandMode::kDamping;
  damping.damping = opt.safe_damping;
  robot.WriteCommand(damping);
  plant::SensorReading reading;
  toehold_msg_RobotState state{};
  toehold_msg_GroundTruth truth{};
  toehold_msg_JointCommand command{};
  uint64_t tick = 0, samples = 0, refused = 0;
  RateLimitedWarning refused_warning("joint_command refused");
  auto publish = [&] {
    robot.ReadSensors(reading);
    ToMessage(reading, hash, state);
    state.header.tick = tick;
    state.header.seq = ++samples;
    ToMessage(robot.ground_truth(), truth);
    truth.header.tick = tick;
    truth.header.seq = samples;
    record(truth);
    record(state);
  };
  publish();
  toehold_msg_JointCommand previous{};
  plant::JointCommandIn command_in{plant::CommandMode::kDamping, Eigen::VectorXd::Zero(kNumJoints), 0};
  auto apply = [&](const toehold_msg_JointCommand& cmd, uint64_t pending) {
    const std::string why = CheckJointCommand(cmd, hash, pending, /*exact_tick=*/true);
    if (why.empty()) {
      FromMessage(cmd, command_in);
      robot.WriteCommand(command_in);
    } else {
      ++refused;
      refused_warning.Report(why);
      robot.WriteCommand(damping);
    }
  };
  // Pipelined (toehold-plant --pipeline): the step k -> k+1 takes the
  // command of tick k-1, as the plant applies it while the chain computes
  // tick k; the order of the two inside one process changes nothing.
  for (bool finished = false;;) {
    bool answered = false;
    if (estimator.Process(state) == StepOutcome::kPublish) {
      const toehold_msg_EstimatorState& est = estimator.output();
      record(est);
      if (planner.Process(est) == StepOutcome::kPublish) {
        record(planner.output());
        controller.OfferReference(planner.output());
      }
      controller.OfferState(est);
      controller.Process([&](const ControllerStep::Output& out) {
        record(*out.command);
        if (out.diagnostics) record(*out.diagnostics);
        if (out.command->header.tick == tick) {
          command = *out.command;
          answered = true;
        }
      });
    }
    if (finished) break;
    if (!answered) {
      throw std::runtime_error("tick " + std::to_string(tick) +
                               ": expected a joint_command from the chain, got none (estimator, planner or controller "
                               "held the tick back)");
    }
    if (!opt.pipeline) {
      apply(command, tick);
    } else if (tick == 0) {
      robot.WriteCommand(damping);  // pipelined: no command exists for 0 -> 1
    } else {
      apply(previous, tick - 1);  // pipelined: tick k-1's command drives k -> k+1
    }
    previous = command;
    robot.Step();
    ++tick;
    publish();
    finished = static_cast<double>(robot.Now()) * 1e-9 >= duration - 1e-12;
  }

  SimSummary summary;
  summary.scenario = scenario.name;
  summary.ticks = tick + 1;
  summary.sim_seconds = static_cast<double>(robot.Now()) * 1e-9;
  summary.steps_planned = static_cast<int>(planner.output().steps_planned);
  summary.steps_completed = static_cast<int>(planner.output().steps_completed);
  summary.planner_fall = planner.planner().fallen();
  summary.refused_commands = refused;
  summary.estimator_rejected = estimator.rejected();
  summary.planner_rejected = planner.rejected();
  summary.controller_rejected = controller.rejected();
  if (recording) {
    recording->Close();
    summary.recorded = recording->recorded();
  }
  summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return summary;
}

}  // namespace toehold::services
