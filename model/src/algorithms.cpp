#include "toehold/model/algorithms.hpp"

#include <cmath>

namespace toehold::model {

namespace {

inline double JointPosition(const Body& b, const ConstVectorRef& q) { return q(Model::PositionIndex(b.joint)); }
inline double JointVelocity(const Body& b, const ConstVectorRef& v) { return v(Model::VelocityIndex(b.joint)); }

// World-frame inertias of every body (after forward kinematics).
void ComputeWorldInertias(const Model& model, Data& data) {
  const auto& bodies = model.bodies();
  for (int b = 0; b < model.nb(); ++b) {
    data.I_W[b] =
        SpatialInertia::FromMassComTransformed(bodies[b].inertia.m, bodies[b].com_B, bodies[b].I_com_B, data.X_WB[b]);
  }
}

void ComputeComposites(const Model& model, Data& data) {
  const auto& order = model.topological_order();
  for (int b : order) data.Ic_W[b] = data.I_W[b];
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const int b = *it;
    const int parent = model.bodies()[b].parent;
    if (parent >= 0) data.Ic_W[parent] += data.Ic_W[b];
  }
}

// Moves a momentum (k; l) about the world origin to the CoM r: k_c = k - r x l.
inline void ShiftToCentroid(const Vector3d& r, Eigen::Ref<Vector6d> h) { h.head<3>() -= r.cross(h.tail<3>()); }

}  // namespace

Transform BasePose(const ConstVectorRef& q) {
  Transform X;
  X.p = q.head<3>();
  const Eigen::Quaterniond quat(q(6), q(3), q(4), q(5));  // stored x, y, z, w
  X.R = quat.normalized().toRotationMatrix();
  return X;
}

void SetBasePose(Eigen::Ref<Eigen::VectorXd> q, const Transform& X_WP) {
  q.head<3>() = X_WP.p;
  const Eigen::Quaterniond quat(X_WP.R);
  q(3) = quat.x();
  q(4) = quat.y();
  q(5) = quat.z();
  q(6) = quat.w();
}

void CalcForwardKinematics(const Model& model, Data& data, const ConstVectorRef& q) {
  const auto& bodies = model.bodies();
  data.X_WB[0] = BasePose(q);
  for (int b : model.topological_order()) {
    if (b == 0) continue;
    const Body& body = bodies[b];
    const Transform& X_WP = data.X_WB[body.parent];
    Transform& X_WB = data.X_WB[b];
    // X_WB = X_WP * X_parent_joint * X_joint(q)
    X_WB.p.noalias() = X_WP.R * body.X_parent_joint.p;
    X_WB.p += X_WP.p;
    if (body.origin_rotation_identity) {
      X_WB.R = X_WP.R;
    } else {
      X_WB.R.noalias() = X_WP.R * body.X_parent_joint.R;
    }
    const double qj = JointPosition(body, q);
    if (body.joint_type == JointType::kRevolute) {
      if (body.axis_index >= 0) {
        // R * Rot_k(qj) only mixes the two columns other than k.
        const int i = (body.axis_index + 1) % 3, j = (body.axis_index + 2) % 3;
        const double c = std::cos(qj), s = std::sin(qj);
        const Vector3d ri = X_WB.R.col(i), rj = X_WB.R.col(j);
        X_WB.R.col(i) = c * ri + s * rj;
        X_WB.R.col(j) = c * rj - s * ri;
      } else {
        X_WB.R = X_WB.R * AxisAngle(body.axis, qj);
      }
      const Vector3d axis_W =
          body.axis_index >= 0 ? Vector3d(X_WB.R.col(body.axis_index)) : Vector3d(X_WB.R * body.axis);
      data.S[b] << axis_W, X_WB.p.cross(axis_W);
    } else {
      const Vector3d axis_W = X_WB.R * body.axis;
      X_WB.p += axis_W * qj;
      data.S[b] << Vector3d::Zero(), axis_W;
    }
  }
  ComputeWorldInertias(model, data);
}

void CalcForwardKinematics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v) {
  CalcForwardKinematics(model, data, q);
  const auto& bodies = model.bodies();
  data.V[0] = v.head<6>();
  data.A_bias[0].setZero();
  for (int b : model.topological_order()) {
    if (b == 0) continue;
    const Body& body = bodies[b];
    const Vector6d vj = data.S[b] * JointVelocity(body, v);
    data.V[b] = data.V[body.parent] + vj;
    // d/dt S = V_parent x S (the axis is fixed in the parent); V_b x vj is the same.
    data.A_bias[b] = data.A_bias[body.parent] + CrossMotion(data.V[b], vj);
  }
}

void CalcForwardKinematics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v,
                           const ConstVectorRef& vdot) {
  CalcForwardKinematics(model, data, q, v);
  const auto& bodies = model.bodies();
  data.A[0] = vdot.head<6>();
  for (int b : model.topological_order()) {
    if (b == 0) continue;
    const Body& body = bodies[b];
    data.A[b] = data.A[body.parent] + data.S[b] * vdot(Model::VelocityIndex(body.joint)) +
                CrossMotion(data.V[b], data.S[b] * JointVelocity(body, v));
  }
}

