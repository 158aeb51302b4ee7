// Fig. 4's transitions for scripted inputs.
#include "toehold/planner/state_machine.hpp"

#include <gtest/gtest.h>

namespace toehold::planner {
namespace {

TEST(WalkingStateMachine, StartWalksAlternatingFeetAndHaltsAfterTheLastStep) {
  WalkingStateMachine sm(3, 0.45, 0.05);
  EXPECT_FALSE(sm.Step({}));
  EXPECT_EQ(sm.state(), WalkingState::kHalt);
  EXPECT_TRUE(sm.Step({.start = true}));
  EXPECT_EQ(sm.state(), WalkingState::kTransfer);
  for (int step = 0; step < 3; ++step) {
    // Not enough orbital energy yet: stay in transfer.
    EXPECT_FALSE(sm.Step({.orbital_energy = 0.01}));
    EXPECT_EQ(sm.state(), WalkingState::kTransfer);
    const int foot = sm.swing_foot();
    EXPECT_TRUE(sm.Step({.orbital_energy = 0.06}));
    EXPECT_EQ(sm.state(), WalkingState::kSingleSupport);
    EXPECT_FALSE(sm.Step({.swing_elapsed = 0.2}));
    // The swing ends on time (or early at touchdown, every other step).
    const bool early = step % 2 == 1;
    EXPECT_TRUE(sm.Step({.swing_elapsed = early ? 0.3 : 0.45, .swing_touchdown = early}));
    EXPECT_EQ(sm.state(), WalkingState::kTransfer);
    EXPECT_EQ(sm.steps_completed(), step + 1);
    EXPECT_NE(sm.swing_foot(), foot) << "feet alternate";
  }
  // All steps done: transfer returns to halt, and start does nothing more.
  EXPECT_TRUE(sm.Step({}));
  EXPECT_EQ(sm.state(), WalkingState::kHalt);
  EXPECT_FALSE(sm.Step({.start = true}));
}

TEST(WalkingStateMachine, StopInTransferHaltsAndStopInSingleSupportFinishesTheStep) {
  WalkingStateMachine sm(10, 0.45, 0.05);
  sm.Step({.start = true});
  EXPECT_TRUE(sm.Step({.stop = true, .orbital_energy = 1.0}));
  EXPECT_EQ(sm.state(), WalkingState::kHalt) << "stop wins over a transition to single support";
  sm.Step({.start = true});
  sm.Step({.orbital_energy = 1.0});
  ASSERT_EQ(sm.state(), WalkingState::kSingleSupport);
  EXPECT_FALSE(sm.Step({.stop = true, .swing_elapsed = 0.1}));
  EXPECT_EQ(sm.state(), WalkingState::kSingleSupport) << "the step in progress finishes";
  EXPECT_TRUE(sm.Step({.swing_elapsed = 0.45}));
  EXPECT_EQ(sm.state(), WalkingState::kTransfer);
  EXPECT_TRUE(sm.Step({}));
  EXPECT_EQ(sm.state(), WalkingState::kHalt) << "the stop takes effect in the next transfer";
  EXPECT_EQ(sm.steps_completed(), 1);
}

TEST(WalkingStateMachine, ACoMAlreadyPastThePivotPassesWhateverItsOrbitalEnergy) {
  // A slow first transfer lets the CoM come to rest ahead of the pivot,
  // under an ICP stopped at the single-support waypoint: (31) is negative
  // there (-g h s^2 / 2 at rest), yet the pendulum falls forward. Gated on
  // the energy alone, the transfer waited forever (0.15 m flat steps, 0.6 s swing).
  WalkingStateMachine sm(2, 0.6, 0.005);
  sm.Step({.start = true});
  for (int tick = 0; tick < 1000; ++tick) EXPECT_FALSE(sm.Step({.orbital_energy = -0.02}));
  EXPECT_EQ(sm.state(), WalkingState::kTransfer) << "behind the pivot, too little energy: it waits";
  EXPECT_FALSE(sm.Step({.orbital_energy = -0.02, .past_pivot = true, .stance_loaded = false}))
      << "past the pivot, but the stance foot carries nothing";
  EXPECT_TRUE(sm.Step({.orbital_energy = -0.02, .past_pivot = true}));
  EXPECT_EQ(sm.state(), WalkingState::kSingleSupport);
}

}  // namespace

TEST(WalkingStateMachine, SingleSupportWaitsForTheIcpAndAFallEndsTheWalk) {
  WalkingStateMachine sm(10, 0.45, 0.05);
  sm.Step({.start = true});
  EXPECT_FALSE(sm.Step({.orbital_energy = 1.0, .icp_converged = false}));
  EXPECT_EQ(sm.state(), WalkingState::kTransfer) << "enough energy, but the ICP is off its reference";
  EXPECT_TRUE(sm.Step({.orbital_energy = 1.0}));
  ASSERT_EQ(sm.state(), WalkingState::kSingleSupport);
  EXPECT_TRUE(sm.Step({.swing_elapsed = 0.1, .fallen = true}));
  EXPECT_EQ(sm.state(), WalkingState::kFallen) << "a fall ends the step in progress";
  EXPECT_TRUE(sm.fallen());
  EXPECT_EQ(sm.steps_completed(), 0) << "the step in progress is not counted";
  EXPECT_FALSE(sm.Step({.start = true}));
  EXPECT_EQ(sm.state(), WalkingState::kFallen) << "no start after a fall";
}

}  // namespace toehold::planner
