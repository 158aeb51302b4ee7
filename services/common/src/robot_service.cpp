#include "toehold/services/robot_service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "toehold/services/robot_messages.hpp"

namespace toehold::services {

namespace {
constexpr dds_attach_t kCommandToken = 1, kPerturbationToken = 2, kOperatorToken = 3;
constexpr auto kPeriod = std::chrono::milliseconds(1);
// A push from the wire is held to what a scenario file may ask for (scenario.cpp):
constexpr double kMaxPushForce = 1e5;    // N, |f|
constexpr double kMaxPushTorque = 1e5;   // N m, |tau|
constexpr double kMaxPushDuration = 60;  // s
constexpr double kMaxPushLead = 3600;    // s, how far ahead of now it may start

// Why a push from the wire is refused (empty: acceptable). A finite but huge
// wrench would make the simulation diverge; one that ended already, or
// starts in an hour or more, can only pile up in the plant's list.
std::string CheckPush(const plant::PerturbationConfig& p, double now) {
  if (!p.wrench.allFinite() || p.wrench.tail<3>().norm() > kMaxPushForce ||
      p.wrench.head<3>().norm() > kMaxPushTorque) {
    return fmt::format("wrench: expected finite, |f| <= {:g} N and |tau| <= {:g} N m, got |f| = {:g}, |tau| = {:g}",
                       kMaxPushForce, kMaxPushTorque, p.wrench.tail<3>().norm(), p.wrench.head<3>().norm());
  }
  if (!(p.duration >= 0 && p.duration <= kMaxPushDuration)) {
    return fmt::format("duration: expected [0, {:g}] s, got {:g}", kMaxPushDuration, p.duration);
  }
  if (!(p.start + p.duration >= now && p.start <= now + kMaxPushLead)) {
    return fmt::format("start: expected a push not over at t = {:.3f} s and starting within {:g} s, got [{:g}, {:g}] s",
                       now, kMaxPushLead, p.start, p.start + p.duration);
  }
  return {};
}
}  // namespace

void AddCommandGateOptions(CLI::App& app, RobotServiceOptions& options) {
  app.add_option("--max-command-age", options.max_command_age,
                 "realtime: refuse a joint_command more than this many ticks behind the robot's tick")
      ->check(CLI::Range(uint64_t{1}, uint64_t{1000000}));
  app.add_option("--rearm-commands", options.rearm_commands,
                 "realtime: valid joint_command samples in a row before torque resumes after safe mode")
      ->check(CLI::Range(1, 100000));
  app.add_option("--lockstep-timeout", options.lockstep_timeout_s,
                 "lockstep: seconds without a valid joint_command for the pending tick before joint damping (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  app.add_flag("--resume-after-watchdog,!--auto-rearm", options.resume_after_watchdog,
               "after a watchdog's safe mode, hold joint damping until an operator resume (toehold-operator --resume); "
               "--auto-rearm: valid commands alone re-arm the robot")
      ->capture_default_str();
  options.restart = RestartNumber();
  options.start_latched = options.restart > 0;
  app.add_flag("--start-latched", options.start_latched,
               "start in joint damping held until an operator resume, as after a watchdog's safe mode (with "
               "--resume-after-watchdog; on by itself when deploy/launch restarts the service: TOEHOLD_RESTART)")
      ->capture_default_str();
  app.add_flag("--pipeline", options.pipeline,
               "lockstep: step tick k -> k+1 with the joint_command of tick k-1 while the chain computes tick k "
               "(one tick of actuation delay; deterministic)");
}

void AddSensorFaultOptions(CLI::App& app, SensorFaults& f) {
  app.add_option("--drop-every", f.drop_every, "fault: drop every N-th robot_state")->check(CLI::NonNegativeNumber);
  app.add_option("--duplicate-every", f.duplicate_every, "fault: send every N-th robot_state twice")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--nan-every", f.nan_every, "fault: every N-th robot_state carries a NaN joint position")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--wrong-hash", f.wrong_hash, "fault: publish a joint-name hash that does not match the URDF");
  app.add_option("--freeze-after", f.freeze_after, "fault: sensor values stop changing after tick N");
  app.add_option("--delay-ms", f.delay_ms, "fault: every robot_state leaves this many ms late")
      ->check(CLI::Range(0.0, 10000.0));
}

