// Eigen <-> wire types for the geometric pieces every message shares.
#pragma once

#include "toehold.h"
#include "toehold/model/spatial.hpp"

namespace toehold::services::wire {

inline model::Vector3d Get(const toehold_msg_Vector3& v) { return {v.x, v.y, v.z}; }
inline void Put(const model::Vector3d& v, toehold_msg_Vector3& out) { out = {v.x(), v.y(), v.z()}; }
inline Eigen::Quaterniond Get(const toehold_msg_Quaternion& q) { return {q.w, q.x, q.y, q.z}; }
inline void Put(const Eigen::Quaterniond& q, toehold_msg_Quaternion& out) { out = {q.w(), q.x(), q.y(), q.z()}; }

inline model::Transform Get(const toehold_msg_Pose& p) {
  model::Transform X;
  X.p = Get(p.position);
  X.R = Get(p.orientation).normalized().toRotationMatrix();
  return X;
}
inline void Put(const model::Transform& X, toehold_msg_Pose& out) {
  Put(X.p, out.position);
  Put(Eigen::Quaterniond(X.R).normalized(), out.orientation);
}

// Angular part first, as everywhere in the project.
inline model::Vector6d Get(const toehold_msg_Twist& t) {
  model::Vector6d v;
  v << Get(t.angular), Get(t.linear);
  return v;
}
inline void Put(const model::Vector6d& v, toehold_msg_Twist& out) {
  Put(model::Vector3d(v.head<3>()), out.angular);
  Put(model::Vector3d(v.tail<3>()), out.linear);
}
inline void Put(const model::Vector6d& w, toehold_msg_Wrench& out) {
  Put(model::Vector3d(w.head<3>()), out.torque);
  Put(model::Vector3d(w.tail<3>()), out.force);
}

}  // namespace toehold::services::wire
