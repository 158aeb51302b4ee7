#include "toehold/plant/ode_plant.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "toehold/model/collision.hpp"

namespace toehold::plant {

using model::Transform;
using model::Vector3d;
using model::Vector6d;

namespace {

constexpr unsigned kRobotCategory = 1u, kWorldCategory = 2u;
constexpr int kMaxContactsPerPair = 4;
constexpr int kMaxContactJoints = 512;

// What a geom is: a foot contact sphere, another robot part, or the world.
struct GeomTag {
  enum Kind { kFootSphere, kRobotPart, kWorld } kind;
  int index;  // contact point 0..7 for spheres, model body for parts
};

void InitOdeOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    dInitODE2(0);
    dAllocateODEDataForThread(dAllocateMaskAll);
  });
}

Eigen::Matrix3d ToEigen(const dReal* R) {
  Eigen::Matrix3d m;
  m << R[0], R[1], R[2], R[4], R[5], R[6], R[8], R[9], R[10];
  return m;
}

void ToOde(const Eigen::Matrix3d& m, dMatrix3 R) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R[4 * r + c] = m(r, c);
    R[4 * r + 3] = 0;
  }
}

Vector3d V3(const dReal* v) { return Vector3d(v[0], v[1], v[2]); }

}  // namespace

model::Model ApplyMassScale(const model::Model& model, const std::vector<MassScale>& scales) {
  model::Model m = model;
  for (const MassScale& s : scales) {
    const int b = m.FindBody(s.link);
    if (b < 0) throw std::invalid_argument("model mismatch: no moving link named '" + s.link + "'");
    if (!(s.scale > 0)) {
      throw std::invalid_argument("model mismatch: mass scale of '" + s.link + "' must be positive, got " +
                                  std::to_string(s.scale));
    }
    m = m.WithScaledMass(b, s.scale);
  }
  return m;
}

struct OdePlant::Impl {
  dWorldID world = nullptr;
  dSpaceID space = nullptr;        // the robot's geoms
  dSpaceID world_space = nullptr;  // the environment's (static) geoms
  dJointGroupID contact_group = nullptr;
  std::vector<dBodyID> bodies;   // per model body
  std::vector<dJointID> hinges;  // per joint (wire order); body1 = parent, body2 = child
  std::vector<GeomTag> tags;     // owned tags (geom data points into this)
  std::vector<dGeomID> geoms;
  std::array<dGeomID, 8> spheres{};
  std::vector<dJointFeedback> feedback = std::vector<dJointFeedback>(kMaxContactJoints);
  std::vector<int> feedback_contact = std::vector<int>(kMaxContactJoints);  // contact point index or -1
  std::vector<Vector3d> feedback_normal = std::vector<Vector3d>(kMaxContactJoints);
  std::vector<int> feedback_body = std::vector<int>(kMaxContactJoints);
  int num_feedback = 0;
  double mu = 1, soft_erp = 0, soft_cfm = 0;
  bool non_foot_collide = true;

  // Per tick accumulators.
  std::array<Vector3d, 8> force_sum{};
  std::array<double, 8> normal_sum{};
  std::array<bool, 8> touched{};
  uint64_t non_foot_links = 0;
  uint32_t non_foot_geoms = 0;
  double non_foot_depth = 0;  // m, deepest this tick
  Eigen::VectorXd tau_sum;

  // The command being held.
  JointCommandIn command;
  Eigen::VectorXd tau_applied;  // last substep's torques

  // IMU acceleration by difference of the IMU point velocity over a tick.
  Vector3d imu_velocity_prev = Vector3d::Zero();
  Vector3d imu_acceleration = Vector3d::Zero();

  std::mt19937_64 noise_rng;
  std::vector<PerturbationConfig> perturbations;
  std::vector<int> perturbation_body;

  ~Impl() {
    if (contact_group) dJointGroupDestroy(contact_group);
    for (dGeomID g : geoms) dGeomDestroy(g);
    if (space) dSpaceDestroy(space);
    if (world_space) dSpaceDestroy(world_space);
    if (world) dWorldDestroy(world);
  }

