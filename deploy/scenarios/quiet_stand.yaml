# Standing on flat ground, at rest and without initial errors: the plant's
# tests drive it with a joint-space stand-in controller.
name: quiet_stand
description: Stand on flat ground from rest, feet flat, knees slightly bent.
duration: 5.0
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
