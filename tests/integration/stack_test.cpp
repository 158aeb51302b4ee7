// The paper's section IV as real processes over DDS in lockstep: plant ->
// estimator -> planner -> controller -> plant. This process listens to
// ground truth, the estimator, the planner and the controller and checks
// the physics: the robot settles from its initial errors and stands, the
// estimate matches the truth, pushes are survived.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <csignal>
#include <map>
#include <memory>
#include <thread>

#include "child_process.hpp"
#include "toehold/services/topics.hpp"

using namespace toehold;
using testkit::BinaryPath;
using testkit::ChildProcess;

namespace {

struct Tick {
  toehold_msg_GroundTruth gt{};
  toehold_msg_EstimatorState est{};
  toehold_msg_PlannerReference ref{};
  toehold_msg_ControllerDiagnostics diag{};
  int have = 0;  // bit mask of what arrived
};

bool ExitedCleanly(const std::optional<int>& st) { return st && WIFEXITED(*st) && WEXITSTATUS(*st) == 0; }

std::map<uint64_t, Tick> RunStack(const std::string& scenario, double duration) {
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  auto mk = [&](const services::TopicInfo& info) {
    return services::MakeTopic(participant, info, services::TimeMode::kLockstep);
  };
  auto t_gt = mk(services::TopicOf<toehold_msg_GroundTruth>::kInfo);
  auto t_est = mk(services::TopicOf<toehold_msg_EstimatorState>::kInfo);
  auto t_ref = mk(services::TopicOf<toehold_msg_PlannerReference>::kInfo);
  auto t_diag = mk(services::TopicOf<toehold_msg_ControllerDiagnostics>::kInfo);
  const dds::Qos lossless = dds::Qos::LosslessReader(dds::QosProfile::kLockstep);
  dds::Reader<toehold_msg_GroundTruth> r_gt(participant, t_gt, lossless);
  dds::Reader<toehold_msg_EstimatorState> r_est(participant, t_est, lossless);
  dds::Reader<toehold_msg_PlannerReference> r_ref(participant, t_ref, lossless);
  dds::Reader<toehold_msg_ControllerDiagnostics> r_diag(participant, t_diag, lossless);

  const std::string tmp = "/tmp/toehold-stack-" + std::to_string(getpid()) + "-";
  ChildProcess est({BinaryPath("toehold-estimator")}, {}, tmp + "estimator.log");
  ChildProcess plan({BinaryPath("toehold-planner")}, {}, tmp + "planner.log");
  ChildProcess ctrl({BinaryPath("toehold-controller")}, {}, tmp + "controller.log");
  // Every tick is needed from tick 0: the plant starts once this test's
  // readers hear the estimator, planner and controller (and it waits for the
  // ground_truth reader and the estimator itself). On a loaded machine
  // discovery can take longer than the services' start (738 ticks were lost).
  const auto matched = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while ((r_est.MatchedPublications() < 1 || r_ref.MatchedPublications() < 1 || r_diag.MatchedPublications() < 1) &&
         std::chrono::steady_clock::now() < matched) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ChildProcess plant({BinaryPath("toehold-plant"), "--scenario", scenario, "--duration", std::to_string(duration),
                      "--wait-truth-readers", "1", "--wait-state-readers", "1"},
                     {}, tmp + "plant.log");
  std::map<uint64_t, Tick> ticks;
  auto drain = [&] {
    toehold_msg_GroundTruth g;
    while (r_gt.Take(g)) ticks[g.header.tick].gt = g, ticks[g.header.tick].have |= 1;
    toehold_msg_EstimatorState e;
    while (r_est.Take(e)) ticks[e.header.tick].est = e, ticks[e.header.tick].have |= 2;
    toehold_msg_PlannerReference p;
    while (r_ref.Take(p)) ticks[p.header.tick].ref = p, ticks[p.header.tick].have |= 4;
    toehold_msg_ControllerDiagnostics d;
    while (r_diag.Take(d)) ticks[d.header.tick].diag = d, ticks[d.header.tick].have |= 8;
  };
  std::optional<int> st;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  while (!(st = plant.Wait(std::chrono::milliseconds(20))) && std::chrono::steady_clock::now() < deadline) drain();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  drain();
  EXPECT_TRUE(ExitedCleanly(st)) << plant.ReadLog();
  for (ChildProcess* p : {&est, &plan, &ctrl}) {
    p->Signal(SIGINT);
    EXPECT_TRUE(ExitedCleanly(p->Wait(std::chrono::seconds(10)))) << p->ReadLog();
  }
  for (const char* n : {"estimator", "planner", "controller", "plant"}) std::remove((tmp + n + ".log").c_str());
  return ticks;
}

double Norm2(double x, double y) { return std::sqrt(x * x + y * y); }

// Which ticks of 0..last the test never heard of, as ranges (for a failure message).
std::string MissingTicks(const std::map<uint64_t, Tick>& ticks, uint64_t last) {
  std::string out;
  uint64_t k = 0;
  while (k <= last) {
    if (ticks.count(k)) {
      ++k;
      continue;
    }
    const uint64_t from = k;
    while (k <= last && !ticks.count(k)) ++k;
    out += (out.empty() ? "" : ", ") + std::to_string(from) + (k - 1 > from ? "-" + std::to_string(k - 1) : "");
  }
  return out.empty() ? "none" : out;
}

// The ICP from the true CoM and velocity with the controller's omega0.
double IcpError(const Tick& t) {
  const double w = t.diag.omega0;
  const double x = t.gt.com.x + t.gt.com_velocity.x / w, y = t.gt.com.y + t.gt.com_velocity.y / w;
  return Norm2(x - t.ref.icp.x, y - t.ref.icp.y);
}

TEST(Stack, StandsAndSettlesFromInitialErrors) {
  const auto ticks = RunStack("stand", 5.0);
  ASSERT_GE(ticks.size(), 5000u) << "missing ticks: " << MissingTicks(ticks, 5000);
  double com_err = 0, height_err = 0, icp_err = 0, est_err = 0, est_err_landing = 0, residual = 0, initial_icp_err = 0;
  uint32_t non_foot = 0;
  int counted = 0;
  for (const auto& [k, t] : ticks) {
    if (t.have != 15) continue;
    non_foot = std::max(non_foot, t.gt.non_foot_contact_count);
    if (t.diag.mode != toehold_msg_COMMAND_TORQUE) continue;
    if (initial_icp_err == 0 && k >= 5) initial_icp_err = IcpError(t);  // the first complete tick from 5 on
    if (t.est.valid) {
      const double e = std::sqrt(std::pow(t.est.com.x - t.gt.com.x, 2) + std::pow(t.est.com.y - t.gt.com.y, 2) +
                                 std::pow(t.est.com.z - t.gt.com.z, 2));
      // While standing (after the tilted feet have landed and settled) vs during the landing.
      (k >= 1000 ? est_err : est_err_landing) = std::max(k >= 1000 ? est_err : est_err_landing, e);
    }
    residual = std::max(residual, std::abs(t.diag.residual.force.z) + std::abs(t.diag.residual.torque.y));
    if (k < 2000) continue;
    // Settled target: CoM over the support-polygon centre at height z_d.
    com_err = std::max(com_err, Norm2(t.gt.com.x - t.ref.icp.x, t.gt.com.y - t.ref.icp.y));
    height_err = std::max(height_err, std::abs(t.gt.com.z - t.ref.com_height));
    icp_err = std::max(icp_err, IcpError(t));
    ++counted;
  }
  std::printf(
      "stand: initial ICP error %.1f mm; after 2 s: CoM %.2f mm, height %.2f mm, ICP %.2f mm; "
      "estimated CoM error %.3f mm standing (%.3f mm in the first second); max |residual| %.2g\n",
      initial_icp_err * 1e3, com_err * 1e3, height_err * 1e3, icp_err * 1e3, est_err * 1e3, est_err_landing * 1e3,
      residual);
  EXPECT_GT(counted, 2900);
  EXPECT_EQ(non_foot, 0u) << "a non-foot contact: the robot fell or stumbled";
  EXPECT_GT(initial_icp_err, 0.01) << "the scenario should start with an ICP error";
  EXPECT_LT(com_err, 5e-3);
  EXPECT_LT(height_err, 5e-3);
  EXPECT_LT(icp_err, 2e-3);
  EXPECT_LT(est_err, 1e-3) << "noise-free sensors: the estimate must match the truth";
  EXPECT_LT(residual, 1e-6);
}

TEST(Stack, SurvivesPushesAtThePelvis) {
  const auto ticks = RunStack("push_stand", 9.0);
  ASSERT_GE(ticks.size(), 9000u) << "missing ticks: " << MissingTicks(ticks, 9000);
  uint32_t non_foot = 0;
  double worst_excursion = 0, final_err = 0;
  for (const auto& [k, t] : ticks) {
    if (t.have != 15) continue;
    non_foot = std::max(non_foot, t.gt.non_foot_contact_count);
    worst_excursion = std::max(worst_excursion, Norm2(t.gt.com.x - t.ref.icp.x, t.gt.com.y - t.ref.icp.y));
    if (k >= 8500) final_err = std::max(final_err, Norm2(t.gt.com.x - t.ref.icp.x, t.gt.com.y - t.ref.icp.y));
  }
  std::printf("push_stand: largest CoM excursion %.1f mm, error in the last 0.5 s %.2f mm\n", worst_excursion * 1e3,
              final_err * 1e3);
  EXPECT_EQ(non_foot, 0u);
  EXPECT_GT(worst_excursion, 0.01) << "the pushes should have moved the robot";
  EXPECT_LT(final_err, 0.01);
}

// Faulty sensors from the mock bridge: every NaN sample and the frozen
// stretch are refused by the estimator, and the controller answers those
// ticks with joint damping, never with torques computed from them. (The
// mock's joints are free rotors without gravity, not a robot the balance
// controller can hold: after a while the controller finds the state
// infeasible and damps; the test is about refusals, not balance.)
TEST(Stack, FaultySensorsMakeTheControllerDamp) {
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  auto topic = services::MakeTopic<toehold_msg_JointCommand>(participant, services::TimeMode::kLockstep);
  dds::Reader<toehold_msg_JointCommand> reader(participant, topic,
                                               dds::Qos::LosslessReader(dds::QosProfile::kLockstep));
  auto st_topic = services::MakeTopic<toehold_msg_ServiceStatus>(participant, services::TimeMode::kLockstep);
  dds::Reader<toehold_msg_ServiceStatus> status(participant, st_topic);
  const std::string tmp = "/tmp/toehold-faults-" + std::to_string(getpid()) + "-";
  ChildProcess est({BinaryPath("toehold-estimator"), "--frozen-ticks", "20"}, {}, tmp + "estimator.log");
  ChildProcess plan({BinaryPath("toehold-planner")}, {}, tmp + "planner.log");
  ChildProcess ctrl({BinaryPath("toehold-controller")}, {}, tmp + "controller.log");
  ChildProcess bridge(
      {BinaryPath("toehold-bridge-mock"), "--duration", "1.0", "--nan-every", "50", "--freeze-after", "800"}, {},
      tmp + "bridge.log");
  std::map<uint64_t, toehold_msg_CommandMode> modes;
  uint64_t est_rejected = 0;
  auto drain = [&] {
    toehold_msg_JointCommand c;
    while (reader.Take(c)) {
      bool finite = true;
      for (double t : c.tau) finite &= std::isfinite(t);
      EXPECT_TRUE(finite) << "tick " << c.header.tick;
      modes[c.header.tick] = c.mode;
    }
    toehold_msg_ServiceStatus s;
    while (status.Take(s))
      if (std::string(s.service) == "estimator") est_rejected = std::max(est_rejected, s.rejected_inputs);
  };
  std::optional<int> st;
  while (!(st = bridge.Wait(std::chrono::milliseconds(20)))) drain();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (ChildProcess* p : {&est, &plan, &ctrl}) {
    p->Signal(SIGINT);
    EXPECT_TRUE(ExitedCleanly(p->Wait(std::chrono::seconds(10)))) << p->ReadLog();
  }
  drain();
  EXPECT_TRUE(ExitedCleanly(st)) << bridge.ReadLog();
  int nan_ticks_damped = 0, frozen_damped = 0, torque = 0;
  for (const auto& [k, mode] : modes) {
    torque += mode == toehold_msg_COMMAND_TORQUE;
    if (k % 50 == 49 && k < 800)
      nan_ticks_damped += mode == toehold_msg_COMMAND_DAMPING;  // sample k + 1 carried the NaN
    if (k > 830) frozen_damped += mode == toehold_msg_COMMAND_DAMPING;
  }
  std::printf("faults: %d torque ticks, %d NaN ticks damped, %d frozen ticks damped, estimator refused %llu\n", torque,
              nan_ticks_damped, frozen_damped, static_cast<unsigned long long>(est_rejected));
  EXPECT_GT(torque, 100) << "the controller did control on the valid samples";
  EXPECT_GE(nan_ticks_damped, 15);
  EXPECT_GT(frozen_damped, 150);
  EXPECT_GE(est_rejected, 15u + 50u) << "NaN samples and frozen ones refused";
  for (const char* n : {"estimator", "planner", "controller", "bridge"}) std::remove((tmp + n + ".log").c_str());
}

}  // namespace
