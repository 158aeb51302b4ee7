# The paper's stair climb pushed (issue 15 item 2): 80 N at the pelvis for
# 0.1 s in four toe-line single supports, each 0.03 s after its lift-off:
# forward (3rd footstep), sideways toward the swing foot (5th), backward
# (7th), sideways toward the stance foot (9th). Everything else is
# stairs_paper, but for one line: walking.step_timing (the planner's step
# timing from the ICP). Why: a toe-line stance has no room for the CoP
# along the walk, so a push along it leaves the ICP ahead of or behind its
# reference, and only the CMP offset (the body's angular momentum) can take
# it back. Pushed forward the ICP runs ahead and the step comes sooner;
# pushed back, the CMP offset alone brings the ICP back by the swing's end
# but the angular momentum it builds (11 N m s) pitches the pelvis back
# until the trailing hip reaches its extension stop (0.6 rad at 7 rad/s) in
# the next transfer, and the robot falls: with step timing the step waits
# for an ICP more than 6 mm behind its reference (walking.step_timing_wait_lag)
# until it has caught up. Sideways the step-adjustment moves the footstep.
name: stairs_push
description: "stairs_paper pushed at the pelvis in four toe-line single supports, 80 N for 0.1 s forward, toward the swing foot, backward, toward the stance foot; the planner's step timing takes them"
duration: auto                # the walk to its end, then 2 s standing (Scenario::walk_end)
world:
  ground: stairs
  stairs:
    tread: 0.15
    rise: 0.35
    count: 10
    start_x: 0.20
    width: 1.5
contact:
  stiffness: 1.0e6
  damping: 7.1e3
  friction: 1.0
  non_foot: detect            # the paper's ground model (its section VI-A): forces at the foot contact points only
solver:
  quickstep_iterations: 20
  substep: 1.0e-4
robot:
  pelvis_position: [0.0, 0.0, auto]
  pelvis_rpy: [0.02, 0.04, 0.0]
  pelvis_velocity: [0.03, 0.02, 0.0]
  joints:
    spine_pitch: 0.15
    l_hip_pitch: -0.2
    l_knee: 0.4
    l_ankle_pitch: -0.24
    l_ankle_roll: -0.02
    r_hip_pitch: -0.2
    r_knee: 0.4
    r_ankle_pitch: -0.24
    r_ankle_roll: -0.02
    l_elbow: -0.3
    r_elbow: -0.3
walking:
  steps: 10
  start_time: 1.72            # s: the operator's start command (paper)
  swing_time: 0.45            # s (paper), the shortest swing
  swing_speed_max: 1.12       # m/s, mean horizontal swing-foot speed: longer strides swing longer
  transfer_time: 0.25         # s, nominal ICP move in transfer
  height_profile: pitch_line  # z_d on the line through the toes (slope rise / tread), com_height above it
  com_height: 0.90            # m above the toe line (trailing knee almost stretched at lift-off)
  orbital_energy_limit: 0.002
  icp_gate_along: 0.004       # m: single support only with the ICP this close to its reference
  icp_gate_across: 0.004
  icp_gate_wait: 0.2          # s: transfer holds at most this long past its nominal ICP move for the gate
  pcmp_back: 0.0              # toes only: the base of support is the toe line
  pcmp_back_flat: 0.04        # the first step's stance foot stands flat on the ground
  swing_clearance: 0.04       # m above the target step
  swing_waypoint_back: 0.06   # m: the waypoint keeps the toes behind the target's nosing
  swing_pitch: 0.5            # rad, toes down: the foot lands heel up (the ankle cannot dorsiflex below the bent knee)
  trailing_pitch: 0.8         # rad, toes down: the heel rises as the trailing leg stretches
  toe_margin: 0.02            # m past the nosing
  close_at_top: true          # the climb ends with both feet flat on the top landing (two closing footsteps)
  step_timing: true           # the single support's phase follows the ICP: sooner when ahead, waits when far behind
perturbations:
  - {body: pelvis, start: 3.486, duration: 0.1, force: [80, 0, 0]}    # 3rd footstep, the left foot standing
  - {body: pelvis, start: 4.863, duration: 0.1, force: [0, -80, 0]}   # 5th, toward the swing (right) foot
  - {body: pelvis, start: 6.314, duration: 0.1, force: [-80, 0, 0]}   # 7th
  - {body: pelvis, start: 8.106, duration: 0.1, force: [0, 80, 0]}    # 9th, toward the stance (left) foot
