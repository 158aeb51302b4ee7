// Loading the robot from URDF: the paper's robot, and refusal of bad URDFs.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "test_util.hpp"
#include "toehold/model/collision.hpp"

namespace toehold::model {
namespace {

using test::Robot;

TEST(RobotModel, HasThePapersMassAndJoints) {
  const Model& m = Robot();
  EXPECT_NEAR(m.total_mass(), 100.51, 1e-9);
  EXPECT_EQ(m.nj(), 26);
  EXPECT_EQ(m.nb(), 27);
  const HumanoidLayout& h = m.humanoid();
  // 6 per leg: hip yaw/roll/pitch, knee, ankle pitch/roll.
  for (int f = 0; f < 2; ++f) {
    ASSERT_EQ(h.leg_joints[f].size(), 6u);
    const std::string p = f == 0 ? "l_" : "r_";
    const char* names[6] = {"hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"};
    for (int k = 0; k < 6; ++k) EXPECT_EQ(m.joints()[h.leg_joints[f][k]].name, p + names[k]);
  }
  // Upper body: 3 spine, 3 neck, 4 per arm.
  ASSERT_EQ(h.upper_body_joints.size(), 14u);
  int spine = 0, neck = 0, arm = 0;
  for (int j : h.upper_body_joints) {
    const std::string& n = m.joints()[j].name;
    spine += n.rfind("spine_", 0) == 0;
    neck += n.rfind("neck_", 0) == 0;
    arm += n.find("shoulder") != std::string::npos || n.find("elbow") != std::string::npos;
  }
  EXPECT_EQ(spine, 3);
  EXPECT_EQ(neck, 3);
  EXPECT_EQ(arm, 8);
  EXPECT_GE(m.joints()[m.FindJoint("l_knee")].upper, 2.3);
}

TEST(RobotModel, WireOrderIsTheUrdfFileOrder) {
  const Model& m = Robot();
  EXPECT_EQ(m.joints()[0].name, "l_hip_yaw");
  EXPECT_EQ(m.joints()[5].name, "l_ankle_roll");
  EXPECT_EQ(m.joints()[6].name, "r_hip_yaw");
  EXPECT_EQ(m.joints()[25].name, "r_elbow");
  std::vector<std::string> names;
  for (const auto& j : m.joints()) names.push_back(j.name);
  EXPECT_EQ(m.joint_name_hash(), JointNameHash(names));
  std::swap(names[0], names[1]);
  EXPECT_NE(m.joint_name_hash(), JointNameHash(names));
}

TEST(RobotModel, FramesSitWhereTheUrdfPutsThem) {
  const Model& m = Robot();
  const HumanoidLayout& h = m.humanoid();
  Data d(m);
  CalcForwardKinematics(m, d, m.NeutralConfiguration());
  // Straight legs: soles 1.08 m below the pelvis, 0.2 m apart; toes 0.15 m ahead.
  const Transform sole = FramePose(m, d, h.sole_frame[0]);
  EXPECT_NEAR(sole.p.z(), -1.08, 1e-12);
  EXPECT_NEAR(sole.p.y(), 0.10, 1e-12);
  EXPECT_NEAR(FramePose(m, d, h.contact_frame[1][0]).p.x(), 0.15, 1e-12);
  EXPECT_NEAR(FramePose(m, d, h.contact_frame[1][3]).p.y(), -0.15, 1e-12);
  EXPECT_NEAR(FramePose(m, d, h.imu_frame).p.z(), 0.05, 1e-12);
}

TEST(RobotModel, InertiasArePhysicallyValid) {
  for (const Body& b : Robot().bodies()) {
    Eigen::SelfAdjointEigenSolver<Matrix3d> eig(b.inertia.RotationalInertiaAboutCom());
    const Vector3d d = eig.eigenvalues();
    EXPECT_GT(d.minCoeff(), 0) << b.name;
    EXPECT_LE(d(2), d(0) + d(1) + 1e-12) << b.name;
  }
}

const char* kTwoLinkHeader = R"(<?xml version="1.0"?><robot name="t">
  <link name="base"><inertial><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>)";

// The collision shapes beside the foot spheres (the plant's and the
// viewer's), as the URDF's <collision> elements give them: boxes on pelvis,
// torso and head at their CoMs, and each leg capsule spans its link
// (cylinder + two caps + the joint clearance = the hip-knee or knee-ankle
// distance), along the line to the child joint; none on the feet.
TEST(RobotModel, LinkCollisionShapesSpanTheLinks) {
  const Model& m = Robot();
  const std::vector<LinkShape> shapes = LinkCollisionShapes(m);
  std::map<std::string, LinkShape> by_name;
  for (const LinkShape& s : shapes) {
    ASSERT_TRUE(by_name.emplace(m.bodies()[s.body].name, s).second) << "one shape per link";
    EXPECT_GT(s.size.minCoeff() + (s.kind == LinkShape::Kind::kCapsule ? 1.0 : 0.0), 0.0);
    EXPECT_NEAR((s.X_body_shape.R.transpose() * s.X_body_shape.R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  }
  for (const char* box : {"pelvis", "torso", "head"}) {
    ASSERT_TRUE(by_name.count(box)) << box;
    EXPECT_EQ(by_name[box].kind, LinkShape::Kind::kBox);
    EXPECT_NEAR((by_name[box].X_body_shape.p - m.bodies()[by_name[box].body].com_B).norm(), 0, 1e-12);
  }
  for (int f = 0; f < 2; ++f) EXPECT_FALSE(by_name.count(m.bodies()[m.humanoid().foot_body[f]].name));
  for (const auto& [link, child, radius] : {std::tuple{"l_thigh", "l_shin", 0.06}, {"r_shin", "r_ankle_link", 0.045}}) {
    ASSERT_TRUE(by_name.count(link)) << link;
    const LinkShape& s = by_name[link];
    const Vector3d end = m.bodies()[m.FindBody(child)].X_parent_joint.p;
    EXPECT_EQ(s.kind, LinkShape::Kind::kCapsule);
    EXPECT_DOUBLE_EQ(s.size.x(), radius);
    EXPECT_NEAR(s.size.y() + 2 * radius + 0.03, end.norm(), 1e-12) << link;
    EXPECT_NEAR(std::abs(s.X_body_shape.R.col(2).dot(end.normalized())), 1, 1e-12) << link;
    EXPECT_NEAR((s.X_body_shape.p - 0.5 * end).norm(), 0, 1e-12) << link;
  }
}

// URDF has no capsule: a <cylinder> with a <sphere> of its radius on each
// end is read as one capsule, in the moving body's frame (here through a
// fixed joint); a bare cylinder, a lone sphere or a mesh is refused by name.
TEST(UrdfLoading, ReadsACylinderWithTwoCapsAsACapsule) {
  const std::string inertial =
      R"(<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)";
  auto urdf = [&](const std::string& geometry) {
    return std::string(kTwoLinkHeader) + R"(
  <link name="arm">)" +
           inertial + R"(</link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="sleeve">)" +
           geometry + R"(</link>
  <joint name="sleeve_fixed" type="fixed"><parent link="arm"/><child link="sleeve"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/></joint></robot>)";
  };
  const std::string capsule = R"(
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision>
    <collision><origin xyz="0.2 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0 0 0.3"/><geometry><box size="0.1 0.2 0.3"/></geometry></collision>)";
  const Model m = Model::FromUrdfString(urdf(capsule), "capsule.urdf");
  ASSERT_EQ(m.collision_shapes().size(), 2u);
  const LinkShape& c = m.collision_shapes()[0];
  EXPECT_EQ(c.body, m.FindBody("arm"));
  EXPECT_EQ(c.kind, LinkShape::Kind::kCapsule);
  EXPECT_DOUBLE_EQ(c.size.x(), 0.05);
  EXPECT_DOUBLE_EQ(c.size.y(), 0.2);
  EXPECT_NEAR((c.X_body_shape.p - Vector3d(0.1, 0, -0.5)).norm(), 0, 1e-12);
  EXPECT_NEAR(std::abs(c.X_body_shape.R.col(2).x()), 1, 1e-12);  // the cylinder's axis turned onto x
  const LinkShape& b = m.collision_shapes()[1];
  EXPECT_EQ(b.kind, LinkShape::Kind::kBox);
  EXPECT_NEAR((b.size - Vector3d(0.1, 0.2, 0.3)).norm(), 0, 1e-12);
  EXPECT_NEAR((b.X_body_shape.p - Vector3d(0, 0, -0.2)).norm(), 0, 1e-12);