RobotService::RobotService(ServiceNode& node, plant::RobotInterface& robot, uint64_t joint_name_hash,
                           RobotServiceOptions options, plant::SimulationInterface* sim, SensorFaults faults)
    : node_(node),
      robot_(robot),
      sim_(sim),
      hash_(joint_name_hash),
      opt_(options),
      faults_(faults),
      state_topic_(MakeTopic<toehold_msg_RobotState>(node.participant(), node.mode())),
      truth_topic_(MakeTopic<toehold_msg_GroundTruth>(node.participant(), node.mode())),
      command_topic_(MakeTopic<toehold_msg_JointCommand>(node.participant(), node.mode())),
      perturbation_topic_(MakeTopic<toehold_msg_Perturbation>(node.participant(), node.mode())),
      operator_topic_(MakeTopic<toehold_msg_OperatorCommand>(node.participant(), node.mode())),
      state_writer_(node.participant(), state_topic_),
      truth_writer_(node.participant(), truth_topic_),
      command_reader_(node.participant(), command_topic_),
      perturbation_reader_(node.participant(), perturbation_topic_),
      operator_reader_(node.participant(), operator_topic_,
                       dds::Qos::RoleReader(operator_topic_.profile(), kRobotSeamRole)),
      gate_(options.max_command_age, options.rearm_commands),
      latch_(options.resume_after_watchdog) {
  if (robot.num_joints() != kNumJoints) {
    throw std::invalid_argument("robot: expected " + std::to_string(kNumJoints) + " joints (the wire contract), got " +
                                std::to_string(robot.num_joints()));
  }
  node_.Attach(command_reader_.reader(), kCommandToken);
  node_.Attach(perturbation_reader_, kPerturbationToken);
  node_.Attach(operator_reader_, kOperatorToken);
}

void RobotService::PublishState() {
  robot_.ReadSensors(reading_);
  ToMessage(reading_, faults_.wrong_hash ? hash_ ^ 0x5a5a5a5aull : hash_, state_msg_);
  state_msg_.header.tick = tick_;
  state_msg_.header.seq = ++samples_;
  if (faults_.freeze_after >= 0) {
    if (tick_ <= static_cast<uint64_t>(faults_.freeze_after)) {
      frozen_ = state_msg_;
    } else {
      const auto header = state_msg_.header;
      state_msg_ = frozen_;  // the sensor values stop; tick, stamp and seq still advance
      state_msg_.header = header;
    }
  }
  if (faults_.nan_every > 0 && samples_ % static_cast<uint64_t>(faults_.nan_every) == 0) {
    state_msg_.q[0] = std::numeric_limits<double>::quiet_NaN();
  }
  const bool drop = faults_.drop_every > 0 && samples_ % static_cast<uint64_t>(faults_.drop_every) == 0;
  const bool twice = faults_.duplicate_every > 0 && samples_ % static_cast<uint64_t>(faults_.duplicate_every) == 0;
  if (!drop && !(faults_.delay_ms > 0)) {
    // Straight out: the queue below (a deque node per ~900 B sample) is for the delay fault only.
    state_writer_.Write(state_msg_);
    if (twice) state_writer_.Write(state_msg_);
  } else if (!drop) {
    const auto due =
        std::chrono::steady_clock::now() + std::chrono::microseconds(static_cast<int64_t>(faults_.delay_ms * 1000));
    delayed_.emplace_back(due, state_msg_);
    if (twice) delayed_.emplace_back(due, state_msg_);
  }
  Flush(false);
  last_publish_ = std::chrono::steady_clock::now();
  published_[tick_ % kPublishRing] = last_publish_;
  // Ground truth after the state: only the recorder reads it, and a write
  // (serialise, one send per reader) costs ~25 us the chain need not wait.
  if (sim_) {
    ToMessage(sim_->ground_truth(), truth_msg_);
    truth_msg_.header.tick = tick_;
    truth_msg_.header.seq = samples_;
    truth_writer_.Write(truth_msg_);
  }
  node_.NoteTick(tick_);
}

