// toehold-plant as a process over DDS, with toehold-test-controller playing
// the controller: standing under gravity compensation, byte-identical
// lockstep reruns, refusal of malformed commands, the realtime watchdog,
// and the mock bridge's fault injection.
#include <dds/ddsi/ddsi_serdata.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "child_process.hpp"
#include "toehold/model/model.hpp"
#include "toehold/services/topics.hpp"

using namespace toehold;
using testkit::BinaryPath;
using testkit::ChildProcess;

namespace {

std::string TempPath(const std::string& stem) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/toehold-" + std::to_string(getpid()) + "-" + stem;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool ExitedCleanly(const std::optional<int>& st) { return st && WIFEXITED(*st) && WEXITSTATUS(*st) == 0; }

// Watches service_status and remembers the last sample per service.
class StatusWatcher {
 public:
  StatusWatcher()
      : participant_(dds::ResolveDomainConfig(std::nullopt)),
        topic_(services::MakeTopic<toehold_msg_ServiceStatus>(participant_, services::TimeMode::kLockstep)),
        reader_(participant_, topic_) {}
  void Poll() {
    toehold_msg_ServiceStatus s;
    while (reader_.Take(s)) {
      last_[s.service] = s;
      if (s.state == toehold_msg_SERVICE_SAFE) safe_details_[s.service].push_back(s.detail);
    }
  }
  std::optional<toehold_msg_ServiceStatus> Last(const std::string& service) {
    Poll();
    auto it = last_.find(service);
    if (it == last_.end()) return std::nullopt;
    return it->second;
  }
  const std::vector<std::string>& SafeDetails(const std::string& service) { return safe_details_[service]; }

 private:
  dds::Participant participant_;
  dds::Topic topic_;
  dds::Reader<toehold_msg_ServiceStatus> reader_;
  std::map<std::string, toehold_msg_ServiceStatus> last_;
  std::map<std::string, std::vector<std::string>> safe_details_;
};

// Plant for `duration` s and a test controller; returns the controller's summary.
nlohmann::json RunLockstep(double duration, std::vector<std::string> controller_args, const std::string& tag,
                           StatusWatcher* watcher = nullptr, std::string* plant_log = nullptr) {
  const std::string summary = TempPath(tag + "-summary.json");
  std::vector<std::string> cargs = {BinaryPath("toehold-test-controller"), "--summary", summary};
  cargs.insert(cargs.end(), controller_args.begin(), controller_args.end());
  ChildProcess controller(cargs, {}, TempPath(tag + "-controller.log"));
  ChildProcess plant({BinaryPath("toehold-plant"), "--scenario", "quiet_stand", "--duration", std::to_string(duration)},
                     {}, TempPath(tag + "-plant.log"));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  std::optional<int> st;
  while (!(st = plant.Wait(std::chrono::milliseconds(50))) && std::chrono::steady_clock::now() < deadline) {
    if (watcher) watcher->Poll();
  }
  EXPECT_TRUE(ExitedCleanly(st)) << plant.ReadLog();
  if (watcher) watcher->Poll();
  controller.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(controller.Wait(std::chrono::seconds(10)))) << controller.ReadLog();
  if (plant_log) *plant_log = plant.ReadLog();
  const std::string text = ReadAll(summary);
  std::remove(summary.c_str());
  if (text.empty()) {
    ADD_FAILURE() << "no summary; controller log:\n" << controller.ReadLog();
    return {};
  }
  return nlohmann::json::parse(text);
}

TEST(PlantService, StandsTwoSecondsUnderGravityCompensationOverDds) {
  const nlohmann::json s = RunLockstep(2.0, {"--gravity-comp"}, "stand");
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s["last_tick"].get<uint64_t>(), 2000u);
  EXPECT_EQ(s["max_non_foot_contacts"].get<int>(), 0);
  EXPECT_LT(s["max_pelvis_drift_m"].get<double>(), 2e-3);
  std::printf("stood 2 s over DDS: pelvis drift %.3f mm\n", s["max_pelvis_drift_m"].get<double>() * 1e3);
}