  const std::pair<std::string, std::string> refused[] = {
      {R"(<collision><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision>)",
       "link 'sleeve': a <cylinder> collision (radius 0.050000, length 0.200000) needs a <sphere> of its radius"},
      {R"(<collision><geometry><sphere radius="0.05"/></geometry></collision>)",
       "link 'sleeve': a <sphere> collision (radius 0.050000) that is no capsule's cap"},
      {R"(<collision><geometry><mesh filename="sleeve.stl"/></geometry></collision>)",
       "link 'sleeve': unsupported <collision> geometry"},
      {R"(<collision><geometry><box size="0.1 0 0.3"/></geometry></collision>)",
       "link 'sleeve': <collision> box size y must be positive, got 0.000000"},
  };
  for (const auto& [geometry, message] : refused) {
    try {
      Model::FromUrdfString(urdf(geometry), "bad_collision.urdf");
      ADD_FAILURE() << "accepted " << geometry;
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find("bad_collision.urdf: " + message), std::string::npos) << e.what();
    }
  }
}

TEST(UrdfLoading, RefusesAMovingLinkWithoutInertia) {
  const std::string urdf = std::string(kTwoLinkHeader) + R"(
  <link name="arm"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  try {
    Model::FromUrdfString(urdf, "missing_inertia.urdf");
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(
        std::string(e.what()).find("missing_inertia.urdf: link 'arm' (moved by joint 'shoulder') has no <inertial>"),
        std::string::npos)
        << e.what();
  }
}

