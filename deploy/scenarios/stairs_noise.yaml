# The paper's stair climb (stairs_paper, everything else the same) with
# sensor noise, the estimator in the loop (issue 15): seeded white Gaussian
# noise (the run stays deterministic) of realistic size on the sensors the
# estimator uses, its own noisy test values: encoders 2e-4 rad and
# 0.02 rad/s, IMU orientation 1e-3 rad, gyro 5e-3 rad/s, accelerometer
# 0.05 m/s^2, foot contact forces 2 N. The paper's controller "was tested
# without sensor noise" (its section VII).
name: stairs_noise
description: The paper's stair climb with realistic sensor noise; start command at 1.72 s.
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
sensors:
  seed: 1
  joint_position: {stddev: 2.0e-4}          # rad
  joint_velocity: {stddev: 0.02}            # rad/s
  imu_orientation: {stddev: 1.0e-3}         # rad
  imu_angular_velocity: {stddev: 5.0e-3}    # rad/s
  imu_linear_acceleration: {stddev: 0.05}   # m/s^2
  foot_force: {stddev: 2.0}                 # N, per contact point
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
