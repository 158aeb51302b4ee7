// Scenario files: every shipped file loads; malformed ones are refused with
// the file, the key and what was expected.
#include "toehold/services/scenario.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace toehold::services {
namespace {

const model::Model& Robot() {
  static const model::Model m = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  return m;
}

std::string ErrorOf(const std::string& yaml) {
  try {
    ParseScenario(yaml, "test.yaml", Robot());
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "accepted";
}

const char* kMinimal = "name: t\nduration: 1\nworld: {ground: flat}\n";

TEST(Scenario, EveryShippedScenarioLoads) {
  int n = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(ScenarioPath("x")).parent_path())) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const Scenario s = LoadScenario(entry.path().string(), Robot());
    EXPECT_EQ(s.name + ".yaml", entry.path().filename().string()) << "name should match the file name";
    EXPECT_EQ(s.plant.initial_q.size(), Robot().nq());
    ++n;
  }
  EXPECT_GE(n, 2);
}

TEST(Scenario, MinimalFileGetsDefaults) {
  const Scenario s = ParseScenario(kMinimal, "test.yaml", Robot());
  EXPECT_EQ(s.name, "t");
  EXPECT_FALSE(s.plant.stairs);
  EXPECT_EQ(s.plant.solver.substeps_per_tick, 10);
}

TEST(Scenario, StandsOnTheGroundWithAutoHeight) {
  for (const char* name : {"stand", "quiet_stand"}) {
    const Scenario s = LoadScenario(ScenarioPath(name), Robot());
    model::Data d(Robot());
    model::CalcForwardKinematics(Robot(), d, s.plant.initial_q);
    double z = INFINITY;
    for (const auto& foot : Robot().humanoid().contact_frame)
      for (int c : foot) z = std::min(z, model::FramePose(Robot(), d, c).p.z());
    EXPECT_NEAR(z, -Robot().total_mass() * 9.81 / (8 * s.plant.contact.stiffness), 1e-9) << name;
  }
}

// Where the robot starts sets the estimator's world frame: a scenario with
// the robot 1.5 m ahead and 0.5 m to the right gives that pelvis position
// (and no position at all, the origin).
TEST(Scenario, TheStartPositionIsWhereTheEstimatorsWorldFrameHasThePelvis) {
  const Scenario moved =
      ParseScenario(std::string(kMinimal) + "robot: {pelvis_position: [1.5, -0.5, auto]}\n", "test.yaml", Robot());
  EXPECT_EQ(StartPelvisXy(moved), Eigen::Vector2d(1.5, -0.5));
  EXPECT_DOUBLE_EQ(moved.plant.initial_q(0), 1.5);
  EXPECT_EQ(StartPelvisXy(ParseScenario(kMinimal, "test.yaml", Robot())), Eigen::Vector2d::Zero());
}

// The estimator takes its IMU's noise from the scenario's sensors section
// (its attitude filter's gain), and the world frame as above; without the
// section it takes the orientation as read.
TEST(Scenario, TheEstimatorTakesTheImusNoiseFromTheSensorsSection) {
  estimator::EstimatorConfig c;
  ConfigureEstimator(
      ParseScenario(std::string(kMinimal) + "robot: {pelvis_position: [2.0, 1.0, auto]}\n"
                                            "sensors: {imu_orientation: {stddev: 1.0e-3}, imu_angular_velocity: "
                                            "{stddev: 5.0e-3}, joint_position: {stddev: 2.0e-4}}\n",
                    "test.yaml", Robot()),
      c);
  EXPECT_DOUBLE_EQ(c.imu_orientation_noise, 1e-3);
  EXPECT_DOUBLE_EQ(c.gyro_noise, 5e-3);
  EXPECT_EQ(c.initial_pelvis_xy, Eigen::Vector2d(2.0, 1.0));
  EXPECT_LT(estimator::AttitudeGain(c), 0.01);
  estimator::EstimatorConfig quiet;
  ConfigureEstimator(ParseScenario(kMinimal, "test.yaml", Robot()), quiet);
  EXPECT_EQ(quiet.imu_orientation_noise, 0.0);
  EXPECT_EQ(estimator::AttitudeGain(quiet), 1.0);
}

