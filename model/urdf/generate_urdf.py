#!/usr/bin/python3
"""Writes toehold.urdf: the paper's 26-DoF, 100.51 kg humanoid.

The URDF is generated so that every number has one source (this file) and
one reason (the comments). Run it after a change and commit both:
    model/urdf/generate_urdf.py > model/urdf/toehold.urdf

Frames: x forward, y left, z up; at q = 0 the robot stands straight with the
arms hanging. Joint signs (right-hand rule about the axis):
  hip/knee/ankle pitch and elbow about +y: positive moves the distal link
  backwards (knee flexion +, hip flexion -, ankle plantar-flexion/toes down +,
  elbow flexion -); rolls about +x, yaws about +z.

Proportions (human-like, 1.8 m class): pelvis 1.08 m above the soles when
straight, thigh and shin 0.45 m each, ankle 0.08 m above the sole, foot 0.22 m
(toes 0.15 m ahead of the ankle so a toes-only stance on a 15 cm tread keeps the
ankle over the step), step width 0.20 m. With a 35 cm rise and a 15 cm tread
the leading hip flexes to about -1.4 rad at the end of transfer; the trailing
leg is nearly straight then.

Knee flexion to 2.65 rad (152 deg, a human's passive range): the swing leg
that lifts its toes over a 35 cm riser onto a 15 cm tread folds tightest in
mid-swing, 2.46 rad with the CoM 0.90 m above the toe line
(deploy/analysis/stair_reach.py --hip-below-com 0.19); with the earlier
2.45 rad stop the knee sat on it and the second step's foot landed late and
bounced (stairs_paper fell at step 3), at 2.65 rad it peaks at 2.64 and lands
2.5 mm from its target. A robot built for steep stairs has this range.

Effort limits: stepping up 35 cm on one leg carries 100.51 kg * 9.81 m/s^2 =
986 N through the stance leg; with the CoM up to 0.3 m in front of a bent knee
that is 300 N m static, and the paper's 0.45 s swing adds about as much again,
hence 500 N m at hip pitch and knee. On the toes the whole weight acts 0.15 m
ahead of the ankle (148 N m static), hence 300 N m at ankle pitch. Velocity
limits (12 rad/s legs) cover a 0.45 s swing of 1.5 rad with margin.

Collision geometry (<collision>, what the ODE plant collides and
`toehold-bag view` draws; the feet touch the world only at their four
contact points): boxes on pelvis, torso and head at their CoMs; a capsule
along each thigh, shin and upper arm from its joint to the next, 3 cm
shorter than that span with its caps so that neighbouring capsules do not
overlap at a bent joint (thighs 6 cm radius, shins 4.5 cm, arms 4 cm), and
one on each forearm. URDF has no capsule: each is written as the shapes it
is the union of, a <cylinder> and a <sphere> of its radius at each end,
and read back as one capsule (model/src/collision.cpp).
"""
import math
import sys

TOTAL_MASS = 100.51


def box(m, a, b, c):
    return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


def cyl(m, r, h):
    """Solid cylinder along z."""
    t = m * (3 * r * r + h * h) / 12
    return (t, t, m * r * r / 2)


LINKS = []   # (name, mass, com xyz, (ixx, iyy, izz))
COLLISIONS = {}  # link name -> [("box", centre xyz, (a, b, c)) | ("capsule", centre xyz, radius, cylinder length)]
JOINTS = []  # (name, type, parent, child, xyz, axis, lower, upper, effort, velocity)
FRAMES = []  # (name, parent, xyz)


def link(name, m, com, inertia):
    LINKS.append((name, m, com, inertia))


def joint(name, parent, child, xyz, axis, lower, upper, effort, velocity):
    JOINTS.append((name, "revolute", parent, child, xyz, axis, lower, upper, effort, velocity))


def frame(name, parent, xyz):
    FRAMES.append((name, parent, xyz))


def collision_box(name, centre, size):
    COLLISIONS.setdefault(name, []).append(("box", centre, size))


JOINT_CLEARANCE = 0.03  # m a limb capsule (with its caps) is shorter than its joint-to-joint span


def collision_capsule(name, centre, radius, cylinder):
    """A capsule along z: a cylinder of that length, a cap of its radius on each end."""
    COLLISIONS.setdefault(name, []).append(("capsule", centre, radius, cylinder))


def collision_limb(name, span, radius):
    """A capsule on a link hanging along -z from its joint to the next one `span` below, centred on it."""
    collision_capsule(name, (0, 0, -span / 2), radius, max(0.01, span - 2 * radius - JOINT_CLEARANCE))


# Floating base.
link("pelvis", 14.0, (0, 0, 0.0), box(14.0, 0.20, 0.30, 0.18))
collision_box("pelvis", (0, 0, 0.0), (0.20, 0.30, 0.18))
frame("imu", "pelvis", (0.0, 0.0, 0.05))