void RobotService::Flush(bool force) {
  const auto now = std::chrono::steady_clock::now();
  while (!delayed_.empty() && (force || delayed_.front().first <= now)) {
    state_writer_.Write(delayed_.front().second);
    delayed_.pop_front();
  }
}

void RobotService::Advance() {
  if (stepped_++ == 0) first_step_ = std::chrono::steady_clock::now();
  // From the first command on, a step on an older command than its tick's is a missed deadline.
  if (node_.mode() == TimeMode::kRealtime && have_applied_ && applied_tick_ != tick_) ++missed_;
  robot_.Step();
  ++tick_;
  PublishState();
  last_step_ = last_publish_;
  if (opt_.duration_s > 0 && static_cast<double>(robot_.Now()) * 1e-9 >= opt_.duration_s - 1e-12) {
    Flush(true);
    finished_ = true;  // commands already queued must not step past the end
    node_.Stop();
  }
}

// Pipelined lockstep, the command of tick `c` (or damping instead of it)
// arriving while the robot is still at tick c (tick 0: the plant waited for
// the chain): 0 -> 1 runs first, in the damping the robot is held in, and
// tick c's command drives 1 -> 2.
void RobotService::StepIntoPipeline(uint64_t c) {
  if (opt_.pipeline && tick_ == c) Advance();
}

void RobotService::EnterSafe(const std::string& why) {
  plant::JointCommandIn damping;
  damping.mode = plant::CommandMode::kDamping;
  damping.damping = opt_.safe_damping;
  robot_.WriteCommand(damping);
  if (!safe_) {
    spdlog::warn("entering safe mode (joint damping {} N m s/rad): {}", opt_.safe_damping, why);
    safe_ = true;
  }
  gate_.Disarm();
  node_.SetState(toehold_msg_SERVICE_SAFE, why);
}