TEST(Scenario, RefusesUnknownKey) {
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "contact: {stifness: 1e6}\n"),
            "test.yaml: contact.stifness: expected no such key (known here: stiffness, damping, friction, non_foot), "
            "got unknown "
            "key 'stifness'");
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "extra: 1\n").find("unknown key 'extra'"), std::string::npos);
}

TEST(Scenario, RefusesARepeatedKey) {
  // A second model_mismatch under an empty first one: yaml-cpp would read the
  // first (null) and the run would have no mismatch at all.
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "model_mismatch:\nmodel_mismatch:\n  - {link: torso, mass_scale: 1.1}\n"),
            "test.yaml:5: key 'model_mismatch' appears twice in one mapping (expected each key once; yaml-cpp "
            "would use the first)");
  EXPECT_NE(ErrorOf("name: t\nduration: 1\nworld: {ground: stairs, stairs: {tread: 0.2, rise: 0.1, count: 3, rise: "
                    "0.3}}\n")
                .find("key 'world.stairs.rise' appears twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "perturbations: [{body: torso, start: 1, start: 2, duration: 0.1}]\n")
                .find("key 'perturbations[0].start' appears twice"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "contact: {stiffness: 1.0e6}\nsolver: {substep: 1.0e-4}\n"), "accepted");
}

TEST(Scenario, RefusesNegativeTread) {
  const std::string e =
      ErrorOf("name: t\nduration: 1\nworld: {ground: stairs, stairs: {tread: -0.15, rise: 0.35, count: 3}}\n");
  EXPECT_EQ(e, "test.yaml: world.stairs.tread: expected a finite number in [0.05, 2], got -0.15");
}

TEST(Scenario, RefusesMissingFields) {
  EXPECT_EQ(ErrorOf("name: t\nworld: {ground: flat}\n"),
            "test.yaml: duration: expected a number (required field is missing)");
  EXPECT_EQ(ErrorOf("name: t\nduration: 1\nworld: {ground: stairs, stairs: {tread: 0.15, count: 3}}\n"),
            "test.yaml: world.stairs.rise: expected a number (required field is missing)");
}

TEST(Scenario, RefusesBadValues) {
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "robot: {joints: {l_knee: 3.0}}\n")
                .find("robot.joints.l_knee: expected a finite number in [0, 2.65], got 3.0"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "robot: {joints: {l_kneee: 0.3}}\n").find("unknown joint 'l_kneee'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: t\nduration: 1\nworld: {ground: moon}\n")
                .find("world.ground: expected 'flat' or 'stairs', got 'moon'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "perturbations: [{body: nose, start: 1, duration: 0.1}]\n")
                .find("perturbations[0].body: expected a moving link of the URDF, got 'nose'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "solver: {substep: 3.0e-4}\n").find("a divisor of the 1 ms"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: [unclosed\n").find("not valid YAML"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("empty"), std::string::npos);
}

