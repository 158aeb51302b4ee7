// The paper's Fig. 4 state machine, as logic only: halt <-> transfer by the
// operator's start / stop; transfer -> single support once the orbital
// energy of the height trajectory's polynomial part exceeds a limit (or
// the CoM is already past the pivot, moving on);
// single support -> transfer when the swing trajectory has finished or the
// swing foot touched down early. After the last planned step the robot
// goes back to halt from transfer. A detected fall ends the walk from any
// state in `fallen`, which nothing leaves (no start is taken after it): the
// controller damps the joints rather than balance a robot that is down.
#pragma once

namespace toehold::planner {

enum class WalkingState { kHalt, kTransfer, kSingleSupport, kFallen };
enum class FootConstraint { kFree, kFlat, kToeLine };

struct TickInput {
  bool start = false, stop = false;  // operator commands this tick
  double orbital_energy = 0;         // of the upcoming polynomial part (31)
  // The next step passes over the stance toe (it lands ahead of it), so the
  // CoM needs the orbital energy to get there; a step that ends the walk
  // beside the stance foot (a climb's closing step) does not.
  bool passes_stance_toe = true;
  // The CoM is already ahead of the pivot and not moving back: it has passed
  // it, whatever (31) says (a CoM at rest ahead of the pivot has negative
  // orbital energy, yet an inverted pendulum there falls forward).
  bool past_pivot = false;
  double swing_elapsed = 0;      // s since lift-off
  bool swing_touchdown = false;  // swing foot contact detected
  bool stance_loaded = true;     // the foot that will stand alone is in contact
  bool icp_converged = true;     // the ICP is close enough to its reference to stand on one foot
  bool fallen = false;           // a fall was detected: walking ends
};

class WalkingStateMachine {
 public:
  WalkingStateMachine(int steps_planned, double swing_time, double orbital_energy_limit, int first_swing_foot = 1)
      : steps_planned_(steps_planned),
        swing_time_(swing_time),
        energy_limit_(orbital_energy_limit),
        swing_foot_(first_swing_foot) {}

  // Advances one tick; returns true when the state changed.
  bool Step(const TickInput& in);
  // A planner taking over a robot in single support: the walk begins in the
  // step it finds in progress (Planner::TakeOverMidWalk).
  void TakeOverInSingleSupport() { state_ = WalkingState::kSingleSupport; }
  WalkingState state() const { return state_; }
  // Foot that swings next (in transfer) or swings now (single support): 0 left, 1 right.
  int swing_foot() const { return swing_foot_; }
  int steps_completed() const { return steps_completed_; }
  int steps_planned() const { return steps_planned_; }
  bool stop_requested() const { return stop_requested_; }
  bool fallen() const { return fallen_; }

 private:
  WalkingState state_ = WalkingState::kHalt;
  int steps_planned_;
  double swing_time_, energy_limit_;
  int swing_foot_;  // the right foot steps first by default
  int steps_completed_ = 0;
  bool stop_requested_ = false;
  bool fallen_ = false;
};

}  // namespace toehold::planner
