// The robot as an immutable kinematic tree, loaded from URDF with urdfdom,
// and the preallocated scratch (`Data`) the algorithms work in.
//
// Configuration q (nq = 7 + nj): [p_WP (3), quaternion_WP (x, y, z, w) (4),
// joint positions in wire order (nj)]. Velocity v (nv = 6 + nj): [v_p, q_dot]
// where v_p = T_p^{w,w} is the paper's pelvis twist with respect to the world,
// expressed in world (angular first; its linear part is the velocity of the
// pelvis-fixed point at the world origin). Joint order is the URDF file's
// order of its moving joints: that is the wire order.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "toehold/model/spatial.hpp"

namespace toehold::model {

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType { kRevolute, kPrismatic };

struct Body {
  std::string name;          // URDF link name
  int parent = -1;           // body index, -1 for the floating base
  int joint = -1;            // wire index of the joint into this body, -1 for the base
  Transform X_parent_joint;  // joint frame in the parent body frame (URDF <origin>)
  JointType joint_type = JointType::kRevolute;
  Vector3d axis = Vector3d::UnitZ();  // unit axis in the joint frame (= child frame)
  SpatialInertia inertia;             // in the body frame, fixed-joint children merged
  // The same inertia as mass, CoM and central inertia (what the world-frame
  // algorithms transform every tick), filled when the model is built.
  Vector3d com_B = Vector3d::Zero();
  Matrix3d I_com_B = Matrix3d::Zero();
  // Fast paths for the common URDF case: axis along a coordinate axis of the
  // joint frame (0, 1, 2; -1 otherwise) and a joint <origin> without rotation.
  int axis_index = -1;
  bool origin_rotation_identity = false;
};

struct JointInfo {
  std::string name;
  int body = -1;  // body moved by this joint
  double lower = 0, upper = 0, effort = 0, velocity = 0;
};

struct Frame {
  std::string name;
  int body = -1;
  Transform X_body_frame;
};

// A collision shape of a link (the URDF's <collision> elements), in the
// frame of the moving body it belongs to (fixed-joint links merged).
struct LinkShape {
  enum class Kind { kBox, kCapsule };
  int body = 0;
  Kind kind = Kind::kBox;
  // Box: edge lengths; capsule: (radius, length of the cylinder between the caps, 0).
  Vector3d size = Vector3d::Zero();
  Transform X_body_shape;  // the shape's centre and axes (a capsule along z) in the body frame
};

// The paper's humanoid layout, resolved from conventional frame and joint
// names ("l_"/"r_" prefixes; "sole", "toe_left", "toe_right", "heel_left",
// "heel_right"; "imu"). Feet: 0 = left, 1 = right.
struct HumanoidLayout {
  static constexpr int kContactsPerFoot = 4;  // toe left, toe right, heel left, heel right
  // m: the toe and heel rounding. Each contact frame is the bottom of a
  // sphere of this radius with the sole flat (its centre this far above it
  // along the sole normal; on a foot pitched by p it touches the ground
  // rho sin p ahead and rho (1 - cos p) above). The one home of the value:
  // the plant's spheres, the estimator's and the controller's default to it.
  static constexpr double kContactRadius = 0.01;
  std::array<int, 2> foot_body{};
  std::array<int, 2> sole_frame{};
  std::array<std::array<int, kContactsPerFoot>, 2> contact_frame{};
  int imu_frame = -1;
  // Joint wire indices from the pelvis to each foot (the paper's v_{l,i}):
  // hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll.
  static constexpr int kKneeInLeg = 3;
  std::array<std::vector<int>, 2> leg_joints;
  // All other joints (spine, neck, arms): the paper's upper body q_u.
  std::vector<int> upper_body_joints;
};

class Model {
 public:
  // Parses URDF text; `source` names it in error messages. Throws ModelError
  // naming the offending element for a malformed or incomplete URDF.
  static Model FromUrdfString(const std::string& urdf, const std::string& source = "<string>");
  static Model FromUrdfFile(const std::string& path);