TEST(Scenario, APushByMagnitudeAndHeadingIsAHorizontalForce) {
  const Scenario s = ParseScenario(
      std::string(kMinimal) +
          "perturbations: [{body: pelvis, start: 1, duration: 0.1, force_magnitude: 150, force_heading: 90},\n"
          "                {body: pelvis, start: 2, duration: 0.1, force: [1, 2, 3]}]\n",
      "test.yaml", Robot());
  ASSERT_EQ(s.plant.perturbations.size(), 2u);
  EXPECT_NEAR(s.plant.perturbations[0].wrench.tail<3>().x(), 0, 1e-12);
  EXPECT_NEAR(s.plant.perturbations[0].wrench.tail<3>().y(), 150, 1e-12);
  EXPECT_EQ(s.plant.perturbations[0].wrench.tail<3>().z(), 0);
  EXPECT_EQ(s.plant.perturbations[1].wrench.tail<3>(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "perturbations: [{body: pelvis, start: 1, duration: 0.1, force: [1, 0, 0], "
                                            "force_magnitude: 150, force_heading: 0}]\n")
                .find("perturbations[0].force: expected either force or force_magnitude and force_heading, got both"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) +
                    "perturbations: [{body: pelvis, start: 1, duration: 0.1, force_magnitude: 150}]\n")
                .find("force_heading"),
            std::string::npos);
}

TEST(Scenario, ModelMismatchScalesMassesAndMovesFootContacts) {
  const Scenario s = ParseScenario(
      std::string(kMinimal) +
          "model_mismatch: [{link: torso, mass_scale: 1.1}, {link: l_foot, contact_offset: [-0.005, 0, 0]},\n"
          "                 {link: r_foot, mass_scale: 0.9, contact_offset: [0, 0.005, 0]}]\n",
      "test.yaml", Robot());
  ASSERT_EQ(s.plant.mass_scale.size(), 2u);  // a contact offset alone scales no mass
  EXPECT_EQ(s.plant.mass_scale[0].link, "torso");
  EXPECT_EQ(s.plant.mass_scale[1].link, "r_foot");
  EXPECT_EQ(s.plant.contact_offset[0], Eigen::Vector3d(-0.005, 0, 0));
  EXPECT_EQ(s.plant.contact_offset[1], Eigen::Vector3d(0, 0.005, 0));
  EXPECT_NE(
      ErrorOf(std::string(kMinimal) + "model_mismatch: [{link: torso, contact_offset: [0, 0, 0.01]}]\n")
          .find("model_mismatch[0].contact_offset: expected a foot link (contact points are on the feet), got 'torso'"),
      std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "model_mismatch: [{link: l_foot, contact_offset: [0.1, 0, 0]}]\n")
                .find("expected an offset of at most 0.05 m"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "model_mismatch: [{link: l_foot}]\n").find("mass_scale or contact_offset"),
            std::string::npos);
}

TEST(Scenario, MissingFileIsAClearError) {
  try {
    LoadScenario("/nonexistent/x.yaml", Robot());
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/x.yaml: cannot read the scenario file");
  }
}

}  // namespace
}  // namespace toehold::services

