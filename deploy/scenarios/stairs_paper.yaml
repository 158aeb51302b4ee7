# The paper's stair climb (section VI): 10 steps up stairs with a 15 cm
# tread and a 35 cm rise, swing time 0.45 s. The robot starts 20 cm before
# the first riser with errors in CoM height, ICP and pelvis orientation
# (as `stand`), settles, and gets the start command at t = 1.72 s. Stance on
# a stair is on the toes only (FOOT_TOE_LINE), the toes 2 cm past the nosing.
# The paper's ground model (its section VI-A): the ground pushes on the
# foot contact points only (contact.non_foot: detect); every other link that
# enters the stairs is measured and reported (with this URDF's proportions
# the leading shin meets the next riser: deploy/analysis/stair_clearance.py).
name: stairs_paper
description: Climb 10 stairs (tread 15 cm, rise 35 cm, swing 0.45 s); start command at 1.72 s.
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
