# walk_flat, pushed: 150 N at the pelvis for 0.1 s in four single supports (each
# starting 0.03 s into the swing): forward, sideways toward the stance foot, backward,
# sideways toward the swing foot. The planner steps where the ICP says.
name: walk_push
description: walk_flat pushed at the pelvis in four single supports, 150 N for 0.1 s forward, sideways toward the stance foot, backward, sideways toward the swing foot; ICP-based step adjustment recovers.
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
perturbations:
  - {body: pelvis, start: 2.52, duration: 0.1, force: [150, 0, 0]}    # 2nd step, the right foot standing
  - {body: pelvis, start: 3.70, duration: 0.1, force: [0, 150, 0]}    # 4th, toward the swing (left) foot
  - {body: pelvis, start: 4.89, duration: 0.1, force: [-150, 0, 0]}   # 6th
  - {body: pelvis, start: 6.07, duration: 0.1, force: [0, -150, 0]}   # 8th, toward the stance (right) foot