TEST(PlantService, LockstepRerunsGiveByteIdenticalRobotStateStreams) {
  const std::string a = TempPath("det-a.cdr"), b = TempPath("det-b.cdr");
  RunLockstep(0.5, {"--gravity-comp", "--dump", a}, "det-a");
  RunLockstep(0.5, {"--gravity-comp", "--dump", b}, "det-b");
  const std::string sa = ReadAll(a), sb = ReadAll(b);
  if (sa == sb) {
    std::remove(a.c_str());
    std::remove(b.c_str());
  }
  EXPECT_GT(sa.size(), 500u * sizeof(toehold_msg_RobotState) / 2);
  EXPECT_EQ(sa.size(), sb.size());
  EXPECT_TRUE(sa == sb) << "robot_state streams differ (kept " << a << " and " << b << ")";
}

TEST(PlantService, RefusesEveryMalformedCommandAndKeepsRunning) {
  StatusWatcher watcher;
  std::string log;
  const std::vector<std::string> faults = {"nan@50",    "inf@60",       "wrong-hash@70",        "stale@80",
                                           "future@90", "bad-mode@100", "negative-damping@110", "duplicate@120",
                                           "drop@130",  "delay@140"};
  std::vector<std::string> args = {"--gravity-comp", "--delay-ms", "30"};
  for (const auto& f : faults) args.insert(args.end(), {"--fault", f});
  const nlohmann::json s = RunLockstep(0.4, args, "faults", &watcher, &log);
  ASSERT_FALSE(s.empty());
  // The plant ran to its end despite all of it, and the robot stayed up.
  EXPECT_EQ(s["last_tick"].get<uint64_t>(), 400u);
  EXPECT_EQ(s["max_non_foot_contacts"].get<int>(), 0);
  // nan, inf, wrong-hash, stale, future, negative-damping, and the second
  // copy of the duplicate: 7 refusals at least. (bad-mode never reaches the
  // plant: Cyclone's deserializer drops a sample with an out-of-range enum,
  // so that tick is carried by the re-sent good command, like the dropped one.)
  const auto status = watcher.Last("plant");
  ASSERT_TRUE(status.has_value());
  EXPECT_GE(status->rejected_inputs, 7u) << log;
  // The reason is in the log whichever line carries it: the rate-limited
  // "joint_command refused" warning, or the safe-mode entry when that
  // warning already spoke within its period (a start-up re-send of tick 0
  // refused as stale 33 ms before the NaN does exactly that).
  EXPECT_NE(log.find("tau[3]: expected a finite torque, got nan"), std::string::npos) << log;
  EXPECT_NE(log.find("joint_command refused: "), std::string::npos) << log;
  EXPECT_NE(log.find("entering safe mode"), std::string::npos);
  EXPECT_NE(log.find("leaving safe mode"), std::string::npos);
}

TEST(PlantService, RealtimeWatchdogGoesSafeWhenCommandsStop) {
  StatusWatcher watcher;
  ChildProcess controller({BinaryPath("toehold-test-controller"), "--realtime", "--stop-after", "300"}, {},
                          TempPath("rt-controller.log"));
  ChildProcess plant({BinaryPath("toehold-plant"), "--realtime", "--scenario", "quiet_stand", "--duration", "30"}, {},
                     TempPath("rt-plant.log"));
  // Wait until the plant runs on commands, then until it reports safe after they stop.
  bool was_running = false, went_safe = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline && !went_safe) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto st = watcher.Last("plant");
    if (!st) continue;
    if (st->state == toehold_msg_SERVICE_RUNNING) was_running = true;
    if (was_running && st->state == toehold_msg_SERVICE_SAFE) went_safe = true;
    ASSERT_TRUE(plant.Running()) << plant.ReadLog();
  }
  EXPECT_TRUE(was_running) << plant.ReadLog();
  ASSERT_TRUE(went_safe) << plant.ReadLog();
  bool named = false;
  for (const auto& d : watcher.SafeDetails("plant"))
    named |= d.find("no valid joint_command for 20") != std::string::npos;
  EXPECT_TRUE(named);
  plant.Signal(SIGINT);
  controller.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(plant.Wait(std::chrono::seconds(5)))) << plant.ReadLog();
  EXPECT_TRUE(ExitedCleanly(controller.Wait(std::chrono::seconds(5))));
}

