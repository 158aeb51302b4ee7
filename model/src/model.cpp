#include "toehold/model/model.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

namespace toehold::model {

namespace {

// urdfdom reports through console_bridge; collect its messages so our
// exception carries them instead of a bare "parse failed".
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

// What we need from the raw XML that urdfdom does not keep: the file order
// of the joints (urdfdom stores them in a name-sorted map) and a structural
// check before urdfdom builds its tree.
struct ScannedJoint {
  std::string name, type, parent, child;
};

std::string StripComments(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  size_t i = 0;
  while (i < text.size()) {
    const size_t start = text.find("<!--", i);
    if (start == std::string::npos) {
      out.append(text, i, std::string::npos);
      break;
    }
    out.append(text, i, start - i);
    const size_t end = text.find("-->", start + 4);
    if (end == std::string::npos) break;
    i = end + 3;
  }
  return out;
}

std::string Attribute(const std::string& tag, const std::string& name) {
  const std::regex re("\\b" + name + R"re(\s*=\s*("([^"]*)"|'([^']*)'))re");
  std::smatch m;
  if (!std::regex_search(tag, m, re)) return {};
  return m[2].matched ? m[2].str() : m[3].str();
}

std::vector<ScannedJoint> ScanJoints(const std::string& text, const std::string& source) {
  const std::string xml = StripComments(text);
  std::vector<ScannedJoint> joints;
  const std::regex open(R"(<joint\b[^>]*>)");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), open); it != std::sregex_iterator(); ++it) {
    const std::string tag = it->str();
    ScannedJoint j;
    j.name = Attribute(tag, "name");
    j.type = Attribute(tag, "type");
    if (j.type.empty()) continue;  // a reference (e.g. inside <transmission>), not a definition
    if (j.name.empty()) throw ModelError(source + ": <joint> without a name attribute: " + tag);
    static const std::set<std::string> known{"revolute", "continuous", "prismatic", "fixed"};
    if (!known.count(j.type)) {
      throw ModelError(source + ": joint '" + j.name + "' has type '" + j.type +
                       "'; expected one of revolute, continuous, prismatic, fixed");
    }
    if (tag.size() >= 2 && tag[tag.size() - 2] != '/') {
      const size_t body_start = static_cast<size_t>(it->position()) + tag.size();
      const size_t body_end = xml.find("</joint>", body_start);
      const std::string body =
          xml.substr(body_start, body_end == std::string::npos ? std::string::npos : body_end - body_start);
      std::smatch m;
      if (std::regex_search(body, m, std::regex(R"(<parent\b[^>]*>)"))) j.parent = Attribute(m.str(), "link");
      if (std::regex_search(body, m, std::regex(R"(<child\b[^>]*>)"))) j.child = Attribute(m.str(), "link");
    }
    if (j.parent.empty()) throw ModelError(source + ": joint '" + j.name + "' has no <parent link=...>");
    if (j.child.empty()) throw ModelError(source + ": joint '" + j.name + "' has no <child link=...>");
    joints.push_back(j);
  }
  // Cycle check: follow child -> parent links from every link.
  std::map<std::string, const ScannedJoint*> parent_of;
  for (const auto& j : joints) {
    if (parent_of.count(j.child)) {
      throw ModelError(source + ": link '" + j.child + "' is the child of two joints ('" + parent_of[j.child]->name +
                       "' and '" + j.name + "'); a URDF must be a tree");
    }
    parent_of[j.child] = &j;
  }
  for (const auto& j : joints) {
    std::vector<std::string> path{j.child};
    std::string link = j.child;
    while (parent_of.count(link)) {
      link = parent_of[link]->parent;
      if (link == j.child) {
        std::string cycle;
        for (const auto& l : path) cycle += l + " -> ";
        throw ModelError(source + ": joints form a cycle: " + cycle + link + " (joint '" + j.name + "')");
      }
      path.push_back(link);
      if (path.size() > joints.size() + 1) break;
    }
  }
  return joints;
}

