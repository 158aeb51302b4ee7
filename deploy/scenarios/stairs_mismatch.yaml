# The paper's stair climb with a plant that is not the controller's model
# (issue 15): the torso 10 % heavier and both thighs 10 % lighter than the
# URDF says, and each foot's four contact points 5 mm off where the
# controller and estimator think they are (the left foot's 5 mm back, the
# right's 5 mm inward). Everything else is stairs_paper, but for one line:
# walking.step_timing (the planner's step timing from the ICP).
# Why: on the left foot's toes the real CoP is 5 mm behind where the
# controller puts it, with no sagittal room to move it, and single support
# starts with the ICP only 1-2 cm ahead of the toes, so the ICP runs ahead
# of its reference (10 mm by the swing's end). Without step timing the
# step then lands on time with the ICP past the new toes, the trailing
# foot unloads at once, its knee straightens into its stop (12 rad/s) and
# the robot falls in the third footstep (toehold-sim, 2026-12-24: two
# footsteps landed; an integral on the ICP and height errors, k 4-10 /s^2
# and 100-400 /s^3, did not help). With it, the swing comes sooner by what
# the ICP has gained (and an ICP ahead passes the transfer's gate), and the
# climb lands all twelve footsteps, outside the paper's bounds: touchdown
# 6.7 mm, ICP at the switch 4.4 mm, the true CoM 15 mm off z_d (the plant's
# CoM is 14 mm above the model's), on every solver seed 1-5 (6.2-7.4 /
# 3.8-4.9 mm); on seeds 2-5 the head dips into the stairs for 0.25 s in the
# third footstep (the pelvis pitched forward), which with every link
# colliding would be a blow. It is off in the other scenarios: stairs_paper
# keeps its bounds with it (1.92 / 2.10 mm), but the collide map's 20/25
# staircase falls with it (30/30 climbs since the step also waits for an
# ICP far behind, 2026-12-25).
name: stairs_mismatch
description: "stairs_paper with the plant off the controller's model (torso +10 %, thighs -10 %, foot contact points 5 mm off)"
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
  step_timing: true           # an ICP ahead of its reference on a toe line brings the touchdown sooner
model_mismatch:
  - {link: torso, mass_scale: 1.1}
  - {link: l_thigh, mass_scale: 0.9}
  - {link: r_thigh, mass_scale: 0.9}
  - {link: l_foot, contact_offset: [-0.005, 0, 0]}
  - {link: r_foot, contact_offset: [0, 0.005, 0]}
