// Rigid-body algorithms as free functions over (const Model&, Data&), in the
// world frame (Featherstone's spatial vectors in ground coordinates). None
// allocates once Data exists. Inputs are q (nq), v (nv), vdot (nv); see
// model.hpp for their layout. "Calc" functions compute and store in Data.
#pragma once

#include <span>

#include "toehold/model/model.hpp"

namespace toehold::model {

using ConstVectorRef = Eigen::Ref<const Eigen::VectorXd>;
using MatrixRef = Eigen::Ref<Eigen::MatrixXd>;

// Pose of the pelvis (base) in q.
Transform BasePose(const ConstVectorRef& q);
void SetBasePose(Eigen::Ref<Eigen::VectorXd> q, const Transform& X_WP);

// Forward kinematics: X_WB and joint subspaces S; with v also the twists V.
void CalcForwardKinematics(const Model& model, Data& data, const ConstVectorRef& q);
void CalcForwardKinematics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v);
// Also accelerations A for the given vdot, and A_bias (vdot = 0).
void CalcForwardKinematics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v,
                           const ConstVectorRef& vdot);

// Pose of a frame in world (after forward kinematics).
Transform FramePose(const Model& model, const Data& data, int frame);

enum class ReferenceFrame {
  kWorld,         // twist T^{w,w}: world-expressed spatial velocity (paper's convention)
  kWorldAligned,  // (omega; pdot_F) in world axes at the frame origin
  kBody,          // twist expressed in the frame itself
};

// 6 x nv Jacobian of `frame` (after forward kinematics). J must be 6 x nv.
void CalcFrameJacobian(const Model& model, const Data& data, int frame, ReferenceFrame ref, MatrixRef J);
// J-dot v of the same quantity (needs forward kinematics with v):
// kWorld: spatial acceleration bias; kWorldAligned: (alpha; pddot_F) bias;
// kBody: body spatial acceleration bias.
Vector6d CalcFrameJacobianDotTimesV(const Model& model, const Data& data, int frame, ReferenceFrame ref);
// Twist of a frame in the same conventions (needs forward kinematics with v).
Vector6d FrameVelocity(const Model& model, const Data& data, int frame, ReferenceFrame ref);

// The paper's leg Jacobian J_i^{w,p} (6 x 6): twist of foot `foot` (its sole
// frame) relative to the pelvis, in world (kWorld convention), against the
// leg's joint velocities v_{l,i}; and Jdot_i v_{l,i} (needs FK with v).
void CalcLegJacobian(const Model& model, const Data& data, int foot, Eigen::Ref<Matrix6d> J);
Vector6d CalcLegJacobianDotTimesV(const Model& model, const Data& data, int foot, const ConstVectorRef& v);

// CoM, its velocity, CoM Jacobian, total mass (needs FK; velocity with v).
void CalcCenterOfMass(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v);

// Centroidal momentum matrix A (paper eq. 25, h^c = A v, centroidal frame:
// world orientation, origin at the CoM) and A-dot v; also h^c, CoM and its
// velocity. Computes its own forward kinematics.
void CalcCentroidalMomentumMatrix(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v);
// The same reusing data from CalcForwardKinematics(model, data, q, v) (for a
// control tick that needs several quantities at one state).
void CalcCentroidalMomentumMatrixFromKinematics(const Model& model, Data& data, const ConstVectorRef& v);

// Total momentum about the world origin, body by body: sum_i I_i V_i.
Vector6d CalcWorldMomentum(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v);

// External wrench on a body, expressed in world about the world origin.
struct ExternalWrench {
  int body = -1;
  Vector6d W = Vector6d::Zero();
};
// Wrench (tau_F; f) acting at frame point p_W (world axes) -> world-origin wrench.
Vector6d WrenchAtPointToWorld(const Vector3d& p_W, const Vector6d& W_at_point);

// Recursive Newton-Euler inverse dynamics with gravity and external wrenches
// (paper section IV-D): data.tau gets joint torques and data.base_wrench the
// wrench the 6-DoF base "joint" would have to supply (zero when vdot is
// compatible with the external wrenches).
void CalcInverseDynamics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v,
                         const ConstVectorRef& vdot, std::span<const ExternalWrench> f_ext = {});
// The same reusing data from CalcForwardKinematics(model, data, q, v).
void CalcInverseDynamicsFromKinematics(const Model& model, Data& data, const ConstVectorRef& v,
                                       const ConstVectorRef& vdot, std::span<const ExternalWrench> f_ext = {});

// Composite rigid body algorithm: data.M (needs nothing precomputed).
void CalcMassMatrix(const Model& model, Data& data, const ConstVectorRef& q);

// Forward dynamics by CRBA + Cholesky: data.vdot from joint torques tau (nj)
// and external wrenches; the base is unactuated.
void CalcForwardDynamics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v,
                         const ConstVectorRef& tau, std::span<const ExternalWrench> f_ext = {});

// q (+) v dt: base moves along its constant world twist (exact SE(3) exponential), joints add.
void Integrate(const Model& model, const ConstVectorRef& q, const ConstVectorRef& v, double dt,
               Eigen::Ref<Eigen::VectorXd> q_out);

}  // namespace toehold::model