X = {"ankle": 0.08, "toe": 0.15, "heel": -0.07, "half_width": 0.05}
for side, s in (("l", 1), ("r", -1)):
    joint(f"{side}_hip_yaw", "pelvis", f"{side}_hip_yaw_link", (0, s * 0.10, -0.10), (0, 0, 1), -0.8, 0.8, 150, 12)
    link(f"{side}_hip_yaw_link", 1.5, (0, 0, 0.03), cyl(1.5, 0.05, 0.08))
    # Roll: positive is abduction on the left leg; limits mirror on the right.
    lo, hi = (-0.5, 0.8) if s > 0 else (-0.8, 0.5)
    joint(f"{side}_hip_roll", f"{side}_hip_yaw_link", f"{side}_hip_roll_link", (0, 0, 0), (1, 0, 0), lo, hi, 300, 12)
    link(f"{side}_hip_roll_link", 1.5, (0, 0, -0.02), box(1.5, 0.08, 0.08, 0.08))
    joint(f"{side}_hip_pitch", f"{side}_hip_roll_link", f"{side}_thigh", (0, 0, 0), (0, 1, 0), -2.4, 0.6, 500, 12)
    link(f"{side}_thigh", 8.0, (0, 0, -0.19), cyl(8.0, 0.07, 0.45))
    collision_limb(f"{side}_thigh", 0.45, 0.06)
    joint(f"{side}_knee", f"{side}_thigh", f"{side}_shin", (0, 0, -0.45), (0, 1, 0), 0.0, 2.65, 500, 12)
    link(f"{side}_shin", 4.5, (0, 0, -0.18), cyl(4.5, 0.05, 0.45))
    collision_limb(f"{side}_shin", 0.45, 0.045)
    joint(f"{side}_ankle_pitch", f"{side}_shin", f"{side}_ankle_link", (0, 0, -0.45), (0, 1, 0), -0.9, 1.0, 300, 12)
    link(f"{side}_ankle_link", 0.5, (0, 0, 0), box(0.5, 0.05, 0.05, 0.05))
    lo, hi = (-0.5, 0.5)
    joint(f"{side}_ankle_roll", f"{side}_ankle_link", f"{side}_foot", (0, 0, 0), (1, 0, 0), lo, hi, 150, 12)
    link(f"{side}_foot", 1.5, (0.03, 0, -0.05), box(1.5, 0.22, 0.10, 0.06))
    z = -X["ankle"]
    frame(f"{side}_sole", f"{side}_foot", (0, 0, z))
    w = X["half_width"]
    # The four contact points of the paper: two at the toes, two at the heel.
    frame(f"{side}_toe_left", f"{side}_foot", (X["toe"], w, z))
    frame(f"{side}_toe_right", f"{side}_foot", (X["toe"], -w, z))
    frame(f"{side}_heel_left", f"{side}_foot", (X["heel"], w, z))
    frame(f"{side}_heel_right", f"{side}_foot", (X["heel"], -w, z))

joint("spine_yaw", "pelvis", "spine_yaw_link", (0, 0, 0.10), (0, 0, 1), -0.8, 0.8, 300, 8)
link("spine_yaw_link", 1.0, (0, 0, 0.02), cyl(1.0, 0.06, 0.05))
joint("spine_roll", "spine_yaw_link", "spine_roll_link", (0, 0, 0.05), (1, 0, 0), -0.5, 0.5, 300, 8)
link("spine_roll_link", 1.0, (0, 0, 0.0), box(1.0, 0.08, 0.08, 0.05))
joint("spine_pitch", "spine_roll_link", "torso", (0, 0, 0), (0, 1, 0), -0.5, 1.0, 300, 8)
link("torso", 29.01, (0.0, 0, 0.22), box(29.01, 0.25, 0.38, 0.45))
collision_box("torso", (0.0, 0, 0.22), (0.25, 0.38, 0.45))

joint("neck_yaw", "torso", "neck_yaw_link", (0, 0, 0.48), (0, 0, 1), -1.0, 1.0, 50, 8)
link("neck_yaw_link", 0.5, (0, 0, 0.02), cyl(0.5, 0.04, 0.04))
joint("neck_roll", "neck_yaw_link", "neck_roll_link", (0, 0, 0.04), (1, 0, 0), -0.5, 0.5, 50, 8)
link("neck_roll_link", 0.5, (0, 0, 0), box(0.5, 0.05, 0.05, 0.04))
joint("neck_pitch", "neck_roll_link", "head", (0, 0, 0), (0, 1, 0), -0.6, 0.8, 50, 8)
link("head", 5.5, (0.01, 0, 0.11), box(5.5, 0.20, 0.16, 0.22))
collision_box("head", (0.01, 0, 0.11), (0.20, 0.16, 0.22))

