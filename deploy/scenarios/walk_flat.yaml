# Ten steps on flat ground: settle from the same initial errors as `stand`,
# then the operator's start command at t = 1.72 s (as in the paper's run).
# Feet stay flat in stance; the swing foot lifts 6 cm.
name: walk_flat
description: Ten steps of 25 cm on flat ground after settling; start command at 1.72 s.
duration: auto                # the walk to its end, then 2 s standing (Scenario::walk_end)
world:
  ground: flat
contact:
  stiffness: 1.0e6
  damping: 7.1e3
  friction: 1.0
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
  start_time: 1.72        # s: the operator's start command
  step_length: 0.25       # m
  swing_time: 0.45        # s, the shortest swing
  swing_speed_max: 1.12   # m/s, mean horizontal swing-foot speed: longer steps swing longer
  transfer_time: 0.3      # s
  com_height: 1.05        # m above the stance toe (flat: the halt height)
  pcmp_back_flat: 0.04    # m: nominal pseudo-CMP behind the stance toe line
  orbital_energy_limit: 0.015  # m^4/s^2: transfer -> single support
  swing_clearance: 0.06   # m
