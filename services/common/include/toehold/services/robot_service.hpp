// The service loop on the robot side of the seam, shared by toehold-plant
// (ODE) and toehold-bridge-mock: publishes robot_state (and ground_truth for
// a simulation) every tick and applies joint_command.
//
// Lockstep: publish the state of tick k, wait for the joint_command of tick
// k, step, repeat; deterministic. A command for tick k that fails its checks
// is refused and counted, and tick k runs in joint damping (safe) so the
// chain never stalls on a bad sample. While no command comes the state of
// tick k is re-sent (the very same sample) so a late-joining controller
// still gets it.
//
// Pipelined lockstep (`pipeline`): the state of tick k is published, then
// the plant steps k -> k+1 with the command of tick k-1 while estimator,
// planner and controller compute the command of tick k — a fixed one-tick
// actuation delay, as on hardware, and still deterministic. The plant
// waits at tick 0 for the chain's first command (late joiners get state 0
// again), steps 0 -> 1 in joint damping, and 1 -> 2 with tick 0's command.
//
// Realtime: wall clock at 1 kHz, zero-order hold on the newest valid
// command; after `safe_timeout` without one, joint damping and state SAFE.
//
// A watchdog's safe mode (either mode's: the stack went silent while it
// drove the robot) latches with `resume_after_watchdog`: valid commands keep
// the robot in damping until an operator resume (OPERATOR_RESUME on
// operator_command, `toehold-operator --resume`). So does a start after a
// crash (`start_latched`).
#pragma once

#include <array>
#include <chrono>
#include <deque>
#include <optional>

#include "toehold/plant/robot_interface.hpp"
#include "toehold/plant/simulation.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/service.hpp"
#include "toehold/services/tick.hpp"

namespace toehold::services {

struct RobotServiceOptions {
  double duration_s = 0;          // sim/run length; 0 = until SIGINT
  double safe_timeout_s = 0.020;  // realtime watchdog
  // Lockstep watchdog, s (0: off): with no valid joint_command for the
  // pending tick this long, joint damping. A simulation's time stands still
  // while it waits (the plant: off); a robot's hardware does not, and keeps
  // applying the last command (a bridge: on).
  double lockstep_timeout_s = 0;
  // Lockstep: step k -> k+1 with the command of tick k-1 (one tick of
  // actuation delay, the plant's step overlapping the chain's compute).
  bool pipeline = false;
  // Realtime: a command at most this many ticks behind the robot's tick, and
  // this many admissible commands in a row before torque resumes after safe mode.
  uint64_t max_command_age = RealtimeCommandGate::kDefaultMaxAge;
  int rearm_commands = RealtimeCommandGate::kDefaultRearm;
  // After a watchdog's safe mode (the stack went silent while driving the
  // robot) hold joint damping until an operator resume (OPERATOR_RESUME),
  // whatever commands come; then re-arm as after any safe mode. Off: valid
  // commands alone re-arm the robot (the simulated plant's default; a
  // bridge's is on).
  bool resume_after_watchdog = false;
  // Start with that latch tripped (with resume_after_watchdog): a robot
  // service started again after it died (deploy/launch sets TOEHOLD_RESTART
  // in a restarted service's environment) does not know what the robot did
  // meanwhile, so it holds joint damping until an operator resume.
  bool start_latched = false;
  int restart = 0;            // TOEHOLD_RESTART: this start's number after deaths (0: the first start)
  double safe_damping = 8.0;  // N m s/rad in safe mode
  double republish_s = 0.1;   // lockstep: re-send the pending state
  // Before the first state: wait (up to wait_timeout_s) for this many
  // robot_state and ground_truth readers, so a recorder hears tick 0.
  uint32_t wait_state_readers = 0, wait_truth_readers = 0;
  double wait_timeout_s = 20;
};

// Faults a mock bridge injects into its robot_state stream.
struct SensorFaults {
  int drop_every = 0;         // drop every N-th sample
  int duplicate_every = 0;    // send every N-th sample twice
  int nan_every = 0;          // every N-th sample has q[0] = NaN
  bool wrong_hash = false;    // announce a different joint list
  int64_t freeze_after = -1;  // sensor values stop changing after this tick (ticks still advance)
  double delay_ms = 0;        // every sample leaves this much later
  bool any() const {
    return drop_every || duplicate_every || nan_every || wrong_hash || freeze_after >= 0 || delay_ms > 0;
  }
};
void AddSensorFaultOptions(CLI::App& app, SensorFaults& faults);
// --max-command-age, --rearm-commands (realtime command admission), --lockstep-timeout (the lockstep watchdog),
// --resume-after-watchdog / --auto-rearm (whether a watchdog's safe mode waits for an operator resume).
void AddCommandGateOptions(CLI::App& app, RobotServiceOptions& options);

class RobotService {
 public:
  // `sim`: the same robot's simulation side when it is one (ground truth,
  // perturbations), else nullptr (a real-robot bridge).
  RobotService(ServiceNode& node, plant::RobotInterface& robot, uint64_t joint_name_hash, RobotServiceOptions options,
               plant::SimulationInterface* sim = nullptr, SensorFaults faults = {});
  void Run();
  uint64_t tick() const { return tick_; }
  // The tick whose joint_command the lockstep plant waits for.
  // Pipelined: tick 0's before the first step, then tick k-1's at tick k.
  uint64_t pending_command_tick() const { return opt_.pipeline && tick_ > 0 ? tick_ - 1 : tick_; }
  uint64_t refused_commands() const { return refused_.total() + command_reader_.refused(); }