void RobotService::OnCommands() {
  toehold_msg_JointCommand cmd;
  const bool lockstep = node_.mode() == TimeMode::kLockstep;
  while (!finished_ && command_reader_.Take(cmd)) {
    // Lockstep wants exactly the pending tick; realtime a command newer than
    // the last admitted one, at most max_command_age behind the robot and not
    // ahead of it (RealtimeCommandGate).
    const uint64_t min_tick = lockstep ? pending_command_tick() : gate_.MinTick(tick_);
    std::string why = CheckJointCommand(cmd, hash_, min_tick, lockstep);
    if (!lockstep && why.empty() && cmd.header.tick > tick_) {
      why = "tick: expected <= " + std::to_string(tick_) + ", got " + std::to_string(cmd.header.tick) +
            " (from the future)";
    } else if (!lockstep && cmd.header.tick < min_tick && why.rfind("tick:", 0) == 0) {
      why = gate_.Reason(cmd.header.tick, tick_);
    }
    if (!why.empty()) {
      node_.CountRejected();
      refused_.Report(why);
      if (lockstep && cmd.header.tick == pending_command_tick()) {
        EnterSafe("refused joint_command for tick " + std::to_string(cmd.header.tick) + ": " + why);
        StepIntoPipeline(cmd.header.tick);
        if (!finished_) Advance();  // the step the damping drives
      }
      if (!lockstep) gate_.Refuse();
      continue;
    }
    have_command_ = true;
    last_valid_command_ = std::chrono::steady_clock::now();
    if (latch_.latched()) {
      // A valid command, but the stack went silent before: damping until the
      // operator resumes (lockstep: the tick still advances, in damping).
      EnterSafe(latch_.detail());
      if (lockstep) {
        StepIntoPipeline(cmd.header.tick);
        if (!finished_) Advance();
      }
      continue;
    }
    if (!lockstep && !gate_.Admit(cmd.header.tick)) {
      // Re-arming after safe mode: the robot stays in damping until the
      // commands have been admissible rearm_commands times in a row.
      if (gate_.streak() == 1) {
        spdlog::info("re-arming at tick {}: torque after {} valid joint_command in a row", cmd.header.tick,
                     gate_.rearm());
      }
      node_.SetState(toehold_msg_SERVICE_SAFE, "re-arming: " + std::to_string(gate_.streak()) + " of " +
                                                   std::to_string(gate_.rearm()) + " valid joint_command in a row");
      continue;
    }
    if (lockstep) {
      StepIntoPipeline(cmd.header.tick);
      if (finished_) break;
    }
    FromMessage(cmd, command_in_);
    robot_.WriteCommand(command_in_);
    have_applied_ = true;
    applied_tick_ = cmd.header.tick;
    if (tick_ - cmd.header.tick < kPublishRing) {
      latency_.Add(
          std::chrono::duration<double, std::micro>(last_valid_command_ - published_[cmd.header.tick % kPublishRing])
              .count());
    }
    if (safe_) {
      spdlog::info("valid joint_command again at tick {}: leaving safe mode", cmd.header.tick);
      safe_ = false;
    }
    node_.SetState(toehold_msg_SERVICE_RUNNING, "");
    if (lockstep) Advance();  // pipelined, tick 0 -> 1 ran above
  }
  node_.CountRejected(command_reader_.refused() - foreign_counted_);
  foreign_counted_ = command_reader_.refused();
}

void RobotService::OnPerturbations() {
  toehold_msg_Perturbation p;
  while (perturbation_reader_.Take(p)) {
    if (!sim_) {
      bad_perturbation_.Report("this robot is not a simulation");
      node_.CountRejected();
      continue;
    }
    plant::PerturbationConfig cfg;
    cfg.body = std::string(p.body, strnlen(p.body, sizeof p.body));
    cfg.start = static_cast<double>(p.start_ns) * 1e-9;
    cfg.duration = static_cast<double>(p.duration_ns) * 1e-9;
    cfg.wrench << p.wrench.torque.x, p.wrench.torque.y, p.wrench.torque.z, p.wrench.force.x, p.wrench.force.y,
        p.wrench.force.z;
    if (const std::string why = CheckPush(cfg, static_cast<double>(robot_.Now()) * 1e-9); !why.empty()) {
      node_.CountRejected();
      bad_perturbation_.Report("perturbation on '" + cfg.body + "': " + why);
      continue;
    }
    try {
      sim_->AddPerturbation(cfg);
      spdlog::info("perturbation on {} at t = {:.3f} s for {:.3f} s: force ({:.1f}, {:.1f}, {:.1f}) N", cfg.body,
                   cfg.start, cfg.duration, cfg.wrench(3), cfg.wrench(4), cfg.wrench(5));
    } catch (const std::invalid_argument& e) {
      node_.CountRejected();
      bad_perturbation_.Report(e.what());
    }
  }
}

// The operator's resume releases a latched safe mode; torque comes back
// with the next valid command (lockstep) or after the re-arming streak
// (realtime). Every other operator action is the planner's.
void RobotService::OnOperator() {
  toehold_msg_OperatorCommand op;
  while (operator_reader_.Take(op)) {
    if (op.action != toehold_msg_OPERATOR_RESUME) continue;
    if (latch_.Resume()) {
      spdlog::info("operator resume at tick {}: the latched safe mode ({}) is released", tick_, latch_.why());
      node_.SetState(toehold_msg_SERVICE_SAFE, "resumed by the operator: waiting for valid joint_command");
    } else {
      spdlog::info("operator resume at tick {}: nothing latched{}", tick_,
                   latch_.required() ? "" : " (--auto-rearm: valid commands re-arm the robot by themselves)");
    }
  }
}