// Realtime admission at the robot seam: a command that arrives 50 ms late
// (older than the last one and more than --max-command-age 20 ticks behind
// the robot) is refused with the reason, and torque resumes after safe mode
// only after ten valid commands in a row (the plant starts in safe mode,
// before any command).
TEST(PlantService, RealtimeRefusesOldCommandsAndRearmsAfterAStreak) {
  // The late command is the controller's last word (it stops after tick
  // 1510): on the wall clock a newer command would replace it in the plant's
  // keep-last-1 reader before it is read.
  ChildProcess controller({BinaryPath("toehold-test-controller"), "--realtime", "--gravity-comp", "--fault",
                           "delay@1500", "--delay-ms", "50", "--stop-after", "1510"},
                          {}, TempPath("rt-age-controller.log"));
  ChildProcess plant({BinaryPath("toehold-plant"), "--realtime", "--scenario", "quiet_stand", "--duration", "3",
                      "--max-command-age", "20", "--rearm-commands", "10"},
                     {}, TempPath("rt-age-plant.log"));
  std::optional<int> st;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!(st = plant.Wait(std::chrono::milliseconds(20))) && std::chrono::steady_clock::now() < deadline) {
  }
  const std::string log = plant.ReadLog();
  EXPECT_TRUE(ExitedCleanly(st)) << log;
  EXPECT_NE(log.find("newer than the last command and at most 20 ticks behind the robot's"), std::string::npos) << log;
  const auto rearm = log.find("torque after 10 valid joint_command in a row"), leave = log.find("leaving safe mode");
  EXPECT_NE(rearm, std::string::npos) << "the first commands re-arm the robot before torque: " << log;
  EXPECT_NE(leave, std::string::npos) << log;
  EXPECT_LT(rearm, leave) << log;
  EXPECT_NE(log.find("robot left in joint damping (8 N m s/rad): the run is over"), std::string::npos)
      << "the robot is left in damping: " << log;
  controller.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(controller.Wait(std::chrono::seconds(5))));
}

// Lockstep on a robot (the mock bridge): its hardware does not wait for the
// stack, so with the controller silent for 100 ms the bridge goes to joint
// damping instead of holding the last torque; it keeps waiting for the tick.
TEST(BridgeMock, LockstepWatchdogGoesSafeWhenCommandsStop) {
  ChildProcess controller({BinaryPath("toehold-test-controller"), "--constant-torque", "0.5", "--stop-after", "300"},
                          {}, TempPath("ls-watchdog-controller.log"));
  ChildProcess bridge({BinaryPath("toehold-bridge-mock"), "--duration", "3"}, {}, TempPath("ls-watchdog-bridge.log"));
  std::string log;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (log.find("lockstep: no valid joint_command for tick 301 within 100 ms") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    log = bridge.ReadLog();
  }
  EXPECT_NE(log.find("entering safe mode (joint damping 8 N m s/rad): lockstep: no valid joint_command for tick 301 "
                     "within 100 ms"),
            std::string::npos)
      << log;
  bridge.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(bridge.Wait(std::chrono::seconds(5))));
  log = bridge.ReadLog();
  EXPECT_NE(log.find("robot left in joint damping (8 N m s/rad): shutting down"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped at tick 301"), std::string::npos) << "lockstep: no tick without its command: " << log;
  controller.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(controller.Wait(std::chrono::seconds(5))));
}

// A push sent on sim/perturbation while the robot stands reaches the plant:
// 200 N forward on the pelvis for 0.1 s moves it by centimetres, against
// sub-millimetre drift without it.
TEST(PlantService, PerturbationTopicPushesTheRobot) {
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  auto topic = services::MakeTopic<toehold_msg_Perturbation>(participant, services::TimeMode::kLockstep);
  dds::Writer<toehold_msg_Perturbation> writer(participant, topic);
  toehold_msg_Perturbation p;
  std::memset(&p, 0, sizeof p);
  std::snprintf(p.body, sizeof p.body, "pelvis");
  p.wrench.force.x = 200;
  p.start_ns = 200'000'000;
  p.duration_ns = 100'000'000;
  writer.Write(p);  // transient-local: the plant gets it when it joins
  std::string log;
  const nlohmann::json s = RunLockstep(0.6, {"--gravity-comp"}, "push", nullptr, &log);
  ASSERT_FALSE(s.empty());
  EXPECT_NE(log.find("perturbation on pelvis at t = 0.200 s for 0.100 s"), std::string::npos) << log;
  EXPECT_GT(s["max_pelvis_drift_m"].get<double>(), 5e-3);
}