Transform FromUrdfPose(const urdf::Pose& pose) {
  Transform X;
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  X.R = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  X.p = Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

// Inertia of a URDF link in its own frame; throws for physically invalid data.
SpatialInertia LinkInertia(const urdf::Link& link, const std::string& source) {
  const auto& in = *link.inertial;
  if (!(in.mass > 0) || !std::isfinite(in.mass)) {
    throw ModelError(source + ": link '" + link.name + "': <mass> must be positive, got " + std::to_string(in.mass));
  }
  Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig(I);
  const Vector3d d = eig.eigenvalues();
  const double tol = 1e-12 * std::max(1.0, d.cwiseAbs().maxCoeff());
  if (!(d.minCoeff() > 0) || d(0) + d(1) < d(2) - tol || d(0) + d(2) < d(1) - tol || d(1) + d(2) < d(0) - tol) {
    std::ostringstream os;
    os << source << ": link '" << link.name << "': <inertia> is not physically valid (principal moments "
       << d.transpose() << " must be positive and satisfy the triangle inequality)";
    throw ModelError(os.str());
  }
  const Transform X_link_inertial = FromUrdfPose(in.origin);
  // The inertial frame may be rotated: I_link = R I R^T about the inertial origin.
  return SpatialInertia::FromMassCom(in.mass, X_link_inertial.p, X_link_inertial.R * I * X_link_inertial.R.transpose());
}

// A link's <collision> elements as shapes in the frame of the moving body it
// belongs to. URDF has no capsule: a <cylinder> with a <sphere> of its radius
// centred on each end (the shapes a capsule is the union of) is read as one.
void ReadCollisions(const urdf::Link& link, int body, const Transform& X_body_link, const std::string& source,
                    std::vector<LinkShape>* out) {
  constexpr double kEndTolerance = 1e-6;  // m: a URDF written with 6 significant digits
  std::vector<urdf::CollisionSharedPtr> elements = link.collision_array;
  if (elements.empty() && link.collision) elements.push_back(link.collision);
  const std::string where = source + ": link '" + link.name + "': ";
  struct Cap {
    Vector3d centre;
    double radius;
    bool used;
  };
  std::vector<Cap> caps;
  for (const auto& c : elements) {
    if (c && c->geometry && c->geometry->type == urdf::Geometry::SPHERE) {
      const double r = static_cast<const urdf::Sphere&>(*c->geometry).radius;
      caps.push_back({FromUrdfPose(c->origin).p, r, false});
    }
  }
  auto positive = [&](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v))
      throw ModelError(where + "<collision> " + what + " must be positive, got " + std::to_string(v));
  };
  for (const auto& c : elements) {
    if (!c || !c->geometry) throw ModelError(where + "<collision> without <geometry>");
    const Transform X_link_shape = FromUrdfPose(c->origin);
    LinkShape shape;
    shape.body = body;
    shape.X_body_shape = X_body_link * X_link_shape;
    switch (c->geometry->type) {
      case urdf::Geometry::BOX: {
        const urdf::Vector3& d = static_cast<const urdf::Box&>(*c->geometry).dim;
        positive(d.x, "box size x");
        positive(d.y, "box size y");
        positive(d.z, "box size z");
        shape.kind = LinkShape::Kind::kBox;
        shape.size = Vector3d(d.x, d.y, d.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cyl = static_cast<const urdf::Cylinder&>(*c->geometry);
        positive(cyl.radius, "cylinder radius");
        positive(cyl.length, "cylinder length");
        for (int end : {1, -1}) {
          const Vector3d p = X_link_shape.p + end * 0.5 * cyl.length * X_link_shape.R.col(2);
          auto cap = std::find_if(caps.begin(), caps.end(), [&](const Cap& k) {
            return !k.used && std::abs(k.radius - cyl.radius) <= kEndTolerance &&
                   (k.centre - p).norm() <= kEndTolerance;
          });
          if (cap == caps.end()) {
            throw ModelError(where + "a <cylinder> collision (radius " + std::to_string(cyl.radius) + ", length " +
                             std::to_string(cyl.length) +
                             ") needs a <sphere> of its radius centred on each end: URDF has no capsule, and a "
                             "cylinder with its two caps is read as one (a bare cylinder is not supported)");
          }
          cap->used = true;
        }
        shape.kind = LinkShape::Kind::kCapsule;
        shape.size = Vector3d(cyl.radius, cyl.length, 0);
        break;
      }
      case urdf::Geometry::SPHERE:
        continue;  // a capsule's cap, checked below
      default:
        throw ModelError(where +
                         "unsupported <collision> geometry (expected <box>, or a <cylinder> with a <sphere> "
                         "cap at each end as a capsule; got a mesh)");
    }
    out->push_back(shape);
  }
  for (const Cap& k : caps) {
    if (!k.used) {
      throw ModelError(where + "a <sphere> collision (radius " + std::to_string(k.radius) +
                       ") that is no capsule's cap (expected a <cylinder> of its radius ending at its centre)");
    }
  }
}

}  // namespace