  // The constructor's steps, in this order (ODE's collision order follows the geoms').
  void CreateWorld(const SolverConfig& sc, double gravity_z);
  void AddBodiesAndHinges(const model::Model& m, const model::Data& d);
  void AddGeom(dGeomID g, GeomTag tag, bool robot);
  void AddRobotGeoms(const model::Model& m, double r, const std::array<Vector3d, 2>& contact_offset);
  void AddEnvironment(const PlantConfig& pc);
  void SetState(const model::Model& m, model::Data& d, const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  void StartImu(const model::Model& m, const model::Data& d);

  static void NearCallback(void* self, dGeomID a, dGeomID b) { static_cast<Impl*>(self)->Collide(a, b); }

  void Collide(dGeomID a, dGeomID b) {
    const auto* ta = static_cast<const GeomTag*>(dGeomGetData(a));
    const auto* tb = static_cast<const GeomTag*>(dGeomGetData(b));
    if (ta->kind == GeomTag::kWorld) {
      std::swap(a, b);
      std::swap(ta, tb);
    }
    if (ta->kind == GeomTag::kWorld || tb->kind != GeomTag::kWorld) return;  // robot vs world only
    dContactGeom cg[kMaxContactsPerPair];
    const int n = dCollide(a, b, kMaxContactsPerPair, cg, sizeof(dContactGeom));
    if (n <= 0) return;
    if (ta->kind != GeomTag::kFootSphere) {
      for (int i = 0; i < n; ++i) non_foot_depth = std::max(non_foot_depth, static_cast<double>(cg[i].depth));
    }
    if (ta->kind != GeomTag::kFootSphere && !non_foot_collide) {
      non_foot_links |= 1ull << ta->index;  // reported, no force
      ++non_foot_geoms;
      return;
    }
    const dBodyID body = dGeomGetBody(a);
    for (int i = 0; i < n && num_feedback < kMaxContactJoints; ++i) {
      dContact c{};
      c.geom = cg[i];
      c.surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
      c.surface.mu = mu;
      c.surface.soft_erp = soft_erp;
      c.surface.soft_cfm = soft_cfm;
      const dJointID j = dJointCreateContact(world, contact_group, &c);
      dJointAttach(j, body, nullptr);
      dJointSetFeedback(j, &feedback[num_feedback]);
      // dCollide(a, b) gives normals pointing into a: out of the world, into the robot.
      feedback_normal[num_feedback] = V3(cg[i].normal);
      feedback_contact[num_feedback] = ta->kind == GeomTag::kFootSphere ? ta->index : -1;
      feedback_body[num_feedback] = ta->index;
      ++num_feedback;
    }
  }
};

// The world: ODE's solver settings and two collision spaces, so that only
// robot-vs-world pairs are ever tested.
void OdePlant::Impl::CreateWorld(const SolverConfig& sc, double gravity_z) {
  dRandSetSeed(sc.seed);  // QuickStep shuffles constraint rows with ODE's global generator
  world = dWorldCreate();
  dWorldSetGravity(world, 0, 0, gravity_z);
  dWorldSetQuickStepNumIterations(world, sc.quickstep_iterations);
  dWorldSetERP(world, sc.world_erp);
  dWorldSetCFM(world, sc.world_cfm);
  dWorldSetContactSurfaceLayer(world, 0.0);
  dWorldSetAutoDisableFlag(world, 0);
  space = dSimpleSpaceCreate(nullptr);
  world_space = dSimpleSpaceCreate(nullptr);
  dSpaceSetCleanup(space, 0);
  dSpaceSetCleanup(world_space, 0);
  contact_group = dJointGroupCreate(0);
  tags.reserve(128);  // geom data points into this vector: never reallocate
}

// One ODE body per link at its CoM with the link's orientation, placed at
// the configuration `d` holds (the neutral one: hinge angles are zero as
// built), and a hinge with the URDF's limits as stops per joint.
void OdePlant::Impl::AddBodiesAndHinges(const model::Model& m, const model::Data& d) {
  bodies.resize(static_cast<size_t>(m.nb()));
  for (int b = 0; b < m.nb(); ++b) {
    const model::Body& body = m.bodies()[b];
    dBodyID id = dBodyCreate(world);
    dMass mass;
    const auto& I = body.I_com_B;
    dMassSetParameters(&mass, body.inertia.m, 0, 0, 0, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    dBodySetMass(id, &mass);
    const Vector3d c = d.X_WB[b].Apply(body.com_B);
    dBodySetPosition(id, c.x(), c.y(), c.z());
    dMatrix3 R;
    ToOde(d.X_WB[b].R, R);
    dBodySetRotation(id, R);
    dBodySetGyroscopicMode(id, 1);
    bodies[static_cast<size_t>(b)] = id;
  }
  hinges.resize(static_cast<size_t>(m.nj()));
  for (int b = 1; b < m.nb(); ++b) {
    const model::Body& body = m.bodies()[b];
    if (body.joint_type != model::JointType::kRevolute) throw std::invalid_argument("plant: only revolute joints");
    dJointID h = dJointCreateHinge(world, nullptr);
    dJointAttach(h, bodies[static_cast<size_t>(body.parent)], bodies[static_cast<size_t>(b)]);
    const Vector3d anchor = d.X_WB[b].p;
    const Vector3d axis = d.X_WB[b].R * body.axis;
    dJointSetHingeAnchor(h, anchor.x(), anchor.y(), anchor.z());
    dJointSetHingeAxis(h, axis.x(), axis.y(), axis.z());
    // ODE measures body1 relative to body2: its angle is -q, so the URDF's
    // [lower, upper] becomes [-upper, -lower] (NOTES-ODE.md, the hinge sign trap).
    const auto& info = m.joints()[body.joint];
    dJointSetHingeParam(h, dParamLoStop, -info.upper);
    dJointSetHingeParam(h, dParamHiStop, -info.lower);
    hinges[static_cast<size_t>(body.joint)] = h;
  }
}

void OdePlant::Impl::AddGeom(dGeomID g, GeomTag tag, bool robot) {
  tags.push_back(tag);
  dGeomSetData(g, &tags.back());
  dGeomSetCategoryBits(g, robot ? kRobotCategory : kWorldCategory);
  dGeomSetCollideBits(g, robot ? kWorldCategory : kRobotCategory);
  geoms.push_back(g);
}

// The robot's collision geometry. Feet: only the paper's four contact
// points, as spheres whose lowest point is the URDF contact point (moved by
// `contact_offset`, model mismatch) when the sole is flat. Other links:
// model::LinkCollisionShapes (the URDF's <collision> boxes and capsules), which push back or are
// only detected (ContactConfig::non_foot_collide).
void OdePlant::Impl::AddRobotGeoms(const model::Model& m, double r, const std::array<Vector3d, 2>& contact_offset) {
  if (m.has_humanoid_layout()) {
    const auto& hl = m.humanoid();
    for (int f = 0; f < 2; ++f) {
      const int b = hl.foot_body[f];
      const model::Frame& sole = m.frames()[hl.sole_frame[f]];
      const Vector3d up_B = sole.X_body_frame.R.col(2);
      for (int k = 0; k < 4; ++k) {
        const model::Frame& cf = m.frames()[hl.contact_frame[f][k]];
        const Vector3d center_B =
            cf.X_body_frame.p + contact_offset[static_cast<size_t>(f)] + r * up_B - m.bodies()[b].com_B;
        dGeomID g = dCreateSphere(space, r);
        dGeomSetBody(g, bodies[static_cast<size_t>(b)]);
        dGeomSetOffsetPosition(g, center_B.x(), center_B.y(), center_B.z());
        AddGeom(g, {GeomTag::kFootSphere, 4 * f + k}, true);
        spheres[static_cast<size_t>(4 * f + k)] = g;
      }
    }
  }
  for (const model::LinkShape& shape : model::LinkCollisionShapes(m)) {
    const model::Body& body = m.bodies()[shape.body];
    dGeomID g = shape.kind == model::LinkShape::Kind::kBox
                    ? dCreateBox(space, shape.size.x(), shape.size.y(), shape.size.z())
                    : dCreateCapsule(space, shape.size.x(), shape.size.y());
    dGeomSetBody(g, bodies[static_cast<size_t>(shape.body)]);
    const Vector3d off = shape.X_body_shape.p - body.com_B;
    dGeomSetOffsetPosition(g, off.x(), off.y(), off.z());
    dMatrix3 R;
    ToOde(shape.X_body_shape.R, R);
    dGeomSetOffsetRotation(g, R);
    AddGeom(g, {GeomTag::kRobotPart, shape.body}, true);
  }
}

// The environment: the ground plane and the staircase's blocks (static geoms).
void OdePlant::Impl::AddEnvironment(const PlantConfig& pc) {
  if (!pc.ground) return;
  AddGeom(dCreatePlane(world_space, 0, 0, 1, 0), {GeomTag::kWorld, -1}, false);
  if (!pc.stairs) return;
  const auto& s = pc.stairs_config;
  if (!(s.tread > 0) || !(s.rise > 0) || s.count < 0) throw std::invalid_argument("stairs: tread, rise > 0");
  for (const StairBlock& block : StairBlocks(s)) {
    dGeomID g = dCreateBox(world_space, block.size.x(), block.size.y(), block.size.z());
    dGeomSetPosition(g, block.centre.x(), block.centre.y(), block.centre.z());
    AddGeom(g, {GeomTag::kWorld, -1}, false);
  }
}

// Every body moved to configuration q with velocity v (d: their kinematics
// on return), and the IMU point's velocity for the first tick's acceleration.
void OdePlant::Impl::SetState(const model::Model& m, model::Data& d, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& v) {
  if (q.size() != m.nq() || v.size() != m.nv()) {
    throw std::invalid_argument("initial state: expected q of " + std::to_string(m.nq()) + " and v of " +
                                std::to_string(m.nv()) + ", got " + std::to_string(q.size()) + " and " +
                                std::to_string(v.size()));
  }
  model::CalcForwardKinematics(m, d, q, v);
  for (int b = 0; b < m.nb(); ++b) {
    const dBodyID id = bodies[static_cast<size_t>(b)];
    const Vector3d c = d.X_WB[b].Apply(m.bodies()[b].com_B);
    dBodySetPosition(id, c.x(), c.y(), c.z());
    dMatrix3 R;
    ToOde(d.X_WB[b].R, R);
    dBodySetRotation(id, R);
    const Vector3d omega = d.V[b].head<3>();
    const Vector3d vc = d.V[b].tail<3>() + omega.cross(c);
    dBodySetAngularVel(id, omega.x(), omega.y(), omega.z());
    dBodySetLinearVel(id, vc.x(), vc.y(), vc.z());
  }
}

void OdePlant::Impl::StartImu(const model::Model& m, const model::Data& d) {
  if (!m.has_humanoid_layout()) return;
  const model::Transform X_WI = model::FramePose(m, d, m.humanoid().imu_frame);
  const dReal* wv = dBodyGetAngularVel(bodies[0]);
  const dReal* lv = dBodyGetLinearVel(bodies[0]);
  const Vector3d pc = V3(dBodyGetPosition(bodies[0]));
  imu_velocity_prev = V3(lv) + V3(wv).cross(X_WI.p - pc);
}

OdePlant::OdePlant(const model::Model& model, PlantConfig config)
    : model_(ApplyMassScale(model, config.mass_scale)), config_(std::move(config)), impl_(std::make_unique<Impl>()) {
  InitOdeOnce();
  const auto& sc = config_.solver;
  if (!(sc.substep > 0) || sc.substeps_per_tick <= 0 || sc.quickstep_iterations <= 0) {
    throw std::invalid_argument("solver: substep, substeps_per_tick and quickstep_iterations must be positive");
  }
  const auto& cc = config_.contact;
  if (!(cc.stiffness > 0) || !(cc.damping >= 0) || !(cc.friction >= 0)) {
    throw std::invalid_argument("contact: stiffness > 0, damping >= 0 and friction >= 0 expected");
  }
  // The paper's spring-damper per contact point as ODE soft constraints,
  // for substep h (NOTES-ODE.md): ERP = h k / (h k + c), CFM = 1 / (h k + c).
  // Both depend on h.
  const double hk = sc.substep * cc.stiffness;
  soft_erp_ = hk / (hk + cc.damping);
  soft_cfm_ = 1.0 / (hk + cc.damping);
  Impl& w = *impl_;
  w.soft_erp = soft_erp_;
  w.soft_cfm = soft_cfm_;
  w.mu = cc.friction;
  w.non_foot_collide = cc.non_foot_collide;
  w.noise_rng.seed(config_.noise.seed);
  w.tau_sum = Eigen::VectorXd::Zero(model_.nj());
  w.tau_applied = Eigen::VectorXd::Zero(model_.nj());
  w.command.mode = CommandMode::kDamping;
  w.command.tau = Eigen::VectorXd::Zero(model_.nj());

  w.CreateWorld(sc, config_.gravity ? model_.gravity().z() : 0.0);
  const Eigen::VectorXd q0 = model_.NeutralConfiguration();
  model::Data d(model_);
  model::CalcForwardKinematics(model_, d, q0);
  w.AddBodiesAndHinges(model_, d);
  w.AddRobotGeoms(model_, cc.sphere_radius, config_.contact_offset);
  w.AddEnvironment(config_);
  for (const auto& p : config_.perturbations) AddPerturbation(p);
  w.SetState(model_, d, config_.initial_q.size() ? config_.initial_q : q0,
             config_.initial_v.size() ? config_.initial_v : Eigen::VectorXd::Zero(model_.nv()));
  UpdateTruth();
  w.StartImu(model_, d);
}

OdePlant::~OdePlant() = default;

void OdePlant::AddPerturbation(const PerturbationConfig& p) {
  const int b = model_.FindBody(p.body);
  if (b < 0) throw std::invalid_argument("perturbation: no moving link named '" + p.body + "'");
  if (!(p.duration >= 0) || !p.wrench.allFinite() || !std::isfinite(p.start)) {
    throw std::invalid_argument("perturbation on '" + p.body + "': finite wrench, start and duration >= 0 expected");
  }
  impl_->perturbations.push_back(p);
  impl_->perturbation_body.push_back(b);
}

void OdePlant::WriteCommand(const JointCommandIn& cmd) {
  Impl& w = *impl_;
  w.command.mode = cmd.mode;
  w.command.damping = cmd.damping;
  if (cmd.mode == CommandMode::kTorque) {
    if (cmd.tau.size() != model_.nj() || !cmd.tau.allFinite()) {
      throw std::invalid_argument("command: expected " + std::to_string(model_.nj()) + " finite torques");
    }
    w.command.tau = cmd.tau;
  }
}

void OdePlant::Substep() {
  Impl& w = *impl_;
  const double h = config_.solver.substep;
  const double t = static_cast<double>(stamp_ns_) * 1e-9 +
                   static_cast<double>(stats_.substeps % config_.solver.substeps_per_tick) * h;
  // Actuation, clamped to the URDF effort limits.
  for (int j = 0; j < model_.nj(); ++j) {
    double tau = 0;
    switch (w.command.mode) {
      case CommandMode::kTorque:
        tau = w.command.tau(j);
        break;
      case CommandMode::kDamping:
        tau = -w.command.damping * -dJointGetHingeAngleRate(w.hinges[j]);
        break;
      case CommandMode::kOff:
        tau = 0;
        break;
    }
    const double limit = model_.joints()[j].effort;
    if (std::abs(tau) > limit) tau = std::copysign(limit, tau);
    w.tau_applied(j) = tau;
    dJointAddHingeTorque(w.hinges[j], -tau);  // body1 = parent: ODE's sign is flipped
  }
  for (size_t i = 0; i < w.perturbations.size(); ++i) {
    const auto& p = w.perturbations[i];
    if (t + 0.5 * h >= p.start && t + 0.5 * h < p.start + p.duration) {
      const dBodyID b = w.bodies[w.perturbation_body[i]];
      dBodyAddTorque(b, p.wrench(0), p.wrench(1), p.wrench(2));
      dBodyAddForce(b, p.wrench(3), p.wrench(4), p.wrench(5));
    }
  }
  w.num_feedback = 0;
  dSpaceCollide2(reinterpret_cast<dGeomID>(w.space), reinterpret_cast<dGeomID>(w.world_space), &w, &Impl::NearCallback);
  dWorldQuickStep(w.world, h);
  for (int i = 0; i < w.num_feedback; ++i) {
    const Vector3d f = V3(w.feedback[i].f1);
    const int c = w.feedback_contact[i];
    if (c >= 0) {
      w.force_sum[c] += f;
      w.normal_sum[c] += f.dot(w.feedback_normal[i]);
      w.touched[c] = true;
    } else {
      w.non_foot_links |= 1ull << w.feedback_body[i];
      ++w.non_foot_geoms;
    }
  }
  dJointGroupEmpty(w.contact_group);
  w.tau_sum += w.tau_applied;
  ++stats_.substeps;
}

int64_t OdePlant::Step() {
  Impl& w = *impl_;
  w.force_sum.fill(Vector3d::Zero());
  w.normal_sum.fill(0);
  w.touched.fill(false);
  w.non_foot_links = 0;
  w.non_foot_geoms = 0;
  w.non_foot_depth = 0;
  w.tau_sum.setZero();
  if (w.command.mode == CommandMode::kTorque) {
    for (int j = 0; j < model_.nj(); ++j)
      if (std::abs(w.command.tau(j)) > model_.joints()[j].effort) ++stats_.torque_clamps;
  }
  const int n = config_.solver.substeps_per_tick;
  for (int k = 0; k < n; ++k) Substep();
  // QuickStep's joint error: distance between each hinge's anchor as seen
  // from its two bodies, once per tick.
  double sep = 0;
  for (dJointID hj : w.hinges) {
    dVector3 a1, a2;
    dJointGetHingeAnchor(hj, a1);
    dJointGetHingeAnchor2(hj, a2);
    sep = std::max(sep, (V3(a1) - V3(a2)).norm());
  }
  stats_.last_anchor_separation = sep;
  stats_.max_anchor_separation = std::max(stats_.max_anchor_separation, sep);
  stamp_ns_ += static_cast<int64_t>(std::llround(n * config_.solver.substep * 1e9));
  UpdateTruth();
  return stamp_ns_;
}

void OdePlant::UpdateTruth() {
  Impl& w = *impl_;
  GroundTruthState& g = truth_;
  g.stamp_ns = stamp_ns_;
  const int n = std::max(1, config_.solver.substeps_per_tick);
  // Pelvis link frame from its ODE body (which sits at the CoM).
  const dBodyID pelvis = w.bodies[0];
  const Eigen::Matrix3d R = ToEigen(dBodyGetRotation(pelvis));
  const Vector3d pc = V3(dBodyGetPosition(pelvis));
  const Vector3d omega = V3(dBodyGetAngularVel(pelvis));
  const Vector3d vc = V3(dBodyGetLinearVel(pelvis));
  g.X_WP.R = R;
  g.X_WP.p = pc - R * model_.bodies()[0].com_B;
  g.V_WP << omega, vc + omega.cross(g.X_WP.p - pc);
  g.q.resize(model_.nq());
  g.v.resize(model_.nv());
  model::SetBasePose(g.q, g.X_WP);
  g.v.head<3>() = omega;
  g.v.segment<3>(3) = vc - omega.cross(pc);  // paper's v_p: velocity of the body point at the world origin
  for (int j = 0; j < model_.nj(); ++j) {
    g.q(model::Model::PositionIndex(j)) = -dJointGetHingeAngle(w.hinges[j]);
    g.v(model::Model::VelocityIndex(j)) = -dJointGetHingeAngleRate(w.hinges[j]);
  }
  Vector3d com = Vector3d::Zero(), comv = Vector3d::Zero();
  double m = 0;
  for (int b = 0; b < model_.nb(); ++b) {
    const double mb = model_.bodies()[b].inertia.m;
    com += mb * V3(dBodyGetPosition(w.bodies[b]));
    comv += mb * V3(dBodyGetLinearVel(w.bodies[b]));
    m += mb;
  }
  g.com = com / m;
  g.com_velocity = comv / m;
  for (int f = 0; f < 2; ++f) {
    const int b = model_.humanoid().foot_body[f];
    model::Transform X_WB;
    X_WB.R = ToEigen(dBodyGetRotation(w.bodies[b]));
    X_WB.p = V3(dBodyGetPosition(w.bodies[b])) - X_WB.R * model_.bodies()[b].com_B;
    g.soles[f] = X_WB * model_.frames()[model_.humanoid().sole_frame[f]].X_body_frame;
  }
  for (int c = 0; c < 8; ++c) {
    if (!w.spheres[c]) continue;
    dVector3 pos;
    const dReal* center = dGeomGetPosition(w.spheres[c]);
    pos[0] = center[0];
    pos[1] = center[1];
    pos[2] = center[2];
    const int f = c / 4;
    const Eigen::Matrix3d Rf = ToEigen(dBodyGetRotation(w.bodies[model_.humanoid().foot_body[f]]));
    const model::Frame& sole = model_.frames()[model_.humanoid().sole_frame[f]];
    g.contacts[c].position = V3(pos) - config_.contact.sphere_radius * (Rf * sole.X_body_frame.R.col(2));
    g.contacts[c].force = w.force_sum[c] / n;
    g.contacts[c].in_contact = w.touched[c];
  }
  g.non_foot_contact_links = w.non_foot_links;
  g.non_foot_contact_count = static_cast<uint32_t>(std::popcount(w.non_foot_links));
  g.non_foot_penetration = w.non_foot_depth;
  // IMU acceleration: difference of the IMU point's velocity over the tick.
  if (model_.has_humanoid_layout()) {
    const model::Frame& imu = model_.frames()[model_.humanoid().imu_frame];
    const Vector3d p_imu = g.X_WP.Apply(imu.X_body_frame.p);
    const Vector3d v_imu = vc + omega.cross(p_imu - pc);
    const double dt = n * config_.solver.substep;
    w.imu_acceleration = (v_imu - w.imu_velocity_prev) / dt;
    w.imu_velocity_prev = v_imu;
  }
}

void OdePlant::ReadSensors(SensorReading& out) {
  Impl& w = *impl_;
  const GroundTruthState& g = truth_;
  const int nj = model_.nj();
  const auto& nc = config_.noise;
  auto noisy = [&](double x, const NoiseConfig& c) {
    if (c.stddev > 0) x += std::normal_distribution<double>(0.0, c.stddev)(w.noise_rng);
    return x + c.bias;
  };
  out.stamp_ns = stamp_ns_;
  out.q.resize(nj);
  out.qd.resize(nj);
  out.tau.resize(nj);
  const int n = std::max(1, config_.solver.substeps_per_tick);
  for (int j = 0; j < nj; ++j) {
    out.q(j) = noisy(g.q(model::Model::PositionIndex(j)), nc.joint_position);
    out.qd(j) = noisy(g.v(model::Model::VelocityIndex(j)), nc.joint_velocity);
    out.tau(j) = noisy(stats_.substeps ? w.tau_sum(j) / n : 0.0, nc.joint_torque);
  }
  if (!model_.has_humanoid_layout()) return;
  const auto& hl = model_.humanoid();
  const model::Frame& imu = model_.frames()[hl.imu_frame];
  const Eigen::Matrix3d R_WI = g.X_WP.R * imu.X_body_frame.R;
  Vector3d rot_noise(noisy(0, nc.imu_orientation), noisy(0, nc.imu_orientation), noisy(0, nc.imu_orientation));
  out.imu.orientation = Eigen::Quaterniond(model::ExpSO3(rot_noise) * R_WI).normalized();
  const Vector3d w_I = R_WI.transpose() * g.V_WP.head<3>();
  const Vector3d a_I = R_WI.transpose() * (w.imu_acceleration - model_.gravity() * (config_.gravity ? 1.0 : 0.0));
  for (int k = 0; k < 3; ++k) {
    out.imu.angular_velocity(k) = noisy(w_I(k), nc.imu_angular_velocity);
    out.imu.linear_acceleration(k) = noisy(a_I(k), nc.imu_linear_acceleration);
  }
  for (int f = 0; f < 2; ++f) {
    const int fb = hl.foot_body[f];
    const dBodyID body = w.bodies[fb];
    Transform X_WF;
    X_WF.R = ToEigen(dBodyGetRotation(body));
    X_WF.p = V3(dBodyGetPosition(body)) - X_WF.R * model_.bodies()[fb].com_B;
    const Transform X_Wsole = X_WF * model_.frames()[hl.sole_frame[f]].X_body_frame;
    Vector6d W_sole_W = Vector6d::Zero();
    for (int k = 0; k < 4; ++k) {
      const ContactTruth& c = g.contacts[4 * f + k];
      const Vector3d force(noisy(c.force.x(), nc.foot_force), noisy(c.force.y(), nc.foot_force),
                           noisy(c.force.z(), nc.foot_force));
      out.feet[f].contact_normal_force[k] = c.in_contact ? std::max(0.0, w.normal_sum[4 * f + k] / n) : 0.0;
      if (nc.foot_force.stddev > 0 || nc.foot_force.bias != 0) {
        out.feet[f].contact_normal_force[k] = noisy(out.feet[f].contact_normal_force[k], nc.foot_force);
      }
      W_sole_W.head<3>() += (c.position - X_Wsole.p).cross(force);
      W_sole_W.tail<3>() += force;
    }
    out.feet[f].sole_wrench << X_Wsole.R.transpose() * W_sole_W.head<3>(), X_Wsole.R.transpose() * W_sole_W.tail<3>();
  }
}

}  // namespace toehold::plant