for side, s in (("l", 1), ("r", -1)):
    joint(f"{side}_shoulder_pitch", "torso", f"{side}_shoulder_pitch_link", (0, s * 0.23, 0.40), (0, 1, 0),
          -3.0, 1.0, 100, 8)
    link(f"{side}_shoulder_pitch_link", 1.0, (0, s * 0.03, 0), cyl(1.0, 0.05, 0.06))
    lo, hi = (-0.3, 2.5) if s > 0 else (-2.5, 0.3)
    joint(f"{side}_shoulder_roll", f"{side}_shoulder_pitch_link", f"{side}_shoulder_roll_link", (0, s * 0.06, 0),
          (1, 0, 0), lo, hi, 100, 8)
    link(f"{side}_shoulder_roll_link", 1.0, (0, 0, -0.03), box(1.0, 0.08, 0.08, 0.08))
    joint(f"{side}_shoulder_yaw", f"{side}_shoulder_roll_link", f"{side}_upper_arm", (0, 0, -0.05), (0, 0, 1),
          -1.5, 1.5, 100, 8)
    link(f"{side}_upper_arm", 2.5, (0, 0, -0.12), cyl(2.5, 0.045, 0.26))
    collision_limb(f"{side}_upper_arm", 0.26, 0.04)
    joint(f"{side}_elbow", f"{side}_upper_arm", f"{side}_forearm", (0, 0, -0.26), (0, 1, 0), -2.5, 0.05, 60, 8)
    link(f"{side}_forearm", 2.5, (0, 0, -0.15), cyl(2.5, 0.04, 0.32))
    collision_capsule(f"{side}_forearm", (0, 0, -0.16), 0.04, 0.22)

assert len(JOINTS) == 26, len(JOINTS)
assert set(COLLISIONS) <= {l[0] for l in LINKS}
mass = sum(l[1] for l in LINKS)
assert abs(mass - TOTAL_MASS) < 1e-9, mass


def f(v):
    return " ".join(f"{x:.6g}" for x in v)


out = sys.stdout
out.write('<?xml version="1.0"?>\n')
out.write("<!-- Generated by model/urdf/generate_urdf.py: edit that file, not this one.\n")
out.write(__doc__.replace("--", "-"))
out.write("-->\n")
out.write('<robot name="toehold">\n')
for name, m, com, (ixx, iyy, izz) in LINKS:
    out.write(f'  <link name="{name}">\n    <inertial>\n      <origin xyz="{f(com)}" rpy="0 0 0"/>\n')
    out.write(f'      <mass value="{m:.6g}"/>\n')
    out.write(f'      <inertia ixx="{ixx:.9g}" ixy="0" ixz="0" iyy="{iyy:.9g}" iyz="0" izz="{izz:.9g}"/>\n')
    out.write("    </inertial>\n")
    for c in COLLISIONS.get(name, []):
        if c[0] == "box":
            out.write(f'    <collision name="{name}_box">\n      <origin xyz="{f(c[1])}" rpy="0 0 0"/>\n')
            out.write(f'      <geometry><box size="{f(c[2])}"/></geometry>\n    </collision>\n')
            continue
        _, (x, y, z), r, length = c  # a capsule along z: the cylinder and its two caps
        out.write(f'    <collision name="{name}_capsule">\n      <origin xyz="{f((x, y, z))}" rpy="0 0 0"/>\n')
        out.write(f'      <geometry><cylinder radius="{r:.6g}" length="{length:.6g}"/></geometry>\n    </collision>\n')
        for end in (1, -1):
            out.write(f'    <collision name="{name}_capsule">\n')
            out.write(f'      <origin xyz="{f((x, y, z + end * length / 2))}" rpy="0 0 0"/>\n')
            out.write(f'      <geometry><sphere radius="{r:.6g}"/></geometry>\n    </collision>\n')
    out.write("  </link>\n")
out.write("  <!-- Actuated joints, in wire order (RobotState.q, JointCommand.tau). -->\n")
for name, typ, parent, child, xyz, axis, lo, hi, effort, vel in JOINTS:
    out.write(f'  <joint name="{name}" type="{typ}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n')
    out.write(f'    <origin xyz="{f(xyz)}" rpy="0 0 0"/>\n    <axis xyz="{f(axis)}"/>\n')
    out.write(f'    <limit lower="{lo}" upper="{hi}" effort="{effort}" velocity="{vel}"/>\n  </joint>\n')
out.write("  <!-- Frames: massless links on fixed joints (IMU, soles, contact points). -->\n")
for name, parent, xyz in FRAMES:
    out.write(f'  <link name="{name}"/>\n')
    out.write(f'  <joint name="{name}_fixed" type="fixed">\n    <parent link="{parent}"/>\n    <child link="{name}"/>\n')
    out.write(f'    <origin xyz="{f(xyz)}" rpy="0 0 0"/>\n  </joint>\n')
out.write("</robot>\n")