 private:
  void PublishState();
  void Flush(bool force);
  void Advance();
  void StepIntoPipeline(uint64_t command_tick);
  void OnCommands();
  void OnPerturbations();
  void OnOperator();
  // Trips the latch (with resume_after_watchdog) and says so: log, SAFE status.
  void Latch(const std::string& why);
  std::optional<std::chrono::steady_clock::time_point> WatchdogDue(bool lockstep) const;
  void CheckWatchdog(bool lockstep);
  void EnterSafe(const std::string& why);

  ServiceNode& node_;
  plant::RobotInterface& robot_;
  plant::SimulationInterface* sim_;
  uint64_t hash_;
  RobotServiceOptions opt_;
  SensorFaults faults_;
  dds::Topic state_topic_, truth_topic_, command_topic_, perturbation_topic_, operator_topic_;
  dds::Writer<toehold_msg_RobotState> state_writer_;
  dds::Writer<toehold_msg_GroundTruth> truth_writer_;
  SourceReader<toehold_msg_JointCommand> command_reader_;  // the controller's commands only
  dds::Reader<toehold_msg_Perturbation> perturbation_reader_;
  dds::Reader<toehold_msg_OperatorCommand> operator_reader_;  // OPERATOR_RESUME only

  plant::SensorReading reading_;
  plant::JointCommandIn command_in_{plant::CommandMode::kDamping, Eigen::VectorXd::Zero(kNumJoints), 0};
  toehold_msg_RobotState state_msg_{};
  toehold_msg_GroundTruth truth_msg_{};
  toehold_msg_RobotState frozen_{};
  uint64_t tick_ = 0;
  bool have_command_ = false;
  uint64_t samples_ = 0;
  uint64_t foreign_counted_ = 0;  // command_reader_.refused() already in the node's count
  std::deque<std::pair<std::chrono::steady_clock::time_point, toehold_msg_RobotState>> delayed_;
  std::chrono::steady_clock::time_point last_publish_{}, last_valid_command_{}, next_tick_{};
  RateLimitedWarning refused_{"joint_command refused"};
  RateLimitedWarning bad_perturbation_{"sim/perturbation refused"};
  bool safe_ = false;
  bool finished_ = false;
  RealtimeCommandGate gate_;
  FaultLatch latch_;
  // Timing, logged at exit ("timing: {json}", deploy/bench reads it): when
  // each recent tick's state went out, the latency from there to the
  // receipt of that tick's command, and (realtime) the ticks stepped
  // without their own command: the missed deadlines.
  static constexpr uint64_t kPublishRing = 64;
  std::array<std::chrono::steady_clock::time_point, kPublishRing> published_{};
  LatencyHistogram latency_;
  uint64_t stepped_ = 0, missed_ = 0;
  std::chrono::steady_clock::time_point first_step_{}, last_step_{};  // the run's wall time, for its realtime factor
  bool have_applied_ = false;
  uint64_t applied_tick_ = 0;  // the tick of the command the robot applies
};

}  // namespace toehold::services
