# Standing on flat ground while pushed at the pelvis: 100 N and 200 N for
# 0.1 s, forward and sideways, each after the robot settled from the last.
name: push_stand
description: Stand and recover from pelvis pushes of 100 N and 200 N for 0.1 s, front and side.
duration: 9.0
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
  joints:
    l_hip_pitch: -0.2
    l_knee: 0.4
    l_ankle_pitch: -0.2
    r_hip_pitch: -0.2
    r_knee: 0.4
    r_ankle_pitch: -0.2
    l_elbow: -0.3
    r_elbow: -0.3
perturbations:
  - {body: pelvis, start: 2.0, duration: 0.1, force: [100, 0, 0]}
  - {body: pelvis, start: 3.5, duration: 0.1, force: [0, 100, 0]}
  - {body: pelvis, start: 5.0, duration: 0.1, force: [200, 0, 0]}
  - {body: pelvis, start: 6.5, duration: 0.1, force: [0, 200, 0]}
