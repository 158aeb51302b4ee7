#include "toehold/planner/state_machine.hpp"

namespace toehold::planner {

bool WalkingStateMachine::Step(const TickInput& in) {
  const WalkingState before = state_;
  if (in.stop) stop_requested_ = true;
  if (in.fallen || fallen_) {
    fallen_ = true;
    state_ = WalkingState::kFallen;
    return state_ != before;
  }
  switch (state_) {
    case WalkingState::kHalt:
      if (in.start && steps_completed_ < steps_planned_) {
        stop_requested_ = false;
        state_ = WalkingState::kTransfer;
      }
      break;
    case WalkingState::kTransfer:
      // Stop (or nothing left to step): back to halt, both feet down.
      if (stop_requested_ || steps_completed_ >= steps_planned_) {
        state_ = WalkingState::kHalt;
        stop_requested_ = false;
      } else if ((in.orbital_energy > energy_limit_ || in.past_pivot || !in.passes_stance_toe) && in.stance_loaded &&
                 in.icp_converged) {
        // Enough momentum to pass over the stance toe (or past it already),
        // that foot carries load, and the ICP is where single support can
        // continue it from.
        state_ = WalkingState::kSingleSupport;
      }
      break;
    case WalkingState::kFallen:
      break;  // not reached: a fall returns above
    case WalkingState::kSingleSupport:
      // A step in progress always finishes; a stop takes effect in the next transfer.
      if (in.swing_touchdown || in.swing_elapsed >= swing_time_) {
        ++steps_completed_;
        swing_foot_ = 1 - swing_foot_;
        state_ = WalkingState::kTransfer;
      }
      break;
  }
  return state_ != before;
}

}  // namespace toehold::planner