uint64_t JointNameHash(const std::vector<std::string>& names) {
  uint64_t h = 0xcbf29ce484222325ull;
  auto mix = [&h](unsigned char c) {
    h ^= c;
    h *= 0x100000001b3ull;
  };
  for (const auto& n : names) {
    for (unsigned char c : n) mix(c);
    mix(0);
  }
  return h;
}

Model Model::FromUrdfFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ModelError("cannot open URDF file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return FromUrdfString(ss.str(), path);
}

Model Model::FromUrdfString(const std::string& text, const std::string& source) {
  const std::vector<ScannedJoint> scanned = ScanJoints(text, source);

  urdf::ModelInterfaceSharedPtr urdf;
  {
    static std::mutex console_mutex;  // console_bridge's handler is global
    std::lock_guard<std::mutex> lock(console_mutex);
    CapturingHandler handler;
    console_bridge::useOutputHandler(&handler);
    urdf = urdf::parseURDF(text);
    console_bridge::restorePreviousOutputHandler();
    if (!urdf)
      throw ModelError(source +
                       ": not a valid URDF: " + (handler.messages.empty() ? "parse failed" : handler.messages));
  }

  Model model;
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  if (!root) throw ModelError(source + ": no root link");
  if (!root->inertial) throw ModelError(source + ": root link '" + root->name + "' has no <inertial>");

  // Moving joints in file order define the wire order; body b = joint + 1.
  std::map<std::string, int> joint_index;
  for (const auto& s : scanned) {
    if (s.type == "fixed") continue;
    joint_index[s.name] = static_cast<int>(model.joints_.size());
    JointInfo info;
    info.name = s.name;
    model.joints_.push_back(info);
  }
  model.bodies_.resize(model.joints_.size() + 1);
  model.bodies_[0].name = root->name;
  model.bodies_[0].inertia = LinkInertia(*root, source);
  model.frames_.push_back({root->name, 0, Transform::Identity()});
  ReadCollisions(*root, 0, Transform::Identity(), source, &model.collision_shapes_);

  // Depth-first from the root; fixed-joint links merge into the moving body
  // they hang from (mass, CoM, inertia) and stay as frames by name.
  std::function<void(const urdf::Link&, int, const Transform&)> visit = [&](const urdf::Link& link, int body,
                                                                            const Transform& X_body_link) {
    for (const auto& child : link.child_links) {
      const urdf::Joint& j = *child->parent_joint;
      const Transform X_link_joint = FromUrdfPose(j.parent_to_joint_origin_transform);
      if (j.type == urdf::Joint::FIXED) {
        const Transform X_body_child = X_body_link * X_link_joint;
        if (child->inertial && child->inertial->mass > 0) {
          model.bodies_[body].inertia += LinkInertia(*child, source).Transformed(X_body_child);
        }
        model.frames_.push_back({child->name, body, X_body_child});
        ReadCollisions(*child, body, X_body_child, source, &model.collision_shapes_);
        visit(*child, body, X_body_child);
        continue;
      }
      if (j.type != urdf::Joint::REVOLUTE && j.type != urdf::Joint::CONTINUOUS && j.type != urdf::Joint::PRISMATIC) {
        throw ModelError(source + ": joint '" + j.name + "' has an unsupported type");
      }
      const int ji = joint_index.at(j.name);
      const int b = ji + 1;
      Body& nb = model.bodies_[b];
      nb.name = child->name;
      nb.parent = body;
      nb.joint = ji;
      nb.X_parent_joint = X_body_link * X_link_joint;
      nb.joint_type = j.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
      const Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
      if (!(axis.norm() > 1e-9)) throw ModelError(source + ": joint '" + j.name + "': <axis> is zero");
      nb.axis = axis.normalized();  // urdfdom does not normalise
      if (!child->inertial) {
        throw ModelError(source + ": link '" + child->name + "' (moved by joint '" + j.name +
                         "') has no <inertial>; a moving link needs mass and inertia");
      }
      nb.inertia = LinkInertia(*child, source);
      JointInfo& info = model.joints_[ji];
      info.body = b;
      const double inf = std::numeric_limits<double>::infinity();
      info.lower = j.type == urdf::Joint::CONTINUOUS ? -inf : (j.limits ? j.limits->lower : -inf);
      info.upper = j.type == urdf::Joint::CONTINUOUS ? inf : (j.limits ? j.limits->upper : inf);
      info.effort = j.limits ? j.limits->effort : inf;
      info.velocity = j.limits ? j.limits->velocity : inf;
      if (info.lower > info.upper) {
        throw ModelError(source + ": joint '" + j.name + "': <limit> lower " + std::to_string(info.lower) +
                         " is above upper " + std::to_string(info.upper));
      }
      model.frames_.push_back({child->name, b, Transform::Identity()});
      ReadCollisions(*child, b, Transform::Identity(), source, &model.collision_shapes_);
      model.order_.push_back(b);
      visit(*child, b, Transform::Identity());
    }
  };
  model.order_.push_back(0);
  visit(*root, 0, Transform::Identity());
  for (const auto& jinfo : model.joints_) {
    if (jinfo.body < 0) throw ModelError(source + ": joint '" + jinfo.name + "' is not connected to the root link");
  }

  std::stable_sort(model.collision_shapes_.begin(), model.collision_shapes_.end(),
                   [](const LinkShape& a, const LinkShape& b) { return a.body < b.body; });

  model.total_mass_ = 0;
  for (auto& b : model.bodies_) {
    model.total_mass_ += b.inertia.m;
    b.com_B = b.inertia.Com();
    b.I_com_B = b.inertia.RotationalInertiaAboutCom();
    b.origin_rotation_identity = b.X_parent_joint.R.isIdentity(0.0);
    for (int k = 0; k < 3; ++k)
      if (b.axis == Vector3d::Unit(k)) b.axis_index = k;
  }
  std::vector<std::string> names;
  for (const auto& j : model.joints_) names.push_back(j.name);
  model.joint_name_hash_ = JointNameHash(names);

  // Humanoid layout by conventional names, when present.
  auto frame_of = [&](const std::string& n) { return model.FindFrame(n); };
  bool ok = frame_of("imu") >= 0;
  const char* sides[2] = {"l_", "r_"};
  const char* contacts[4] = {"toe_left", "toe_right", "heel_left", "heel_right"};
  for (int f = 0; f < 2 && ok; ++f) {
    const int sole = frame_of(std::string(sides[f]) + "sole");
    ok = sole >= 0;
    for (int c = 0; c < 4 && ok; ++c) ok = frame_of(std::string(sides[f]) + contacts[c]) >= 0;
  }
  if (ok) {
    HumanoidLayout& h = model.humanoid_;
    h.imu_frame = frame_of("imu");
    std::vector<bool> in_leg(model.joints_.size(), false);
    for (int f = 0; f < 2; ++f) {
      h.sole_frame[f] = frame_of(std::string(sides[f]) + "sole");
      for (int c = 0; c < 4; ++c) h.contact_frame[f][c] = frame_of(std::string(sides[f]) + contacts[c]);
      h.foot_body[f] = model.frames_[h.sole_frame[f]].body;
      for (int b = h.foot_body[f]; b > 0; b = model.bodies_[b].parent) {
        h.leg_joints[f].insert(h.leg_joints[f].begin(), model.bodies_[b].joint);
        in_leg[model.bodies_[b].joint] = true;
      }
    }
    for (int j = 0; j < model.nj(); ++j)
      if (!in_leg[j]) h.upper_body_joints.push_back(j);
    model.has_humanoid_ = true;
  }
  return model;
}

