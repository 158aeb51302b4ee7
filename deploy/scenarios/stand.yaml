# Standing on flat ground on slightly bent knees.
name: stand
description: Stand on flat ground, feet flat and parallel, knees slightly bent.
duration: 5.0
world:
  ground: flat
contact:
  stiffness: 1.0e6      # N/m per contact point (NOTES-ODE: 0.2 mm penetration standing)
  damping: 7.1e3        # N s/m, near-critical for a quarter of the robot on two points
  friction: 1.0
solver:
  quickstep_iterations: 20
  substep: 1.0e-4       # s, the paper's step; 10 per 1 ms tick
robot:
  pelvis_position: [0.0, 0.0, auto]   # auto: soles on the ground
  pelvis_rpy: [0.0, 0.0, 0.0]
  joints:
    l_hip_pitch: -0.2
    l_knee: 0.4
    l_ankle_pitch: -0.2
    r_hip_pitch: -0.2
    r_knee: 0.4
    r_ankle_pitch: -0.2
    l_elbow: -0.3
    r_elbow: -0.3