Transform FramePose(const Model& model, const Data& data, int frame) {
  const Frame& f = model.frames()[frame];
  return data.X_WB[f.body] * f.X_body_frame;
}

void CalcFrameJacobian(const Model& model, const Data& data, int frame, ReferenceFrame ref, MatrixRef J) {
  const Frame& f = model.frames()[frame];
  J.setZero();
  J.leftCols<6>().setIdentity();
  for (int b = f.body; b > 0; b = model.bodies()[b].parent) {
    J.col(Model::VelocityIndex(model.bodies()[b].joint)) = data.S[b];
  }
  if (ref == ReferenceFrame::kWorld) return;
  const Transform X_WF = data.X_WB[f.body] * f.X_body_frame;
  if (ref == ReferenceFrame::kWorldAligned) {
    // v_F = v_O + omega x p_F = v_O - p_F x omega.
    J.bottomRows<3>().noalias() -= Skew(X_WF.p) * J.topRows<3>();  // rows differ: no aliasing
    return;
  }
  for (int c = 0; c < J.cols(); ++c) {
    const Vector6d col = J.col(c);
    J.col(c) = X_WF.ApplyInverseMotion(col);
  }
}

Vector6d FrameVelocity(const Model& model, const Data& data, int frame, ReferenceFrame ref) {
  const Frame& f = model.frames()[frame];
  const Vector6d& V = data.V[f.body];
  if (ref == ReferenceFrame::kWorld) return V;
  const Transform X_WF = data.X_WB[f.body] * f.X_body_frame;
  if (ref == ReferenceFrame::kBody) return X_WF.ApplyInverseMotion(V);
  Vector6d out;
  out << V.head<3>(), V.tail<3>() + V.head<3>().cross(X_WF.p);
  return out;
}

Vector6d CalcFrameJacobianDotTimesV(const Model& model, const Data& data, int frame, ReferenceFrame ref) {
  const Frame& f = model.frames()[frame];
  const Vector6d& a = data.A_bias[f.body];
  if (ref == ReferenceFrame::kWorld) return a;
  const Transform X_WF = data.X_WB[f.body] * f.X_body_frame;
  // A body-fixed frame's spatial acceleration transforms like a motion vector.
  if (ref == ReferenceFrame::kBody) return X_WF.ApplyInverseMotion(a);
  const Vector6d& V = data.V[f.body];
  const Vector3d omega = V.head<3>();
  const Vector3d v_F = V.tail<3>() + omega.cross(X_WF.p);
  // pddot_F = a_O + alpha x p_F + omega x pdot_F.
  Vector6d out;
  out << a.head<3>(), a.tail<3>() + a.head<3>().cross(X_WF.p) + omega.cross(v_F);
  return out;
}

void CalcLegJacobian(const Model& model, const Data& data, int foot, Eigen::Ref<Matrix6d> J) {
  const auto& leg = model.humanoid().leg_joints[foot];
  for (int k = 0; k < 6; ++k) J.col(k) = data.S[model.joints()[leg[k]].body];
}

Vector6d CalcLegJacobianDotTimesV(const Model& model, const Data& data, int foot, const ConstVectorRef&) {
  // Jdot v_l = sum over leg joints of V_j x S_j qdot_j = A_bias(foot) - A_bias(pelvis) (= 0 for the base).
  const int foot_body = model.humanoid().foot_body[foot];
  const int root = model.bodies()[model.joints()[model.humanoid().leg_joints[foot][0]].body].parent;
  return data.A_bias[foot_body] - data.A_bias[root];
}

void CalcCenterOfMass(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v) {
  CalcForwardKinematics(model, data, q, v);
  ComputeComposites(model, data);
  const SpatialInertia& total = data.Ic_W[0];
  data.mass = total.m;
  data.com = total.h / total.m;
  data.J_com.leftCols<6>() = total.Matrix().bottomRows<3>() / total.m;
  for (int b : model.topological_order()) {
    if (b == 0) continue;
    data.J_com.col(Model::VelocityIndex(model.bodies()[b].joint)) = (data.Ic_W[b] * data.S[b]).tail<3>() / total.m;
  }
  data.com_velocity = data.J_com * v;
}

void CalcCentroidalMomentumMatrix(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v) {
  CalcForwardKinematics(model, data, q, v);
  CalcCentroidalMomentumMatrixFromKinematics(model, data, v);
}