namespace toehold::services {
namespace {

TEST(Scenario, WalkingSectionIsReadAndChecked) {
  const std::string stairs =
      "name: t\nduration: 5\nworld: {ground: stairs, stairs: {tread: 0.15, rise: 0.35, count: 4}}\n";
  const Scenario s =
      ParseScenario(stairs + "walking: {steps: 4, start_time: 1.5, swing_time: 0.5}\n", "t.yaml", Robot());
  EXPECT_TRUE(s.walking.stairs);
  EXPECT_EQ(s.walking.steps, 4);
  EXPECT_DOUBLE_EQ(s.walking.swing_time, 0.5);
  EXPECT_DOUBLE_EQ(s.start_time, 1.5);
  EXPECT_DOUBLE_EQ(s.walking.stairs_geometry.rise, 0.35);
  EXPECT_LT(ParseScenario(kMinimal, "t.yaml", Robot()).start_time, 0) << "no walking section: no start command";
  EXPECT_FALSE(s.walking.step_timing) << "step timing is off unless asked for";
  const Scenario timed =
      ParseScenario(stairs +
                        "walking: {steps: 4, start_time: 1.5, step_timing: true, step_timing_rate_max: 1.3, "
                        "step_timing_wait_lag: 0.02}\n",
                    "t.yaml", Robot());
  EXPECT_TRUE(timed.walking.step_timing);
  EXPECT_DOUBLE_EQ(timed.walking.step_timing_rate_max, 1.3);
  EXPECT_DOUBLE_EQ(timed.walking.step_timing_rate_min, 0.3);
  EXPECT_DOUBLE_EQ(timed.walking.step_timing_wait_lag, 0.02);
  EXPECT_NE(ErrorOf(stairs + "walking: {steps: 2, start_time: 1, step_timing_wait_lag: -0.01}\n")
                .find("walking.step_timing_wait_lag: expected a finite number in [0, 0.1]"),
            std::string::npos);
  EXPECT_NE(ErrorOf(stairs + "walking: {steps: 2, start_time: 1, step_timing_rate_min: 1.5}\n")
                .find("walking.step_timing_rate_min: expected a finite number in [0.1, 1]"),
            std::string::npos);
  // Each refusal names the key and what was expected.
  EXPECT_NE(ErrorOf(stairs + "walking: {steps: 5, start_time: 1}\n")
                .find("walking.steps: expected at most world.stairs.count (4), got 5"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(stairs + "walking: {steps: 2, start_time: 6}\n").find("walking.start_time: expected less than duration"),
      std::string::npos);
  EXPECT_NE(ErrorOf(stairs + "walking: {steps: 2}\n")
                .find("walking.start_time: expected a number (required field is missing)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(stairs + "walking: {steps: 2, start_time: 1, step_length: 0.2}\n")
                .find("walking.step_length: expected no step_length on stairs"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(stairs + "walking: {steps: 2, start_time: 1, swing: 0.4}\n").find("walking.swing: expected no such key"),
      std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "walking: {steps: 2, start_time: 0.5, swing_time: -1}\n")
                .find("walking.swing_time: expected a finite number in [0.1, 5]"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "walking: {steps: 2, start_time: 0.5, step_length: -0.2}\n"),
            "test.yaml: walking.step_length: expected a forward step, 0 to 0.6 m (walking backward is not supported: "
            "toe-off, pseudo-CMP and touchdown ICP are planned for forward steps), got -0.2");
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "walking: {steps: 2, start_time: 0.5, step_length: -0.8}\n")
                .find("walking.step_length: expected a forward step, 0 to 0.6 m"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "contact: {non_foot: ghost}\n")
                .find("contact.non_foot: expected 'collide' or 'detect', got 'ghost'"),
            std::string::npos);
}

}  // namespace
}  // namespace toehold::services

