# Standing on flat ground, started like the paper's run: errors in CoM
# height (the planner wants the CoM 1.05 m above the soles, it starts 6 cm
# higher), in the ICP (the trunk leans forward and the robot moves: about
# 5 cm) and in pelvis orientation (pitched and rolled; the ankles keep the
# feet flat so they land without sliding).
name: stand
description: Stand on flat ground and settle from initial CoM-height, ICP and pelvis-orientation errors.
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
  pelvis_position: [0.0, 0.0, auto]   # auto: lowest contact point on the ground
  pelvis_rpy: [0.02, 0.04, 0.0]       # rad: pelvis orientation error
  pelvis_velocity: [0.03, 0.02, 0.0]  # m/s
  joints:
    spine_pitch: 0.15                  # trunk leans forward: CoM ahead of the support centre
    l_hip_pitch: -0.2
    l_knee: 0.4
    l_ankle_pitch: -0.24               # -0.2 - pelvis pitch: soles flat
    l_ankle_roll: -0.02                # - pelvis roll
    r_hip_pitch: -0.2
    r_knee: 0.4
    r_ankle_pitch: -0.24
    r_ankle_roll: -0.02
    l_elbow: -0.3
    r_elbow: -0.3