// The mock bridge really emits each fault it offers, so consumers can be tested against it.
TEST(BridgeMock, EmitsEveryFaultItOffers) {
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  auto topic = services::MakeTopic<toehold_msg_RobotState>(participant, services::TimeMode::kLockstep);
  dds::Reader<toehold_msg_RobotState> reader(participant, topic);
  ChildProcess controller({BinaryPath("toehold-test-controller"), "--constant-torque", "0.5"}, {},
                          TempPath("mock-controller.log"));
  // --auto-rearm: a dropped state holds its tick for the lockstep watchdog's
  // 100 ms, and the joints are to move on after it (this test is about what
  // the bridge emits, not the latch: AWatchdogsSafeModeHoldsUntilTheOperatorResumes).
  ChildProcess bridge({BinaryPath("toehold-bridge-mock"), "--duration", "0.3", "--drop-every", "7", "--duplicate-every",
                       "5", "--nan-every", "11", "--wrong-hash", "--freeze-after", "200", "--auto-rearm"},
                      {}, TempPath("mock-bridge.log"));
  const model::Model model = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  std::map<uint64_t, int> copies;
  int nan = 0, wrong_hash = 0, frozen = 0, moving = 0, total = 0;
  double q5_at_200 = std::nan(""), q5_prev = 0;
  toehold_msg_RobotState s;
  auto drain = [&] {
    while (reader.Take(s)) {
      ++total;
      ++copies[s.header.tick];
      nan += std::isnan(s.q[0]);
      wrong_hash += s.joint_name_hash != model.joint_name_hash();
      if (s.header.tick == 200) q5_at_200 = s.q[5];
      if (s.header.tick > 200 && s.q[5] == q5_at_200) ++frozen;
      if (s.header.tick > 1 && s.header.tick < 200 && s.q[5] != q5_prev) ++moving;
      q5_prev = s.q[5];
    }
  };
  std::optional<int> st;
  while (!(st = bridge.Wait(std::chrono::milliseconds(10)))) drain();
  drain();
  EXPECT_TRUE(ExitedCleanly(st)) << bridge.ReadLog();
  controller.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(controller.Wait(std::chrono::seconds(5))));
  EXPECT_GT(moving, 100) << "the joints should move before the freeze";
  int duplicated = 0;
  for (auto& [tick, n] : copies) duplicated += n > 1;
  EXPECT_GT(total, 250);
  EXPECT_GT(nan, 0);
  EXPECT_EQ(wrong_hash, total);
  EXPECT_GT(duplicated, 0);
  EXPECT_LT(copies.size(), 301u) << "no tick was dropped";
  EXPECT_GT(frozen, 50);
}

// A child's log once it holds `text` at or after `from`, polling `watcher`
// meanwhile when given; the log as it is when `seconds` run out.
std::string WaitForLog(ChildProcess& child, const std::string& text, int seconds, StatusWatcher* watcher = nullptr,
                       size_t from = 0) {
  std::string log;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while ((log = child.ReadLog()).find(text, from) == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    if (watcher) watcher->Poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return log;
}

// The last service_status of `service` once its tick reaches `tick`; the
// last one there is (or none) when `seconds` run out.
std::optional<toehold_msg_ServiceStatus> WaitForTick(StatusWatcher& watcher, const std::string& service, uint64_t tick,
                                                     int seconds) {
  std::optional<toehold_msg_ServiceStatus> st;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < deadline && !((st = watcher.Last(service)) && st->last_tick >= tick)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return st;
}

}  // namespace