void CalcCentroidalMomentumMatrixFromKinematics(const Model& model, Data& data, const ConstVectorRef& v) {
  ComputeComposites(model, data);
  const SpatialInertia& total = data.Ic_W[0];
  data.mass = total.m;
  data.com = total.h / total.m;
  // World-origin momentum matrix: columns Ic_b S_b (the top rows of M).
  data.Ag.leftCols<6>() = total.Matrix();
  Vector6d hdot = Vector6d::Zero();
  for (int b : model.topological_order()) {
    if (b != 0) data.Ag.col(Model::VelocityIndex(model.bodies()[b].joint)) = data.Ic_W[b] * data.S[b];
    hdot += data.I_W[b] * data.A_bias[b] + CrossForce(data.V[b], data.I_W[b] * data.V[b]);
  }
  data.h_c = data.Ag * v;
  // To the centroidal frame (eq. 25): k_c = k - r x l; since rdot x l = 0
  // the same shift maps hdot, so Adot v shifts like h.
  for (int c = 0; c < model.nv(); ++c) ShiftToCentroid(data.com, data.Ag.col(c));
  ShiftToCentroid(data.com, data.h_c);
  ShiftToCentroid(data.com, hdot);
  data.Agdot_v = hdot;
  data.com_velocity = data.h_c.tail<3>() / total.m;
  data.J_com = data.Ag.bottomRows<3>() / total.m;
}

Vector6d CalcWorldMomentum(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v) {
  CalcForwardKinematics(model, data, q, v);
  Vector6d h = Vector6d::Zero();
  for (int b = 0; b < model.nb(); ++b) h += data.I_W[b] * data.V[b];
  return h;
}

Vector6d WrenchAtPointToWorld(const Vector3d& p_W, const Vector6d& W_at_point) {
  Vector6d W;
  W.tail<3>() = W_at_point.tail<3>();
  W.head<3>() = W_at_point.head<3>() + p_W.cross(W_at_point.tail<3>());
  return W;
}

void CalcInverseDynamics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v,
                         const ConstVectorRef& vdot, std::span<const ExternalWrench> f_ext) {
  CalcForwardKinematics(model, data, q, v);
  CalcInverseDynamicsFromKinematics(model, data, v, vdot, f_ext);
}

void CalcInverseDynamicsFromKinematics(const Model& model, Data& data, const ConstVectorRef& v,
                                       const ConstVectorRef& vdot, std::span<const ExternalWrench> f_ext) {
  const auto& bodies = model.bodies();
  const auto& order = model.topological_order();
  // Gravity as a fictitious upward acceleration of the base (uniform field).
  data.A[0] = vdot.head<6>();
  data.A[0].tail<3>() -= model.gravity();
  for (int b : order) {
    if (b != 0) {
      const Body& body = bodies[b];
      data.A[b] = data.A[body.parent] + data.S[b] * vdot(Model::VelocityIndex(body.joint)) +
                  CrossMotion(data.V[b], data.S[b] * JointVelocity(body, v));
    }
    data.F[b] = data.I_W[b] * data.A[b] + CrossForce(data.V[b], data.I_W[b] * data.V[b]);
  }
  for (const ExternalWrench& e : f_ext) data.F[e.body] -= e.W;
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const int b = *it;
    if (b == 0) continue;
    const Body& body = bodies[b];
    data.tau(body.joint) = data.S[b].dot(data.F[b]);
    data.F[body.parent] += data.F[b];
  }
  data.base_wrench = data.F[0];
}

void CalcMassMatrix(const Model& model, Data& data, const ConstVectorRef& q) {
  CalcForwardKinematics(model, data, q);
  ComputeComposites(model, data);
  const auto& bodies = model.bodies();
  data.M.setZero();
  data.M.topLeftCorner<6, 6>() = data.Ic_W[0].Matrix();
  for (int b : model.topological_order()) {
    if (b == 0) continue;
    const int i = Model::VelocityIndex(bodies[b].joint);
    const Vector6d F = data.Ic_W[b] * data.S[b];
    data.M(i, i) = data.S[b].dot(F);
    for (int a = bodies[b].parent; a > 0; a = bodies[a].parent) {
      const int k = Model::VelocityIndex(bodies[a].joint);
      data.M(k, i) = data.M(i, k) = data.S[a].dot(F);
    }
    data.M.block<6, 1>(0, i) = F;
    data.M.block<1, 6>(i, 0) = F.transpose();
  }
}

void CalcForwardDynamics(const Model& model, Data& data, const ConstVectorRef& q, const ConstVectorRef& v,
                         const ConstVectorRef& tau, std::span<const ExternalWrench> f_ext) {
  // M vdot + c = [0; tau]: c from RNEA at vdot = 0 (gravity, velocity terms, external wrenches).
  data.vdot.setZero();
  CalcInverseDynamics(model, data, q, v, data.vdot, f_ext);
  data.scratch_nv.head<6>() = -data.base_wrench;
  data.scratch_nv.tail(model.nj()) = tau - data.tau;
  CalcMassMatrix(model, data, q);
  data.llt.compute(data.M);
  data.vdot = data.scratch_nv;
  data.llt.solveInPlace(data.vdot);
}

void Integrate(const Model& model, const ConstVectorRef& q, const ConstVectorRef& v, double dt,
               Eigen::Ref<Eigen::VectorXd> q_out) {
  const Transform X = IntegrateTwist(BasePose(q), v.head<6>(), dt);
  q_out.tail(model.nj()) = q.tail(model.nj()) + v.tail(model.nj()) * dt;
  SetBasePose(q_out, X);
}

}  // namespace toehold::model