void RobotService::Latch(const std::string& why) {
  latch_.Trip(why);
  if (!latch_.latched()) return;
  spdlog::warn("safe mode latched ({}): joint damping until an operator resume (toehold-operator --resume)", why);
  node_.SetState(toehold_msg_SERVICE_SAFE, latch_.detail());
}

// One watchdog, its timeout by mode: on the wall clock safe_timeout_s; in
// lockstep lockstep_timeout_s, 0 there meaning none (a simulation's time
// stands still while it waits).
std::optional<std::chrono::steady_clock::time_point> RobotService::WatchdogDue(bool lockstep) const {
  const double timeout_s = lockstep ? opt_.lockstep_timeout_s : opt_.safe_timeout_s;
  if (safe_ || (lockstep && !(timeout_s > 0))) return std::nullopt;
  return last_valid_command_ +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(timeout_s));
}

void RobotService::CheckWatchdog(bool lockstep) {
  const auto due = WatchdogDue(lockstep);
  if (!due || std::chrono::steady_clock::now() <= *due) return;
  const std::string why =
      lockstep ? "lockstep: no valid joint_command for tick " + std::to_string(pending_command_tick()) + " within " +
                     std::to_string(static_cast<int>(opt_.lockstep_timeout_s * 1e3)) +
                     " ms (the hardware does not wait: it would keep the last torque)"
      : have_command_ ? "no valid joint_command for " + std::to_string(opt_.safe_timeout_s * 1e3) + " ms"
                      : "no joint_command yet";
  EnterSafe(why);
  // The stack went silent after it had been driving the robot: with
  // resume_after_watchdog only an operator brings torque back.
  if (have_command_) Latch(why);
}

