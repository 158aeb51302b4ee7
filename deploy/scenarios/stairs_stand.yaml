# Standing in front of the paper's stairs (tread 15 cm, rise 35 cm): the
# plant benchmark and plant tests use it; walking comes with the planner.
name: stairs_stand
description: Stand 20 cm before the first riser of the paper's staircase.
duration: 2.0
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
solver:
  quickstep_iterations: 20
  substep: 1.0e-4
robot:
  pelvis_position: [0.0, 0.0, auto]
  joints:
    l_hip_pitch: -0.2
    l_knee: 0.4
    l_ankle_pitch: -0.2
    r_hip_pitch: -0.2
    r_knee: 0.4
    r_ankle_pitch: -0.2
