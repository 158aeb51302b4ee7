// toehold-estimator: floating-base state, CoM, momentum and ICP from
// robot_state alone (never ground_truth); publishes estimator_state for
// every tick. A robot_state that cannot be trusted (NaN, wrong joint-name
// hash, frozen, stale or out of order) is refused and counted; for its
// tick an estimator_state with valid = false goes out so the controller
// falls back to its safe mode instead of the chain stalling. A new source of
// robot_state (the robot's bridge or the plant restarted, its ticks from 0)
// starts the estimate again as at start-up (a new world frame) and
// estimator_state goes out on a new writer: the planner and the controller
// then start again too. An estimator started again itself (deploy/launch's
// TOEHOLD_RESTART) takes its world frame from the planner's last reference
// (the feet in support where the planner has them), not from the scenario's
// start: the footsteps, the stairs and the estimate stay in one frame.
#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include "toehold/services/scenario.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_steps.hpp"

using namespace toehold;
using namespace toehold::services;

namespace {

// An estimator started again: its world frame from the newest planner_reference the planner's writer keeps
// (transient-local), waited for at most timeout_s; without one, the scenario's start (said so).
void AnchorFromPlanner(ServiceNode& node, EstimatorStep& step, double timeout_s) {
  auto topic = MakeTopic<toehold_msg_PlannerReference>(node.participant(), node.mode());
  dds::Reader<toehold_msg_PlannerReference> history(node.participant(), topic,
                                                    dds::Qos::HistoryReader(topic.profile(), 64));
  toehold_msg_PlannerReference ref{}, newest{};
  bool have = false;
  const auto start = std::chrono::steady_clock::now();
  auto last_sample = start;
  // The history comes in a burst once the writer is matched: take it until 0.1 s passes without a sample.
  while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(timeout_s)) {
    while (history.Take(ref)) {
      if (!have || ref.header.tick >= newest.header.tick) newest = ref;
      have = true;
      last_sample = std::chrono::steady_clock::now();
    }
    if (have && std::chrono::steady_clock::now() - last_sample > std::chrono::milliseconds(100)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (have && step.AnchorWorld(newest)) {
    const auto& l = newest.feet[0].pose.position;
    const auto& r = newest.feet[1].pose.position;
    spdlog::info(
        "started again: the world frame from the planner's reference of tick {} (soles at ({:.3f}, {:.3f}, {:.3f}) "
        "and ({:.3f}, {:.3f}, {:.3f}) m)",
        newest.header.tick, l.x, l.y, l.z, r.x, r.y, r.z);
  } else {
    spdlog::warn(
        "started again, but {} within {:.1f} s: the world frame is the scenario's start, not the one the planner's "
        "footsteps are in",
        have ? "the planner's last reference has no foot in support" : "no planner_reference", timeout_s);
  }
}

}  // namespace

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-estimator: floating base, CoM, momentum, ICP from robot_state (never ground_truth)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  std::string urdf = TOEHOLD_URDF_PATH;
  estimator::EstimatorConfig cfg;
  int frozen_limit = 50;
  uint32_t wait_readers = 0;
  double anchor_timeout_s = 3.0;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--anchor-timeout", anchor_timeout_s,
                 "s a restarted estimator (TOEHOLD_RESTART) waits for the planner's last reference, its world frame")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--frozen-ticks", frozen_limit, "identical sensor values for this many ticks = frozen sensor");
  app.add_option("--sole-stiffness", cfg.sole_stiffness,
                 "N/m per contact point: the soles sink f_n / k when loaded (0: rigid)")
      ->check(CLI::Range(0.0, 1e12));
  app.add_flag("--imu-at-its-point", cfg.imu_at_its_point,
               "integrate the accelerometer at the IMU's own point (off: as the pelvis origin's, the gait's tuning)");
  app.add_option("--settle-dead-reckoning", cfg.settle_dead_reckoning,
                 "s a landing foot keeps settling on the IMU when the stance foot bounces off (0: off)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--flicker-time", cfg.flicker_time,
                 "s: a contact point unloaded at most this long keeps its anchor when it reloads near it (a bounce)")
      ->check(CLI::Range(0.0, 1e6));
  auto* orientation_noise =
      app.add_option("--imu-orientation-noise", cfg.imu_orientation_noise,
                     "rad: the IMU orientation reading's noise (stddev), for the attitude filter (0: taken as read)")
          ->check(CLI::Range(0.0, 1.0));
  auto* gyro_noise =
      app.add_option("--gyro-noise", cfg.gyro_noise, "rad/s: the gyro's noise (stddev)")->check(CLI::Range(0.0, 10.0));
  std::string scenario_name;
  app.add_option("--scenario", scenario_name,
                 "scenario (name or path): its robot.pelvis_position x, y set the world frame (default: the pelvis "
                 "at 0, 0), its sensors section the IMU noise (unless given above)");
  app.add_option("--wait-readers", wait_readers,
                 "before the first estimator_state, wait for this many readers (planner, controller, recorder)")
      ->check(CLI::Range(0, 64));
  CLI11_PARSE(app, argc, argv);
  SetUpLogging("estimator", common.log_level);
  return GuardedMain("estimator", [&] {
    const model::Model model = model::Model::FromUrdfFile(urdf);
    if (!scenario_name.empty()) {
      const estimator::EstimatorConfig given = cfg;
      ConfigureEstimator(LoadScenario(ScenarioPath(scenario_name), model), cfg);
      if (orientation_noise->count()) cfg.imu_orientation_noise = given.imu_orientation_noise;
      if (gyro_noise->count()) cfg.gyro_noise = given.gyro_noise;
      spdlog::info("scenario '{}': the world frame has the pelvis at ({:.3f}, {:.3f}) at the start", scenario_name,
                   cfg.initial_pelvis_xy.x(), cfg.initial_pelvis_xy.y());
    }
    if (const double gain = estimator::AttitudeGain(cfg); gain < 1) {
      spdlog::info("attitude filter: IMU orientation noise {} rad, gyro noise {} rad/s: gain {:.4f} per tick",
                   cfg.imu_orientation_noise, cfg.gyro_noise, gain);
    }
    RestartableStep<EstimatorStep> step(
        [&](std::optional<EstimatorStep>& s) { s.emplace(model, cfg, frozen_limit, /*lockstep=*/!common.realtime); });
    ServiceNode node("estimator", common);
    auto in_topic = MakeTopic<toehold_msg_RobotState>(node.participant(), node.mode());
    auto out_topic = MakeTopic<toehold_msg_EstimatorState>(node.participant(), node.mode());
    SourceReader<toehold_msg_RobotState> reader(node.participant(), in_topic);
    dds::Writer<toehold_msg_EstimatorState> writer(node.participant(), out_topic);
    // Started again by deploy/launch after a death (TOEHOLD_RESTART): the world frame is the planner's, whose
    // footsteps are in it, from its last reference's feet (its writer keeps them), not the scenario's start.
    if (RestartNumber() > 0) AnchorFromPlanner(node, *step.operator->(), anchor_timeout_s);
    node.Attach(reader.reader(), 1);
    toehold_msg_RobotState s;
    bool waited = false;
    node.SetState(toehold_msg_SERVICE_RUNNING, "");
    node.Run([&](dds_attach_t) {
      while (reader.Take(s)) {
        if (reader.NewSource()) {
          step.Restart();
          writer = dds::Writer<toehold_msg_EstimatorState>(node.participant(), out_topic);
          waited = false;
        }
        const StepOutcome outcome = step->Process(s);
        if (outcome == StepOutcome::kNone) continue;
        WaitForReadersOnce(writer, wait_readers, waited, "estimator_state");
        writer.Write(step->output());
        node.NoteTick(s.header.tick);
      }
      node.SetRejected(step.rejected() + reader.refused());
    });
    return 0;
  });
}