void RobotService::Run() {
  const bool lockstep = node_.mode() == TimeMode::kLockstep;
  if (opt_.wait_state_readers > 0 || opt_.wait_truth_readers > 0) {
    const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(opt_.wait_timeout_s * 1e3));
    const bool ok = state_writer_.WaitForSubscribers(opt_.wait_state_readers, timeout) &&
                    (!sim_ || truth_writer_.WaitForSubscribers(opt_.wait_truth_readers, timeout));
    if (!ok) {
      spdlog::warn(
          "expected {} robot_state and {} ground_truth readers within {:.0f} s, got {} and {}; starting anyway",
          opt_.wait_state_readers, opt_.wait_truth_readers, opt_.wait_timeout_s, state_writer_.MatchedSubscriptions(),
          truth_writer_.MatchedSubscriptions());
    }
  }
  // Until a controller speaks, the robot is held in damping.
  EnterSafe("waiting for the first joint_command");
  safe_ = true;
  if (opt_.start_latched) {
    // Started again after a death: what the robot did meanwhile is unknown.
    Latch(opt_.restart > 0 ? "started again after it died (deploy/launch restart " + std::to_string(opt_.restart) + ")"
                           : std::string("started with --start-latched"));
    if (!latch_.latched()) {
      spdlog::info("no start latch with --auto-rearm (a simulation's default): valid commands re-arm the robot");
    }
  }
  last_valid_command_ = std::chrono::steady_clock::now();
  PublishState();
  if (!lockstep && opt_.pipeline) spdlog::warn("--pipeline is a lockstep mode: ignored with --realtime");
  if (lockstep && opt_.pipeline) {
    spdlog::info("pipelined lockstep: tick k+1 steps with the joint_command of tick k-1 (one tick of actuation delay)");
  }
  next_tick_ = std::chrono::steady_clock::now() + kPeriod;
  const auto republish =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(opt_.republish_s));
  node_.Run(
      [&](dds_attach_t token) {
        if (token == kCommandToken) OnCommands();
        if (token == kPerturbationToken) OnPerturbations();
        if (token == kOperatorToken) OnOperator();
      },
      [&] {
        Flush(false);
        const auto now = std::chrono::steady_clock::now();
        if (lockstep) {
          CheckWatchdog(true);
          if (now - last_publish_ >= republish && delayed_.empty()) {
            state_writer_.Write(state_msg_);  // the same sample again, for late joiners
            if (sim_) truth_writer_.Write(truth_msg_);
            last_publish_ = now;
          }
          return;
        }
        if (now >= next_tick_ && !finished_) {
          CheckWatchdog(false);
          Advance();
          next_tick_ += kPeriod;
          if (now - next_tick_ > 5 * kPeriod) {  // fell behind: count it and resynchronise
            node_.CountOverrun();
            next_tick_ = now + kPeriod;
          }
        }
      },
      [&]() -> std::chrono::nanoseconds {
        const auto now = std::chrono::steady_clock::now();
        std::chrono::nanoseconds wait = lockstep ? republish - (now - last_publish_) : next_tick_ - now;
        if (const auto due = WatchdogDue(true); lockstep && due)
          wait = std::min<std::chrono::nanoseconds>(wait, *due - now);
        if (!delayed_.empty()) wait = std::min<std::chrono::nanoseconds>(wait, delayed_.front().first - now);
        return std::max(std::chrono::nanoseconds(0), wait);
      });
  Flush(true);
  // Leaving: the robot is held in joint damping, not in the last torque
  // (a bridge's hardware keeps applying what it was told last).
  EnterSafe(finished_ ? "the run is over" : "shutting down");
  spdlog::info("robot left in joint damping ({} N m s/rad): {}", opt_.safe_damping,
               finished_ ? "the run is over" : "shutting down");
  if (finished_) {
    // The scenario's end: let every reliable reader (the recorder above all)
    // acknowledge the last samples before the writers go away with us.
    constexpr auto kAckTimeout = std::chrono::seconds(2);
    bool acked = state_writer_.WaitForAcks(kAckTimeout);
    if (sim_) acked = truth_writer_.WaitForAcks(kAckTimeout) && acked;
    if (!acked)
      spdlog::warn(
          "the last robot_state/ground_truth samples were not acknowledged within 2 s (a reader is gone or slow)");
  }
  spdlog::info("stopped at tick {} (t = {:.3f} s); refused {} joint_command samples", tick_,
               static_cast<double>(robot_.Now()) * 1e-9, refused_commands());
  if (!lockstep) {
    spdlog::info(
        "realtime: {} of {} ticks stepped without their own joint_command (missed deadlines, {:.3f} %, from the first "
        "command on)",
        missed_, stepped_, stepped_ ? 100.0 * static_cast<double>(missed_) / static_cast<double>(stepped_) : 0.0);
  }
  spdlog::info(
      "command latency (state publish -> its joint_command received): p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us "
      "over {} commands",
      latency_.PercentileUs(0.5), latency_.PercentileUs(0.99), latency_.max_us(), latency_.count());
  // From the first step to the last: the stack's pace, without start-up and shutdown.
  const double wall_s = stepped_ > 1 ? std::chrono::duration<double>(last_step_ - first_step_).count() : 0.0;
  const double sim_s = static_cast<double>(stepped_ > 1 ? stepped_ - 1 : 0) * kTickPeriodSeconds;
  spdlog::info(R"(timing: {{"mode": "{}", "ticks_stepped": {}, "missed_deadlines": {}, "commands": {}, )"
               R"("latency_us_p50": {:.1f}, "latency_us_p99": {:.1f}, "latency_us_max": {:.1f}, )"
               R"("wall_s": {:.4f}, "realtime_factor": {:.4f}}})",
               lockstep ? (opt_.pipeline ? "pipeline" : "lockstep") : "realtime", stepped_, missed_, latency_.count(),
               latency_.PercentileUs(0.5), latency_.PercentileUs(0.99), latency_.max_us(), wall_s,
               wall_s > 0 ? sim_s / wall_s : 0.0);
}

}  // namespace toehold::services
