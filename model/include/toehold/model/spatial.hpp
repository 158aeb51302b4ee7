// Spatial algebra (Featherstone) on Eigen, in the paper's conventions:
// 6-vectors are angular part first — twists T = (omega; v), wrenches
// W = (tau; f), momenta h = (k; l).
//
// Names follow the monogram notation of ../shared/STYLE.md: X_AB is the pose
// of frame B in frame A (R_AB, p_AB); a twist "expressed in A" has its linear
// part as the velocity of the body-fixed point at A's origin.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

namespace toehold::model {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix3d = Eigen::Matrix3d;
using Vector3d = Eigen::Vector3d;

inline Matrix3d Skew(const Vector3d& x) {
  Matrix3d s;
  s << 0, -x.z(), x.y(), x.z(), 0, -x.x(), -x.y(), x.x(), 0;
  return s;
}

// A rigid transform X_AB: rotation R_AB and position p_AB of B's origin in A.
struct Transform {
  Matrix3d R = Matrix3d::Identity();
  Vector3d p = Vector3d::Zero();

  static Transform Identity() { return {}; }
  Transform operator*(const Transform& X_BC) const { return {R * X_BC.R, R * X_BC.p + p}; }
  Transform Inverse() const { return {R.transpose(), -(R.transpose() * p)}; }
  Vector3d Apply(const Vector3d& p_B) const { return R * p_B + p; }

  // Twist or spatial acceleration expressed in B -> expressed in A (Ad_X).
  Vector6d ApplyMotion(const Vector6d& m_B) const {
    Vector6d m_A;
    m_A.head<3>() = R * m_B.head<3>();
    m_A.tail<3>() = R * m_B.tail<3>() + p.cross(m_A.head<3>());
    return m_A;
  }
  // Inverse motion transform: expressed in A -> expressed in B.
  Vector6d ApplyInverseMotion(const Vector6d& m_A) const {
    Vector6d m_B;
    m_B.head<3>() = R.transpose() * m_A.head<3>();
    m_B.tail<3>() = R.transpose() * (m_A.tail<3>() - p.cross(m_A.head<3>()));
    return m_B;
  }
  // Wrench or momentum expressed in B -> expressed in A (Ad_{X^-1}^T).
  Vector6d ApplyForce(const Vector6d& f_B) const {
    Vector6d f_A;
    f_A.tail<3>() = R * f_B.tail<3>();
    f_A.head<3>() = R * f_B.head<3>() + p.cross(f_A.tail<3>());
    return f_A;
  }
  Vector6d ApplyInverseForce(const Vector6d& f_A) const {
    Vector6d f_B;
    f_B.tail<3>() = R.transpose() * f_A.tail<3>();
    f_B.head<3>() = R.transpose() * (f_A.head<3>() - p.cross(f_A.tail<3>()));
    return f_B;
  }
  // 6x6 motion transform matrix (the paper's Ad_H).
  Matrix6d MotionMatrix() const {
    Matrix6d X = Matrix6d::Zero();
    X.topLeftCorner<3, 3>() = R;
    X.bottomLeftCorner<3, 3>() = Skew(p) * R;
    X.bottomRightCorner<3, 3>() = R;
    return X;
  }
};

// Motion cross product v x m (derivative of a motion vector m moving with velocity v).
inline Vector6d CrossMotion(const Vector6d& v, const Vector6d& m) {
  Vector6d r;
  r.head<3>() = v.head<3>().cross(m.head<3>());
  r.tail<3>() = v.head<3>().cross(m.tail<3>()) + v.tail<3>().cross(m.head<3>());
  return r;
}

// Force cross product v x* f.
inline Vector6d CrossForce(const Vector6d& v, const Vector6d& f) {
  Vector6d r;
  r.head<3>() = v.head<3>().cross(f.head<3>()) + v.tail<3>().cross(f.tail<3>());
  r.tail<3>() = v.head<3>().cross(f.tail<3>());
  return r;
}

// Spatial inertia about a frame's origin in compact form:
//   I = [ I_O     [h]x ]     h = m c (first moment), I_O rotational inertia about O.
//       [ -[h]x   m 1  ]
// so that h_momentum = I * (omega; v) = (I_O omega + h x v; m v - h x omega).
struct SpatialInertia {
  double m = 0;
  Vector3d h = Vector3d::Zero();
  Matrix3d I_O = Matrix3d::Zero();

  // From mass, centre of mass c and rotational inertia about the CoM I_c (all in the same frame).
  static SpatialInertia FromMassCom(double mass, const Vector3d& c, const Matrix3d& I_c) {
    SpatialInertia I;
    I.m = mass;
    I.h = mass * c;
    I.I_O = I_c - mass * Skew(c) * Skew(c);
    return I;
  }

  Vector3d Com() const { return m > 0 ? Vector3d(h / m) : Vector3d::Zero(); }
  Matrix3d RotationalInertiaAboutCom() const {
    return I_O + (m > 0 ? Matrix3d(Skew(h) * Skew(h) / m) : Matrix3d::Zero());
  }

  Vector6d operator*(const Vector6d& v) const {
    Vector6d r;
    r.head<3>() = I_O * v.head<3>() + h.cross(v.tail<3>());
    r.tail<3>() = m * v.tail<3>() - h.cross(v.head<3>());
    return r;
  }
  SpatialInertia& operator+=(const SpatialInertia& o) {
    m += o.m;
    h += o.h;
    I_O += o.I_O;
    return *this;
  }
  // Expressed in B -> expressed in A, given X_AB.
  SpatialInertia Transformed(const Transform& X_AB) const {
    return FromMassComTransformed(m, Com(), RotationalInertiaAboutCom(), X_AB);
  }

  // Inertia of mass m with CoM c_B and central inertia I_c_B (in B), expressed in A.
  // -m [c]x^2 = m (|c|^2 1 - c c^T), written out to keep forward kinematics cheap.
  static SpatialInertia FromMassComTransformed(double mass, const Vector3d& c_B, const Matrix3d& I_c_B,
                                               const Transform& X_AB) {
    SpatialInertia r;
    r.m = mass;
    const Vector3d c_A = X_AB.R * c_B + X_AB.p;
    r.h = mass * c_A;
    r.I_O.noalias() = X_AB.R * I_c_B * X_AB.R.transpose();
    r.I_O.noalias() -= mass * c_A * c_A.transpose();
    r.I_O.diagonal().array() += mass * c_A.squaredNorm();
    return r;
  }
  Matrix6d Matrix() const {
    Matrix6d M;
    M.topLeftCorner<3, 3>() = I_O;
    M.topRightCorner<3, 3>() = Skew(h);
    M.bottomLeftCorner<3, 3>() = -Skew(h);
    M.bottomRightCorner<3, 3>() = m * Matrix3d::Identity();
    return M;
  }
};

// Rotation by `angle` about the unit `axis` (Rodrigues).
inline Matrix3d AxisAngle(const Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// Heading of a rotation: the angle of its x axis about world z.
inline double Yaw(const Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// SO(3) exponential / logarithm.
Matrix3d ExpSO3(const Vector3d& omega);
Vector3d LogSO3(const Matrix3d& R);

// Pose after moving with the constant twist T (expressed in A) for time dt,
// starting from X_AB: X_AB(dt) = exp(T dt) X_AB.
Transform IntegrateTwist(const Transform& X_AB, const Vector6d& T_A, double dt);

}  // namespace toehold::model