int Model::FindBody(std::string_view name) const {
  for (int i = 0; i < nb(); ++i)
    if (bodies_[i].name == name) return i;
  return -1;
}

int Model::FindJoint(std::string_view name) const {
  for (int i = 0; i < nj(); ++i)
    if (joints_[i].name == name) return i;
  return -1;
}

int Model::FindFrame(std::string_view name) const {
  for (int i = 0; i < static_cast<int>(frames_.size()); ++i)
    if (frames_[i].name == name) return i;
  return -1;
}

int Model::GetFrame(std::string_view name) const {
  const int f = FindFrame(name);
  if (f < 0) throw ModelError("model has no frame '" + std::string(name) + "'");
  return f;
}

const HumanoidLayout& Model::humanoid() const {
  if (!has_humanoid_) {
    throw ModelError("model lacks the humanoid frames (imu, l_/r_sole, l_/r_toe_left/toe_right/heel_left/heel_right)");
  }
  return humanoid_;
}

Eigen::VectorXd Model::NeutralConfiguration() const {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(nq());
  q(6) = 1.0;  // quaternion w
  return q;
}

Model Model::WithScaledMass(int body, double scale) const {
  if (body < 0 || body >= nb()) throw ModelError("WithScaledMass: no body " + std::to_string(body));
  if (!(scale > 0)) throw ModelError("WithScaledMass: scale must be positive, got " + std::to_string(scale));
  Model m = *this;
  Body& b = m.bodies_[body];
  m.total_mass_ -= b.inertia.m;
  b.inertia.m *= scale;
  b.inertia.h *= scale;
  b.inertia.I_O *= scale;
  b.I_com_B *= scale;
  m.total_mass_ += b.inertia.m;
  return m;
}

Data::Data(const Model& model)
    : X_WB(model.nb()),
      S(model.nb(), Vector6d::Zero()),
      V(model.nb(), Vector6d::Zero()),
      A(model.nb(), Vector6d::Zero()),
      A_bias(model.nb(), Vector6d::Zero()),
      F(model.nb(), Vector6d::Zero()),
      I_W(model.nb()),
      Ic_W(model.nb()),
      tau(Eigen::VectorXd::Zero(model.nj())),
      base_wrench(Vector6d::Zero()),
      M(Eigen::MatrixXd::Zero(model.nv(), model.nv())),
      Ag(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv())),
      Agdot_v(Vector6d::Zero()),
      h_c(Vector6d::Zero()),
      J_com(Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, model.nv())),
      vdot(Eigen::VectorXd::Zero(model.nv())),
      scratch_nv(Eigen::VectorXd::Zero(model.nv())),
      llt(model.nv()) {}

}  // namespace toehold::model
