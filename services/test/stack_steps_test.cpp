// The services' per-sample steps (EstimatorStep, PlannerStep,
// ControllerStep), run without DDS on samples from the ODE plant: tick
// discipline, refusals with what was expected and got, and outputs. Also
// what toehold-sim builds on: CdrEncoder (against the test kit's own reading
// of Cyclone's wire format), scenario overrides and controller gains by name.
#include "toehold/services/stack_steps.hpp"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <functional>
#include <map>

#include "../sim/sim.hpp"
#include "cdr.hpp"
#include "sample_fill.hpp"
#include "toehold/plant/ode_plant.hpp"
#include "toehold/services/recording.hpp"
#include "toehold/services/stack_messages.hpp"

namespace toehold::services {
namespace {

const model::Model& Robot() {
  static const model::Model m = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  return m;
}

template <class T>
void ExpectEncodesAsCyclone(uint64_t seed) {
  T sample{};
  testkit::FillSample(sample, seed);
  const dds_topic_descriptor_t& desc = *TopicOf<T>::kInfo.descriptor;
  CdrEncoder encoder(desc);
  const std::vector<uint8_t>& cdr = encoder.Encode(&sample);
  SCOPED_TRACE(desc.m_typename);
  ASSERT_GE(cdr.size(), 4u);
  EXPECT_EQ(cdr[0], 0x00);
  EXPECT_EQ(cdr[1], 0x01);  // CDR_LE
  EXPECT_EQ(cdr.size() % 4, 0u);
  const std::string_view bytes(reinterpret_cast<const char*>(cdr.data()), cdr.size());
  EXPECT_EQ(std::string(testkit::RecordedPayload(bytes)), testkit::CdrPayload(&sample, &desc));
}

TEST(CdrEncoder, EveryWireTypeEncodesAsCycloneWritesIt) {
  ExpectEncodesAsCyclone<toehold_msg_RobotState>(1);
  ExpectEncodesAsCyclone<toehold_msg_GroundTruth>(2);
  ExpectEncodesAsCyclone<toehold_msg_EstimatorState>(3);
  ExpectEncodesAsCyclone<toehold_msg_PlannerReference>(4);
  ExpectEncodesAsCyclone<toehold_msg_JointCommand>(5);
  ExpectEncodesAsCyclone<toehold_msg_ControllerDiagnostics>(6);
  ExpectEncodesAsCyclone<toehold_msg_OperatorCommand>(7);
  ExpectEncodesAsCyclone<toehold_msg_ServiceStatus>(8);
  ExpectEncodesAsCyclone<toehold_msg_Perturbation>(9);
}

template <class T>
void ExpectHeaderSeq(uint64_t seed) {
  T sample{};
  testkit::FillSample(sample, seed);
  const TopicInfo& info = TopicOf<T>::kInfo;
  CdrEncoder encoder(*info.descriptor);
  const std::vector<uint8_t>& cdr = encoder.Encode(&sample);
  const std::string_view bytes(reinterpret_cast<const char*>(cdr.data()), cdr.size());
  SCOPED_TRACE(std::string(info.name) + " seed " + std::to_string(seed));
  EXPECT_EQ(HeaderSeq(info, bytes), std::optional<uint64_t>(sample.header.seq));
  EXPECT_EQ(HeaderSeq(info, bytes.substr(0, 12)), std::nullopt) << "too short for the header";
}

// The recorder counts what it missed from each writer's header.seq, read
// straight from the CDR it records (ServiceStatus: after its key string).
TEST(HeaderSeq, ReadsEveryWireTypesSeqFromItsCdr) {
  for (uint64_t seed : {0u, 1u, 7u, 1234u}) {
    ExpectHeaderSeq<toehold_msg_RobotState>(seed);
    ExpectHeaderSeq<toehold_msg_GroundTruth>(seed);
    ExpectHeaderSeq<toehold_msg_EstimatorState>(seed);
    ExpectHeaderSeq<toehold_msg_PlannerReference>(seed);
    ExpectHeaderSeq<toehold_msg_JointCommand>(seed);
    ExpectHeaderSeq<toehold_msg_ControllerDiagnostics>(seed);
    ExpectHeaderSeq<toehold_msg_OperatorCommand>(seed);
    ExpectHeaderSeq<toehold_msg_ServiceStatus>(seed);
    ExpectHeaderSeq<toehold_msg_Perturbation>(seed);
  }
  // Big-endian CDR (encapsulation 0x0000): tick, stamp_ns, then seq = 0x0102030405060708.
  std::string be("\x00\x00\x00\x00", 4);
  be += std::string(16, '\0');
  be += std::string("\x01\x02\x03\x04\x05\x06\x07\x08", 8);
  EXPECT_EQ(HeaderSeq(TopicOf<toehold_msg_JointCommand>::kInfo, be), std::optional<uint64_t>(0x0102030405060708ull));
  EXPECT_EQ(HeaderSeq(TopicOf<toehold_msg_JointCommand>::kInfo, "\x00\x02\x00\x00" + std::string(24, '\0')),
            std::nullopt)
      << "not plain CDR";
}

std::string OverrideError(const std::string& yaml, const std::vector<std::string>& a) {
  try {
    OverrideScenario(yaml, a, "t.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ScenarioOverride, ReplacesAndAddsValuesAtKeyPathsAndListIndices) {
  const std::string yaml = "name: t\nduration: 1\nworld: {ground: flat}\nlist: [{a: 1}, {a: 2}]\n";
  const std::string out =
      OverrideScenario(yaml, {"duration=2.5", "world.ground=stairs", "list.1.a=7", "walking.steps=3"}, "t.yaml");
  const Scenario s = LoadScenario(ScenarioPath("walk_flat"), Robot(), {"duration=2.5", "walking.steps=3"});
  EXPECT_DOUBLE_EQ(s.duration, 2.5);
  EXPECT_EQ(s.walking.steps, 3);
  EXPECT_NE(out.find("ground: stairs"), std::string::npos) << out;
  EXPECT_NE(out.find("a: 7"), std::string::npos) << out;
}

TEST(ScenarioOverride, RefusesMalformedAssignmentsSayingWhatWasExpected) {
  const std::string yaml = "name: t\nduration: 1\nlist: [1, 2]\n";
  EXPECT_NE(OverrideError(yaml, {"duration"}).find("expected key.path=value"), std::string::npos);
  EXPECT_NE(OverrideError(yaml, {"=3"}).find("expected key.path=value"), std::string::npos);
  EXPECT_NE(OverrideError(yaml, {"a..b=3"}).find("empty key"), std::string::npos);
  EXPECT_NE(OverrideError(yaml, {"duration.x=3"}).find("is a value"), std::string::npos);
  EXPECT_NE(OverrideError(yaml, {"list.5=3"}).find("index"), std::string::npos);
  EXPECT_NE(OverrideError(yaml, {"list.x=3"}).find("expected a list index"), std::string::npos);
  EXPECT_NE(OverrideError(yaml, {"duration=[1"}).find("not valid YAML"), std::string::npos);
  // An unknown key passes the override and fails validation, as in a file.
  try {
    LoadScenario(ScenarioPath("walk_flat"), Robot(), {"walking.stpes=3"});
    ADD_FAILURE() << "an unknown key was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("stpes"), std::string::npos) << e.what();
  }
}

TEST(ControllerGains, SetByNameOrRefusedWithTheKnownNames) {
  controller::Gains g;
  SetControllerGain(g, "k_ic=5.5");
  EXPECT_DOUBLE_EQ(g.k_ic, 5.5);
  SetControllerGain(g, "kp_foot=650");
  EXPECT_DOUBLE_EQ(g.kp_foot, 650);
  auto error = [&](const std::string& a) {
    try {
      SetControllerGain(g, a);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error("k_icc=1").find("known: k_ic"), std::string::npos);
  EXPECT_NE(error("k_ic=fast").find("expected a finite number, got 'fast'"), std::string::npos);
  EXPECT_NE(error("k_ic=1x").find("expected a finite number"), std::string::npos);
  EXPECT_NE(error("k_ic=nan").find("expected a finite number"), std::string::npos);
  EXPECT_NE(error("k_ic").find("expected name=value"), std::string::npos);
  SetControllerGain(g, "dls_at_sole=true");  // a switch
  EXPECT_TRUE(g.dls_at_sole);
  SetControllerGain(g, "dls_at_sole=false");
  EXPECT_FALSE(g.dls_at_sole);
  EXPECT_NE(error("dls_at_sole=1").find("expected true or false, got '1'"), std::string::npos);
  EXPECT_GE(ControllerGainNames().size(), 20u);
}

// robot_state samples of the ODE plant standing (walk_flat's world), tick by tick.
class PlantSamples {
 public:
  PlantSamples() : scenario_(LoadScenario(ScenarioPath("walk_flat"), Robot())), plant_(Robot(), scenario_.plant) {
    plant::JointCommandIn damping;
    damping.mode = plant::CommandMode::kDamping;
    damping.damping = 8.0;
    plant_.WriteCommand(damping);
  }
  toehold_msg_RobotState Next() {
    if (tick_ > 0) plant_.Step();
    plant_.ReadSensors(reading_);
    toehold_msg_RobotState s{};
    ToMessage(reading_, Robot().joint_name_hash(), s);
    s.header.tick = tick_++;
    return s;
  }
  const Scenario& scenario() const { return scenario_; }

 private:
  Scenario scenario_;
  plant::OdePlant plant_;
  plant::SensorReading reading_;
  uint64_t tick_ = 0;
};

TEST(EstimatorStep, AnswersEachTickOnceRepeatsARepeatAndRefusesStaleOrForeignSamples) {
  PlantSamples robot;
  EstimatorStep step(Robot(), estimator::EstimatorConfig{});
  toehold_msg_RobotState s0 = robot.Next(), s1 = robot.Next(), s2 = robot.Next();
  EXPECT_EQ(step.Process(s0), StepOutcome::kPublish);
  EXPECT_FALSE(step.output().valid) << "tick 0 has no loaded contact point yet to set the world frame on";
  EXPECT_EQ(step.rejected(), 1u);
  EXPECT_EQ(step.Process(s1), StepOutcome::kPublish);
  EXPECT_TRUE(step.output().valid);
  EXPECT_EQ(step.output().header.tick, 1u);
  EXPECT_EQ(step.Process(s1), StepOutcome::kRepeat);
  EXPECT_EQ(step.output().header.tick, 1u);
  EXPECT_EQ(step.rejected(), 1u);
  EXPECT_EQ(step.Process(s0), StepOutcome::kNone);  // stale: nothing goes out
  EXPECT_EQ(step.rejected(), 2u);
  s2.joint_name_hash ^= 1;  // another robot's joint list: an invalid state for this tick
  EXPECT_EQ(step.Process(s2), StepOutcome::kPublish);
  EXPECT_FALSE(step.output().valid);
  EXPECT_EQ(step.output().header.tick, 2u);
  EXPECT_EQ(step.rejected(), 3u);
  toehold_msg_RobotState s3 = robot.Next();
  s3.q[4] = std::nan("");
  EXPECT_EQ(step.Process(s3), StepOutcome::kPublish);
  EXPECT_FALSE(step.output().valid);
  EXPECT_EQ(step.rejected(), 4u);
}

// The mock bridge's --freeze-after and --nan-every together: a NaN sample
// inside a frozen stretch is refused and leaves the frozen count alone (it
// had been taken as the sample to compare with and reset the count, so
// frozen_limit - 1 frozen samples of every NaN period got through).
TEST(EstimatorStep, AFrozenSensorStaysRefusedThroughNaNSamples) {
  PlantSamples robot;
  constexpr int kLimit = 5;
  EstimatorStep step(Robot(), estimator::EstimatorConfig{}, kLimit);
  toehold_msg_RobotState last{};
  for (int k = 0; k < 20; ++k) ASSERT_EQ(step.Process(last = robot.Next()), StepOutcome::kPublish);
  ASSERT_TRUE(step.output().valid);
  int accepted = 0, last_accepted = -1;
  for (int k = 0; k < 60; ++k) {
    toehold_msg_RobotState frozen = last;  // the sensor values stop; the tick goes on
    frozen.header = robot.Next().header;
    if (k % 10 == 9) frozen.q[0] = std::nan("");
    ASSERT_EQ(step.Process(frozen), StepOutcome::kPublish);
    if (step.output().valid) {
      ++accepted;
      last_accepted = k;
    }
  }
  // Only the first kLimit - 1 repeats pass (a robot at rest repeats too).
  EXPECT_EQ(accepted, kLimit - 1);
  EXPECT_EQ(last_accepted, kLimit - 2);
  // The sensor comes back: its next sample is valid again.
  ASSERT_EQ(step.Process(robot.Next()), StepOutcome::kPublish);
  EXPECT_TRUE(step.output().valid);
}

TEST(EstimatorStep, OneForgedHugeTickIsRefusedAndDoesNotStallTheChain) {
  // The fuzzing report of issue 13: one robot_state with tick 2^64-1 made
  // every later state stale. Now it is refused, nothing goes out for it, and
  // the next real tick is answered.
  PlantSamples robot;
  EstimatorStep step(Robot(), estimator::EstimatorConfig{});
  for (int k = 0; k < 5; ++k) ASSERT_EQ(step.Process(robot.Next()), StepOutcome::kPublish);
  const uint64_t before = step.rejected();
  toehold_msg_RobotState forged = robot.Next();
  const uint64_t real_tick = forged.header.tick;
  forged.header.tick = UINT64_MAX;
  EXPECT_EQ(step.Process(forged), StepOutcome::kNone);
  EXPECT_EQ(step.rejected(), before + 1);
  forged.header.tick = real_tick;
  ASSERT_EQ(step.Process(forged), StepOutcome::kPublish);
  EXPECT_TRUE(step.output().valid);
  EXPECT_EQ(step.output().header.tick, real_tick);
}

// Lockstep: a tick past the next is refused, and so is a run of forged
// consecutive ticks far ahead (ten of them would confirm a jump on the
// realtime gate); the next real tick is answered.
TEST(EstimatorStep, LockstepRefusesTicksPastTheNextAndKeepsAnswering) {
  PlantSamples robot;
  EstimatorStep step(Robot(), estimator::EstimatorConfig{});
  for (int k = 0; k < 5; ++k) ASSERT_EQ(step.Process(robot.Next()), StepOutcome::kPublish);
  const uint64_t before = step.rejected();
  const toehold_msg_RobotState real = robot.Next();
  toehold_msg_RobotState forged = real;
  forged.header.tick += 636;
  EXPECT_EQ(step.Process(forged), StepOutcome::kNone);
  for (uint64_t k = 0; k < 12; ++k) {
    forged.header.tick = 100000 + k;
    EXPECT_EQ(step.Process(forged), StepOutcome::kNone);
  }
  EXPECT_EQ(step.rejected(), before + 13);
  ASSERT_EQ(step.Process(real), StepOutcome::kPublish);
  EXPECT_TRUE(step.output().valid);
  EXPECT_EQ(step.output().header.tick, real.header.tick);
}

// A finite but impossible reading (a glitch, a corrupt sample: the fuzz
// test's DBL_MAX and 1e300 values) is refused, its tick answered invalid, and
// the estimate goes on from where it was: integrated, one had left it
// non-finite for good, published as valid.
TEST(EstimatorStep, AnImpossibleReadingIsRefusedAndLeavesTheEstimateAsItWas) {
  PlantSamples robot, twin;
  EstimatorStep step(Robot(), estimator::EstimatorConfig{}), reference(Robot(), estimator::EstimatorConfig{});
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(step.Process(robot.Next()), StepOutcome::kPublish);
    reference.Process(twin.Next());
  }
  ASSERT_TRUE(step.output().valid);
  const std::vector<std::function<void(toehold_msg_RobotState&)>> corruptions = {
      [](auto& s) { s.imu.linear_acceleration.x = DBL_MAX; },
      [](auto& s) { s.imu.angular_velocity.z = 1e300; },
      [](auto& s) { s.qd[3] = 1e6; },
      [](auto& s) { s.q[5] = 50; },
      [](auto& s) { s.feet[0].contact_normal_force[1] = -1e9; },
  };
  for (const auto& corrupt : corruptions) {
    toehold_msg_RobotState s = robot.Next();
    reference.Process(twin.Next());
    corrupt(s);
    ASSERT_EQ(step.Process(s), StepOutcome::kPublish);
    EXPECT_FALSE(step.output().valid);
  }
  ASSERT_EQ(step.Process(robot.Next()), StepOutcome::kPublish);
  reference.Process(twin.Next());
  ASSERT_TRUE(step.output().valid);
  EXPECT_EQ(CheckFinite(step.output()), "");
  // Five ticks not integrated: the estimate is the uncorrupted one's within millimetres.
  const auto& a = step.output().com;
  const auto& b = reference.output().com;
  EXPECT_NEAR(a.x, b.x, 2e-3);
  EXPECT_NEAR(a.y, b.y, 2e-3);
  EXPECT_NEAR(a.z, b.z, 2e-3);
}

// An operator plan is refused when a footstep is out of reach of the sole
// standing while it swings, or the same foot steps twice (the fuzz test's
// forged plan with a step 1e6 m away was accepted).
TEST(ReadFootstepPlan, RefusesAPlanOutOfReachOrNotAlternating) {
  FootstepPlan plan;
  plan.swing_time = 0.5;
  for (int i = 0; i < 4; ++i) {
    planner::Footstep f;
    f.foot = i % 2 == 0 ? 0 : 1;
    f.sole = model::Vector3d(0.2 * (i + 1), f.foot == 0 ? 0.1 : -0.1, 0);
    plan.steps.push_back(f);
  }
  const toehold_msg_OperatorCommand good = MakeOperatorCommands(&plan, -1, -1).front();
  std::array<model::Transform, 2> feet;
  feet[0].p = model::Vector3d(0, 0.1, 0);
  feet[1].p = model::Vector3d(0, -0.1, 0);
  std::vector<planner::Footstep> read;
  EXPECT_EQ(ReadFootstepPlan(good, read, &feet), "");
  EXPECT_EQ(read.size(), 4u);
  toehold_msg_OperatorCommand far = good;
  far.footsteps[2].pose.position.x = 1e6;
  read.clear();
  EXPECT_EQ(ReadFootstepPlan(far, read),
            "footsteps[2].pose: expected within 1.2 m across and 0.6 m up or down of the "
            "step before, got (1e+06, 0.2, 0) m away");
  toehold_msg_OperatorCommand away = good;  // the whole plan 3 m ahead of the robot
  for (uint32_t i = 0; i < away.footstep_count; ++i) away.footsteps[i].pose.position.x += 3;
  read.clear();
  EXPECT_EQ(ReadFootstepPlan(away, read), "") << "without the robot's soles only the steps' own distances are checked";
  read.clear();
  EXPECT_NE(ReadFootstepPlan(away, read, &feet).find("of the other foot's sole"), std::string::npos);
  toehold_msg_OperatorCommand same = good;
  same.footsteps[1].side = same.footsteps[0].side;
  read.clear();
  EXPECT_NE(ReadFootstepPlan(same, read).find("footsteps[1].side: expected the other foot"), std::string::npos);
}

// Commands stamped far ahead fill the planner's queue: the one due soonest
// still gets in (the latest is dropped), so they cannot lock the operator out.
TEST(PlannerStep, AFullQueueKeepsTheCommandsDueSoonest) {
  PlantSamples robot;
  EstimatorStep estimator(Robot(), estimator::EstimatorConfig{});
  planner::PlannerConfig cfg;
  cfg.walking = robot.scenario().walking;
  PlannerStep step(Robot(), cfg);
  for (int k = 0; k < 20; ++k) {
    toehold_msg_OperatorCommand far{};
    far.action = toehold_msg_OPERATOR_STOP;
    far.header.stamp_ns = INT64_MAX - k;
    step.Offer(far);
  }
  EXPECT_EQ(step.rejected(), 4u) << "16 wait; the 4 due after all of them are refused";
  for (const auto& c : MakeOperatorCommands(nullptr, 0.05, -1)) step.Offer(c);
  EXPECT_EQ(step.rejected(), 5u) << "the one due last dropped for the START";
  int first_walking_tick = -1;
  for (int k = 1; k <= 100 && first_walking_tick < 0; ++k) {
    const toehold_msg_RobotState s = robot.Next();
    if (estimator.Process(s) != StepOutcome::kPublish || !estimator.output().valid) continue;
    ASSERT_EQ(step.Process(estimator.output()), StepOutcome::kPublish);
    if (step.planner().state() != planner::WalkingState::kHalt) first_walking_tick = static_cast<int>(s.header.tick);
  }
  EXPECT_EQ(first_walking_tick, 50);
}

// RESUME is the robot seam's: sent first and at once, and the planner
// neither queues nor refuses it.
TEST(PlannerStep, LeavesTheOperatorsResumeToTheRobot) {
  const auto commands = MakeOperatorCommands(nullptr, 0.05, -1, true);
  ASSERT_EQ(commands.size(), 2u);
  EXPECT_EQ(commands[0].action, toehold_msg_OPERATOR_RESUME);
  EXPECT_EQ(commands[0].header.stamp_ns, 0);
  EXPECT_EQ(commands[1].action, toehold_msg_OPERATOR_START);
  planner::PlannerConfig cfg;
  PlannerStep step(Robot(), cfg);
  for (int k = 0; k < 40; ++k) step.Offer(commands[0]);
  EXPECT_EQ(step.rejected(), 0u) << "40 resumes: none queued (the queue holds 16), none refused";
  toehold_msg_OperatorCommand far{};
  far.action = toehold_msg_OPERATOR_STOP;
  for (int k = 0; k < 16; ++k) step.Offer(far);
  EXPECT_EQ(step.rejected(), 0u) << "the queue's 16 places were all still free";
  step.Offer(far);
  EXPECT_EQ(step.rejected(), 1u) << "and now they are taken";
}

// A planner started again (TOEHOLD_RESTART) gets the operator's earlier
// commands as the topic's history: those written before it started are its
// dead predecessor's and are refused, so a consumed START is not replayed;
// one written after it started is taken.
TEST(PlannerStep, AStartedAgainPlannerDoesNotReplayItsPredecessorsCommands) {
  PlantSamples robot;
  EstimatorStep estimator(Robot(), estimator::EstimatorConfig{});
  planner::PlannerConfig cfg;
  cfg.walking = robot.scenario().walking;
  PlannerStep step(Robot(), cfg);
  constexpr int64_t kStarted = 1'800'000'000'000'000'000;  // wall clock, ns
  step.RefuseCommandsWrittenBefore(kStarted);
  const auto commands = MakeOperatorCommands(nullptr, 0.05, -1);
  ASSERT_EQ(commands.size(), 1u);
  step.Offer(commands[0], kStarted - 1'000'000);
  EXPECT_EQ(step.rejected(), 1u) << "the START written 1 ms before this planner started";
  int last_tick = -1;
  const auto walks_by = [&](int ticks) {
    for (int k = 1; k <= ticks; ++k) {
      const toehold_msg_RobotState s = robot.Next();
      last_tick = static_cast<int>(s.header.tick);
      if (estimator.Process(s) != StepOutcome::kPublish || !estimator.output().valid) continue;
      step.Process(estimator.output());
      if (step.planner().state() != planner::WalkingState::kHalt) return static_cast<int>(s.header.tick);
    }
    return -1;
  };
  EXPECT_EQ(walks_by(100), -1) << "not replayed: the planner holds";
  const int held_to = last_tick;
  toehold_msg_OperatorCommand again = commands[0];
  again.header.stamp_ns = 0;  // now
  step.Offer(again, kStarted + 5'000'000);
  EXPECT_EQ(walks_by(10), held_to + 1) << "sent again after the start: taken at the next tick";
  EXPECT_EQ(step.rejected(), 1u);
}

TEST(PlannerStep, AppliesOperatorCommandsAtTheirStampAndRefusesBadOnes) {
  PlantSamples robot;
  EstimatorStep estimator(Robot(), estimator::EstimatorConfig{});
  planner::PlannerConfig cfg;
  cfg.walking = robot.scenario().walking;
  PlannerStep step(Robot(), cfg);
  toehold_msg_OperatorCommand bad{};
  bad.action = toehold_msg_OPERATOR_START;
  bad.header.stamp_ns = -1;
  step.Offer(bad);
  EXPECT_EQ(step.rejected(), 1u);
  for (const auto& c : MakeOperatorCommands(nullptr, 0.05, -1)) step.Offer(c);
  // Before any valid estimator_state the planner has nothing to say.
  toehold_msg_EstimatorState invalid{};
  invalid.valid = false;
  EXPECT_EQ(step.Process(invalid), StepOutcome::kNone);
  EXPECT_EQ(step.rejected(), 2u);
  int first_walking_tick = -1;
  for (int k = 1; k <= 100; ++k) {
    const toehold_msg_RobotState s = robot.Next();
    if (estimator.Process(s) != StepOutcome::kPublish || !estimator.output().valid) continue;
    ASSERT_EQ(step.Process(estimator.output()), StepOutcome::kPublish);
    EXPECT_EQ(step.output().header.tick, s.header.tick);
    if (first_walking_tick < 0 && step.planner().state() != planner::WalkingState::kHalt) {
      first_walking_tick = static_cast<int>(s.header.tick);
      EXPECT_TRUE(step.state_changed());
    }
  }
  EXPECT_EQ(first_walking_tick, 50) << "START stamped 0.05 s takes effect at the tick stamped 0.05 s";
  EXPECT_EQ(step.rejected(), 2u);
}

TEST(ControllerStep, LockstepWaitsForTheReferenceOfItsTickAndDampsAnInvalidTickAtOnce) {
  PlantSamples robot;
  EstimatorStep estimator(Robot(), estimator::EstimatorConfig{});
  planner::PlannerConfig cfg;
  PlannerStep planner(Robot(), cfg);
  ControllerStep step(Robot(), controller::Gains{}, /*lockstep=*/true);
  std::vector<ControllerStep::Output> outs;
  auto collect = [&](const ControllerStep::Output& o) { outs.push_back(o); };
  // Tick 0: the estimator has no loaded contact yet -> invalid -> damping at once.
  estimator.Process(robot.Next());
  step.OfferState(estimator.output());
  step.Process(collect);
  ASSERT_EQ(outs.size(), 1u);
  EXPECT_EQ(outs[0].command->mode, toehold_msg_COMMAND_DAMPING);
  EXPECT_TRUE(step.safe());
  // A valid tick waits for its reference.
  for (int k = 0; k < 5 && !(estimator.output().valid); ++k) estimator.Process(robot.Next());
  ASSERT_TRUE(estimator.output().valid);
  const uint64_t tick = estimator.output().header.tick;
  outs.clear();
  step.OfferState(estimator.output());
  step.Process(collect);
  EXPECT_TRUE(outs.empty()) << "answered without the planner's reference of tick " << tick;
  ASSERT_EQ(planner.Process(estimator.output()), StepOutcome::kPublish);
  step.OfferReference(planner.output());
  step.Process(collect);
  ASSERT_EQ(outs.size(), 1u);
  EXPECT_EQ(outs[0].command->header.tick, tick);
  EXPECT_EQ(outs[0].command->mode, toehold_msg_COMMAND_TORQUE);
  ASSERT_NE(outs[0].diagnostics, nullptr);
  for (double tau : outs[0].command->tau) EXPECT_TRUE(std::isfinite(tau));
  EXPECT_FALSE(step.safe());
  // The chain re-sends tick k: the same command again, no new diagnostics.
  outs.clear();
  step.OfferState(estimator.output());
  step.Process(collect);
  ASSERT_EQ(outs.size(), 1u);
  EXPECT_EQ(outs[0].diagnostics, nullptr);
  EXPECT_EQ(outs[0].command->header.tick, tick);
  // An older tick is refused and counted.
  toehold_msg_EstimatorState old = estimator.output();
  old.header.tick = tick - 1;
  step.OfferState(old);
  EXPECT_EQ(step.rejected(), 1u);
}

// Pipelined (toehold-plant --pipeline) the state of tick k+1 can come while
// tick k still waits for its reference: it waits its turn, and each tick is
// answered once, in order; a tick beyond the next is still refused.
// The planner's fall (WALKING_FALLEN) is answered with joint damping, not
// torques, for as long as it lasts: a robot that is down is not balanced.
TEST(ControllerStep, AFallTheCommandIsJointDamping) {
  PlantSamples robot;
  EstimatorStep estimator(Robot(), estimator::EstimatorConfig{});
  planner::PlannerConfig cfg;
  PlannerStep planner(Robot(), cfg);
  ControllerStep step(Robot(), controller::Gains{}, /*lockstep=*/true);
  std::map<uint64_t, toehold_msg_CommandMode> modes;  // by tick
  auto collect = [&](const ControllerStep::Output& o) { modes[o.command->header.tick] = o.command->mode; };
  std::vector<uint64_t> fallen;  // ticks whose reference says WALKING_FALLEN
  bool torque = false;
  for (int k = 0; k < 20; ++k) {
    estimator.Process(robot.Next());
    step.OfferState(estimator.output());
    if (estimator.output().valid && planner.Process(estimator.output()) == StepOutcome::kPublish) {
      toehold_msg_PlannerReference r = planner.output();
      if (torque) {  // once it stood under torque: the planner says the robot fell
        r.state = toehold_msg_WALKING_FALLEN;
        fallen.push_back(r.header.tick);
      }
      step.OfferReference(r);
    }
    step.Process(collect);
    for (const auto& [tick, mode] : modes) torque |= mode == toehold_msg_COMMAND_TORQUE;
  }
  ASSERT_TRUE(torque) << "the robot never stood under torque";
  ASSERT_GE(fallen.size(), 3u);
  for (uint64_t tick : fallen) {
    ASSERT_EQ(modes.count(tick), 1u) << "tick " << tick << " not answered";
    EXPECT_EQ(modes[tick], toehold_msg_COMMAND_DAMPING) << "tick " << tick;
  }
  EXPECT_TRUE(step.safe());
  EXPECT_STREQ(step.safe_reason(), "the planner detected a fall");
}

TEST(ControllerStep, LockstepTakesTheNextStateWhileATickWaitsForItsReference) {
  PlantSamples robot;
  EstimatorStep estimator(Robot(), estimator::EstimatorConfig{});
  planner::PlannerConfig cfg;
  PlannerStep planner(Robot(), cfg);
  ControllerStep step(Robot(), controller::Gains{}, /*lockstep=*/true);
  std::vector<uint64_t> answered;
  auto collect = [&](const ControllerStep::Output& o) { answered.push_back(o.command->header.tick); };
  do {
    estimator.Process(robot.Next());
    step.OfferState(estimator.output());
    if (planner.Process(estimator.output()) == StepOutcome::kPublish) step.OfferReference(planner.output());
    step.Process(collect);
  } while (!estimator.output().valid);
  answered.clear();
  // Ticks k and k+1 from the estimator before the planner's k.
  ASSERT_EQ(estimator.Process(robot.Next()), StepOutcome::kPublish);
  const toehold_msg_EstimatorState k = estimator.output();
  ASSERT_EQ(estimator.Process(robot.Next()), StepOutcome::kPublish);
  const toehold_msg_EstimatorState k1 = estimator.output();
  step.OfferState(k);
  step.OfferState(k1);
  toehold_msg_EstimatorState far = k1;
  far.header.tick = k1.header.tick + 2;
  step.OfferState(far);
  EXPECT_EQ(step.rejected(), 1u) << "a tick past the next offered one";
  step.Process(collect);
  EXPECT_TRUE(answered.empty());
  ASSERT_EQ(planner.Process(k), StepOutcome::kPublish);
  step.OfferReference(planner.output());
  step.Process(collect);
  ASSERT_EQ(planner.Process(k1), StepOutcome::kPublish);
  step.OfferReference(planner.output());
  step.Process(collect);
  EXPECT_EQ(answered, (std::vector<uint64_t>{k.header.tick, k1.header.tick}));
}

}  // namespace
}  // namespace toehold::services

namespace toehold::services {
namespace {

TEST(MidYaw, IsMidwayAlongTheShorterArc) {
  EXPECT_EQ(MidYaw(0.0, 0.0), 0.0);
  EXPECT_NEAR(MidYaw(0.1, 0.3), 0.2, 1e-15);
  EXPECT_NEAR(MidYaw(-0.4, 0.2), -0.1, 1e-15);
  // Feet at +179 and -179 degrees face 180 degrees, not 0 (the arithmetic mean).
  const double deg = M_PI / 180;
  EXPECT_NEAR(std::abs(std::remainder(MidYaw(179 * deg, -179 * deg), 2 * M_PI)), M_PI, 1e-12);
  EXPECT_NEAR(std::remainder(MidYaw(-179 * deg, 177 * deg), 2 * M_PI), 179 * deg, 1e-12);
}

}  // namespace
}  // namespace toehold::services