TEST(UrdfLoading, RefusesAnUnknownJointType) {
  const std::string urdf = std::string(kTwoLinkHeader) + R"(
  <link name="arm"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="ball" type="spherical"><parent link="base"/><child link="arm"/></joint></robot>)";
  try {
    Model::FromUrdfString(urdf, "t.urdf");
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'ball' has type 'spherical'"), std::string::npos) << e.what();
  }
}

TEST(UrdfLoading, RefusesACycle) {
  const std::string urdf = std::string(kTwoLinkHeader) + R"(
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>
  <joint name="j2" type="continuous"><parent link="b"/><child link="a"/></joint></robot>)";
  try {
    Model::FromUrdfString(urdf, "t.urdf");
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("joints form a cycle: b -> a -> b"), std::string::npos) << e.what();
  }
}

TEST(UrdfLoading, RefusesMalformedXmlAndInvalidInertia) {
  EXPECT_THROW(Model::FromUrdfString("<robot name='x'><link name='a'>", "t.urdf"), ModelError);
  const std::string bad = R"(<robot name="t"><link name="base"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"/></inertial></link></robot>)";
  try {
    Model::FromUrdfString(bad, "t.urdf");
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'base': <inertia> is not physically valid"), std::string::npos)
        << e.what();
  }
}

// A link with a rotated inertial frame and a full (off-diagonal) tensor, a
// non-unit axis, and a massive link on a fixed joint that must merge into its
// parent: checked against the hand-computed composite.
TEST(UrdfLoading, MergesFixedLinksRotatesInertiaAndNormalisesAxes) {
  const Model m = Model::FromUrdfFile(std::string(TOEHOLD_MODEL_TEST_DATA) + "/full_tensor.urdf");
  ASSERT_EQ(m.nj(), 1);
  EXPECT_NEAR(m.bodies()[1].axis.norm(), 1.0, 1e-15);
  EXPECT_NEAR(m.bodies()[1].axis.x(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(m.total_mass(), 3.5, 1e-12);
  // Link inertia: R I R^T with R = Rz(pi/2) about the inertial origin (0.1, 0, 0).
  Matrix3d I;
  I << 0.2, 0.01, 0.02, 0.01, 0.18, 0.03, 0.02, 0.03, 0.1;
  const Matrix3d R = AxisAngle(Vector3d::UnitZ(), M_PI / 2);
  const SpatialInertia link = SpatialInertia::FromMassCom(2.0, Vector3d(0.1, 0, 0), R * I * R.transpose());
  // Fixed child: 0.5 kg point-like box 0.2 m above, inertia diag(0.001).
  const SpatialInertia tip = SpatialInertia::FromMassCom(0.5, Vector3d(0, 0, 0.2), Matrix3d::Identity() * 0.001);
  SpatialInertia expected = link;
  expected += tip;
  EXPECT_NEAR(m.bodies()[1].inertia.m, 2.5, 1e-12);
  EXPECT_LT((m.bodies()[1].inertia.h - expected.h).norm(), 1e-12);
  EXPECT_LT((m.bodies()[1].inertia.I_O - expected.I_O).norm(), 1e-12);
  EXPECT_GE(m.FindFrame("tip"), 0);
  EXPECT_EQ(m.frames()[m.FindFrame("tip")].body, 1);
}

}  // namespace
}  // namespace toehold::model