// The same watchdog latches on a robot (the mock bridge's default,
// --resume-after-watchdog): a controller that comes back finds the robot
// still in joint damping, its ticks answered but not applied, until an
// operator resumes (toehold-operator --resume); then the next valid command
// drives it again.
TEST(BridgeMock, AWatchdogsSafeModeHoldsUntilTheOperatorResumes) {
  StatusWatcher watcher;
  auto first =
      std::make_unique<ChildProcess>(std::vector<std::string>{BinaryPath("toehold-test-controller"),
                                                              "--constant-torque", "0.5", "--stop-after", "300"},
                                     std::map<std::string, std::string>{}, TempPath("latch-controller-1.log"));
  ChildProcess bridge({BinaryPath("toehold-bridge-mock"), "--duration", "60"}, {}, TempPath("latch-bridge.log"));
  std::string log = WaitForLog(bridge, "safe mode latched", 30, &watcher);
  ASSERT_NE(log.find("safe mode latched (lockstep: no valid joint_command for tick 301"), std::string::npos) << log;
  // The silent controller goes (the bridge takes one controller's stream at a time), another comes.
  first->Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(first->Wait(std::chrono::seconds(10))));
  first.reset();
  ChildProcess second({BinaryPath("toehold-test-controller"), "--constant-torque", "0.5"}, {},
                      TempPath("latch-controller-2.log"));
  // Its commands are valid and answer every tick, yet the robot stays in damping.
  const std::optional<toehold_msg_ServiceStatus> st = WaitForTick(watcher, "bridge-mock", 800, 30);
  ASSERT_TRUE(st && st->last_tick >= 800) << "the ticks go on in damping: " << bridge.ReadLog();
  EXPECT_EQ(st->state, toehold_msg_SERVICE_SAFE) << st->detail;
  EXPECT_NE(std::string(st->detail).find("latched after 'lockstep: no valid joint_command for tick 301"),
            std::string::npos)
      << st->detail;
  const std::string held = bridge.ReadLog();
  EXPECT_EQ(held.find("leaving safe mode", held.find("safe mode latched")), std::string::npos)
      << "no torque before the resume: " << held;
  ChildProcess resume({BinaryPath("toehold-operator"), "--resume", "--wait-readers", "1"}, {},
                      TempPath("latch-operator.log"));
  EXPECT_TRUE(ExitedCleanly(resume.Wait(std::chrono::seconds(30)))) << resume.ReadLog();
  log = WaitForLog(bridge, "operator resume at tick", 30, &watcher);
  const auto released = log.find("operator resume at tick");
  ASSERT_NE(released, std::string::npos) << log;
  log = WaitForLog(bridge, "leaving safe mode", 30, nullptr, released);
  const auto leave = log.find("leaving safe mode", released);
  EXPECT_NE(log.find("the latched safe mode (lockstep: no valid joint_command for tick 301"), std::string::npos) << log;
  EXPECT_NE(leave, std::string::npos) << "torque again after the resume: " << log;
  bridge.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(bridge.Wait(std::chrono::seconds(5)))) << bridge.ReadLog();
  second.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(second.Wait(std::chrono::seconds(5))));
}

// A bridge started again after it died (deploy/launch sets TOEHOLD_RESTART)
// does not know what the robot did meanwhile: it starts with the watchdog's
// latch tripped, answers valid commands in joint damping, and drives the
// robot only after an operator resume.
TEST(BridgeMock, ARestartedBridgeHoldsDampingUntilTheOperatorResumes) {
  StatusWatcher watcher;
  ChildProcess bridge({BinaryPath("toehold-bridge-mock"), "--duration", "60"}, {{"TOEHOLD_RESTART", "1"}},
                      TempPath("restarted-bridge.log"));
  ChildProcess controller({BinaryPath("toehold-test-controller"), "--constant-torque", "0.5"}, {},
                          TempPath("restarted-bridge-controller.log"));
  const std::optional<toehold_msg_ServiceStatus> st = WaitForTick(watcher, "bridge-mock", 500, 30);
  ASSERT_TRUE(st && st->last_tick >= 500) << "the ticks go on in damping: " << bridge.ReadLog();
  EXPECT_EQ(st->state, toehold_msg_SERVICE_SAFE) << st->detail;
  EXPECT_NE(std::string(st->detail).find("latched after 'started again after it died (deploy/launch restart 1)'"),
            std::string::npos)
      << st->detail;
  std::string log = bridge.ReadLog();
  EXPECT_NE(log.find("safe mode latched (started again after it died (deploy/launch restart 1))"), std::string::npos)
      << log;
  EXPECT_EQ(log.find("leaving safe mode"), std::string::npos) << "no torque before the resume: " << log;
  ChildProcess resume({BinaryPath("toehold-operator"), "--resume", "--wait-readers", "1"}, {},
                      TempPath("restarted-bridge-operator.log"));
  EXPECT_TRUE(ExitedCleanly(resume.Wait(std::chrono::seconds(30)))) << resume.ReadLog();
  log = WaitForLog(bridge, "leaving safe mode", 30);
  const auto released = log.find("operator resume at tick");
  ASSERT_NE(released, std::string::npos) << log;
  EXPECT_NE(log.find("leaving safe mode", released), std::string::npos) << "torque again after the resume: " << log;
  bridge.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(bridge.Wait(std::chrono::seconds(5)))) << bridge.ReadLog();
  controller.Signal(SIGINT);
  EXPECT_TRUE(ExitedCleanly(controller.Wait(std::chrono::seconds(5))));
}