  int nb() const { return static_cast<int>(bodies_.size()); }  // bodies, base included
  int nj() const { return static_cast<int>(joints_.size()); }  // actuated joints
  int nq() const { return 7 + nj(); }
  int nv() const { return 6 + nj(); }
  double total_mass() const { return total_mass_; }
  const Vector3d& gravity() const { return gravity_; }
  void set_gravity(const Vector3d& g) { gravity_ = g; }

  const std::vector<Body>& bodies() const { return bodies_; }
  const std::vector<JointInfo>& joints() const { return joints_; }
  const std::vector<Frame>& frames() const { return frames_; }
  // Every link's collision shapes, in body order (toehold/model/collision.hpp
  // leaves out the feet's).
  const std::vector<LinkShape>& collision_shapes() const { return collision_shapes_; }
  // Bodies in an order where every parent precedes its children (0 = base).
  const std::vector<int>& topological_order() const { return order_; }

  // -1 when absent.
  int FindBody(std::string_view name) const;
  int FindJoint(std::string_view name) const;
  int FindFrame(std::string_view name) const;
  int GetFrame(std::string_view name) const;  // throws ModelError when absent

  // Velocity index of joint j's coordinate.
  static int VelocityIndex(int joint) { return 6 + joint; }
  static int PositionIndex(int joint) { return 7 + joint; }

  // Wire hash of the joint-name list (see JointNameHash).
  uint64_t joint_name_hash() const { return joint_name_hash_; }
  const HumanoidLayout& humanoid() const;  // throws ModelError if the names are not there
  bool has_humanoid_layout() const { return has_humanoid_; }

  // The neutral configuration: pelvis at the origin, identity orientation, q = 0.
  Eigen::VectorXd NeutralConfiguration() const;

  // A copy with body `body`'s mass and inertia scaled by `scale` (CoM kept):
  // model mismatch for simulation.
  Model WithScaledMass(int body, double scale) const;

 private:
  std::vector<Body> bodies_;
  std::vector<JointInfo> joints_;
  std::vector<Frame> frames_;
  std::vector<LinkShape> collision_shapes_;
  std::vector<int> order_;
  double total_mass_ = 0;
  Vector3d gravity_{0, 0, -9.81};
  uint64_t joint_name_hash_ = 0;
  HumanoidLayout humanoid_;
  bool has_humanoid_ = false;
};

// FNV-1a 64 over every joint name followed by a NUL byte, in wire order.
// RobotState and JointCommand carry it so a mismatched bridge is refused.
uint64_t JointNameHash(const std::vector<std::string>& names);

// Preallocated scratch and results; sized once from the model.
struct Data {
  explicit Data(const Model& model);

  // Kinematics (world frame).
  std::vector<Transform> X_WB;       // body poses
  std::vector<Vector6d> S;           // joint motion subspace in world, per body (base unused)
  std::vector<Vector6d> V;           // body twists T_b^{w,w}
  std::vector<Vector6d> A;           // body spatial accelerations (world)
  std::vector<Vector6d> A_bias;      // with zero joint and base accelerations
  std::vector<Vector6d> F;           // body wrenches in RNEA
  std::vector<SpatialInertia> I_W;   // body inertias in world
  std::vector<SpatialInertia> Ic_W;  // composite inertias in world

  // Dynamics results.
  Eigen::VectorXd tau;                          // joint torques (nj)
  Vector6d base_wrench;                         // floating-base residual (world, about world origin)
  Eigen::MatrixXd M;                            // mass matrix (nv x nv)
  Eigen::Matrix<double, 6, Eigen::Dynamic> Ag;  // centroidal momentum matrix A (6 x nv)
  Vector6d Agdot_v;                             // A-dot v (centroidal frame)
  Vector6d h_c;                                 // centroidal momentum (k; l) about the CoM
  Vector3d com = Vector3d::Zero();
  Vector3d com_velocity = Vector3d::Zero();
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_com;  // 3 x nv
  double mass = 0;

  // Forward dynamics scratch.
  Eigen::VectorXd vdot;
  Eigen::VectorXd scratch_nv;
  Eigen::LLT<Eigen::MatrixXd> llt;
};

}  // namespace toehold::model