namespace toehold::services {
namespace {

std::string PlanError(const std::string& yaml) {
  try {
    ParseFootstepPlan(yaml, "plan.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(FootstepPlan, ReadsAlternatingStepsAndRefusesMalformedOnes) {
  const FootstepPlan p = ParseFootstepPlan(
      "swing_time: 0.5\nfootsteps:\n  - {side: left, position: [0.2, 0.1, 0]}\n  - {side: right, position: [0.4, -0.1, "
      "0], yaw: 0.2}\n",
      "plan.yaml");
  ASSERT_EQ(p.steps.size(), 2u);
  EXPECT_EQ(p.steps[0].foot, 0);
  EXPECT_EQ(p.steps[1].foot, 1);
  EXPECT_DOUBLE_EQ(p.steps[1].yaw, 0.2);
  EXPECT_DOUBLE_EQ(p.steps[1].sole.x(), 0.4);
  EXPECT_DOUBLE_EQ(p.swing_time, 0.5);
  EXPECT_NE(PlanError("footsteps: []\n").find("footsteps: expected a list of 1 to 32 footsteps"), std::string::npos);
  EXPECT_NE(
      PlanError("footsteps:\n  - {side: left, position: [0, 0.1, 0]}\n  - {side: left, position: [0.2, 0.1, 0]}\n")
          .find("footsteps[1].side: expected the other foot than the step before, got 'left'"),
      std::string::npos);
  EXPECT_NE(PlanError("footsteps:\n  - {side: middle, position: [0, 0, 0]}\n")
                .find("footsteps[0].side: expected 'left' or 'right', got 'middle'"),
            std::string::npos);
  EXPECT_NE(PlanError("footsteps:\n  - {side: left, position: [0, .nan, 0]}\n")
                .find("footsteps[0].position[1]: expected a finite number"),
            std::string::npos);
  EXPECT_NE(PlanError("footsteps:\n  - {side: left, position: [0, 0.1, 0], pitch: 1}\n")
                .find("footsteps[0].pitch: expected no such key"),
            std::string::npos);
  EXPECT_NE(PlanError("swing_time: 9\nfootsteps:\n  - {side: left, position: [0, 0.1, 0]}\n")
                .find("swing_time: expected a finite number in [0, 5]"),
            std::string::npos);
}

}  // namespace
}  // namespace toehold::services

namespace toehold::services {
namespace {

// `duration: auto` runs the walk to its end: the planner's footsteps, each a
// transfer and a swing at their nominal times, then kSettleAfterWalk.
TEST(Scenario, AutoDurationRunsTheWalkToItsEnd) {
  // stairs_paper: 10 stairs and two closing footsteps, each a 0.25 s
  // transfer and a swing lifting the foot two 0.35 m rises at 1.3 m/s
  // (swing_lift_speed_max): 0.70 / 1.3 = 0.538 s, longer than the 0.45 s
  // swing_time and than 2 x 0.15 m at 1.12 m/s.
  const double step = 0.25 + 0.70 / 1.3;
  const Scenario paper = LoadScenario(ScenarioPath("stairs_paper"), Robot());
  EXPECT_NEAR(paper.walk_end, 1.72 + 12 * step, 1e-9);
  EXPECT_NEAR(paper.duration, paper.walk_end + kSettleAfterWalk, 1e-9);
  EXPECT_EQ(DurationWarning(paper, paper.duration), "");
  // A longer flight runs longer; an explicit duration that ends before the walk does is warned about.
  const Scenario longer =
      LoadScenario(ScenarioPath("stairs_paper"), Robot(), {"world.stairs.count=14", "walking.steps=14"});
  EXPECT_NEAR(longer.walk_end, 1.72 + 16 * step, 1e-9);
  EXPECT_NEAR(longer.duration, longer.walk_end + kSettleAfterWalk, 1e-9);
  const std::string w = DurationWarning(longer, 12.0);
  EXPECT_NE(w.find("the run ends at 12.00 s, before the walk's nominal end at 14.34 s"), std::string::npos) << w;
  EXPECT_NE(w.find("expected a duration of at least 16.34 s"), std::string::npos) << w;
  const Scenario fixed =
      LoadScenario(ScenarioPath("stairs_paper"), Robot(), {"world.stairs.count=14", "walking.steps=14", "duration=12"});
  EXPECT_DOUBLE_EQ(fixed.duration, 12.0);
  EXPECT_NE(DurationWarning(fixed, fixed.duration), "");
  // Flat ground: 10 steps of 0.25 m, a 0.3 s transfer and a 0.45 s swing each (2 x 0.25 m at 1.12 m/s is 0.446 s).
  const Scenario flat = LoadScenario(ScenarioPath("walk_flat"), Robot());
  EXPECT_NEAR(flat.walk_end, 1.72 + 10 * (0.3 + 0.45), 1e-9);
  // No walk to run to its end.
  EXPECT_EQ(ErrorOf("name: t\nduration: auto\nworld: {ground: flat}\n"),
            "test.yaml: duration: expected a number ('auto' runs a walk to its end: walking.steps > 0, a start_time), "
            "got 'auto'");
  EXPECT_NE(ErrorOf("name: t\nduration: soon\nworld: {ground: flat}\n").find("duration: expected a number"),
            std::string::npos);
}

}  // namespace
}  // namespace toehold::services
