// toehold-estimator: floating-base state, CoM, momentum and ICP from
// robot_state alone (never ground_truth); publishes estimator_state for
// every tick. A robot_state that cannot be trusted (NaN, wrong joint-name
// hash, frozen, stale or out of order) is refused and counted; for its
// tick an estimator_state with valid = false goes out so the controller
// falls back to its safe mode instead of the chain stalling. A new source of
// robot_state (the robot's bridge or the plant restarted, its ticks from 0)
// starts the estimate again as at start-up (a new world frame) and
// estimator_state goes out on a new writer: the planner and the controller
// then start again too.
#include "toehold/services/scenario.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/stack_steps.hpp"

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
  uint32_t wait_readers = 0;
  app.add_option("--urdf", urdf, "robot description");
  app.add_option("--frozen-ticks", frozen_limit, "identical sensor values for this many ticks = frozen sensor");
  app.add_option("--sole-stiffness", cfg.sole_stiffness,
                 "N/m per contact point: the soles sink f_n / k when loaded (0: rigid)")
      ->check(CLI::Range(0.0, 1e12));
  app.add_flag("--imu-at-its-point", cfg.imu_at_its_point,
               "integrate the accelerometer at the IMU's own point (off: as the pelvis origin's, the gait's tuning)");
  app.add_option("--settle-dead-reckoning", cfg.settle_dead_reckoning,
                 "s a landing foot keeps settling on the IMU when the stance foot bounces off (0: off)")
      ->check(CLI::Range(0.0, 1.0));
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
