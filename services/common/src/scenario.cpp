#include "toehold/services/scenario.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "toehold/model/algorithms.hpp"
#include "toehold/services/robot_messages.hpp"

#ifndef TOEHOLD_SCENARIO_DIR
#define TOEHOLD_SCENARIO_DIR ""
#endif

namespace toehold::services {

namespace {

// A YAML mapping with its path for messages; refuses keys it was not asked about.
class Section {
 public:
  Section(YAML::Node node, std::string source, std::string path)
      : node_(std::move(node)), source_(std::move(source)), path_(std::move(path)) {
    if (Present(node_) && !node_.IsMap()) Fail(path_.empty() ? "top level" : path_, "a mapping");
  }

  bool Has(const std::string& key) const { return Present(node_) && Present(node_[key]); }
  // Absent keys and explicit nulls both count as "not given".
  static bool Present(const YAML::Node& n) { return n.IsDefined() && !n.IsNull(); }

  [[noreturn]] void Fail(const std::string& key, const std::string& expected, const std::string& got = {}) const {
    std::string msg = source_ + ": " + key + ": expected " + expected;
    if (!got.empty()) msg += ", got " + got;
    throw ScenarioError(msg);
  }

  std::string KeyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  YAML::Node Raw(const std::string& key) {
    used_.insert(key);
    return Present(node_) ? node_[key] : YAML::Node(YAML::NodeType::Undefined);
  }

  Section Child(const std::string& key) { return Section(Raw(key), source_, KeyPath(key)); }

  double Number(const std::string& key, std::optional<double> fallback, double lo = -INFINITY, double hi = INFINITY) {
    YAML::Node n = Raw(key);
    if (!Present(n)) {
      if (!fallback) Fail(KeyPath(key), "a number (required field is missing)");
      return *fallback;
    }
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(KeyPath(key), "a number", "'" + Text(n) + "'");
    }
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream range;
      range << "a finite number in [" << lo << ", " << hi << "]";
      Fail(KeyPath(key), range.str(), Text(n));
    }
    return v;
  }

  int Integer(const std::string& key, std::optional<int> fallback, int lo, int hi) {
    const double v = Number(key, fallback ? std::optional<double>(*fallback) : std::nullopt, lo, hi);
    if (v != std::floor(v)) Fail(KeyPath(key), "a whole number", std::to_string(v));
    return static_cast<int>(v);
  }

  std::string String(const std::string& key, std::optional<std::string> fallback) {
    YAML::Node n = Raw(key);
    if (!Present(n)) {
      if (!fallback) Fail(KeyPath(key), "a string (required field is missing)");
      return *fallback;
    }
    if (!n.IsScalar()) Fail(KeyPath(key), "a string");
    return n.as<std::string>();
  }

  bool Bool(const std::string& key, bool fallback) {
    YAML::Node n = Raw(key);
    if (!Present(n)) return fallback;
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(KeyPath(key), "true or false", "'" + Text(n) + "'");
    }
  }

  Eigen::Vector3d Vector(const std::string& key, std::optional<Eigen::Vector3d> fallback) {
    YAML::Node n = Raw(key);
    if (!Present(n)) {
      if (!fallback) Fail(KeyPath(key), "a list of 3 numbers (required field is missing)");
      return *fallback;
    }
    if (!n.IsSequence() || n.size() != 3) Fail(KeyPath(key), "a list of 3 numbers", "'" + Text(n) + "'");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      try {
        v(i) = n[i].as<double>();
      } catch (const YAML::Exception&) {
        Fail(KeyPath(key) + "[" + std::to_string(i) + "]", "a number", "'" + Text(n[i]) + "'");
      }
      if (!std::isfinite(v(i))) Fail(KeyPath(key) + "[" + std::to_string(i) + "]", "a finite number");
    }
    return v;
  }

  // Every key present must have been read.
  void Done(const std::string& allowed) const {
    if (!Present(node_)) return;
    for (const auto& kv : node_) {
      const std::string k = kv.first.as<std::string>();
      if (!used_.count(k)) Fail(KeyPath(k), "no such key (known here: " + allowed + ")", "unknown key '" + k + "'");
    }
  }

  // The mapping, or an undefined node when the section is absent.
  YAML::Node node() const { return Present(node_) ? node_ : YAML::Node(YAML::NodeType::Undefined); }
  const std::string& source() const { return source_; }

  static std::string Text(const YAML::Node& n) {
    std::ostringstream os;
    os << n;
    return os.str();
  }

 private:
  YAML::Node node_;
  std::string source_, path_;
  std::set<std::string> used_;
};

plant::NoiseConfig ReadNoise(Section s) {
  plant::NoiseConfig n;
  n.stddev = s.Number("stddev", 0.0, 0.0);
  n.bias = s.Number("bias", 0.0);
  s.Done("stddev, bias");
  return n;
}

}  // namespace

Eigen::Vector2d StartPelvisXy(const Scenario& scenario) {
  const Eigen::VectorXd& q = scenario.plant.initial_q;
  return q.size() >= 2 ? Eigen::Vector2d(q(0), q(1)) : Eigen::Vector2d::Zero();
}

void ConfigureEstimator(const Scenario& scenario, estimator::EstimatorConfig& config) {
  config.initial_pelvis_xy = StartPelvisXy(scenario);
  config.imu_orientation_noise = scenario.plant.noise.imu_orientation.stddev;
  config.gyro_noise = scenario.plant.noise.imu_angular_velocity.stddev;
}

std::string ScenarioPath(const std::string& name_or_path) {
  if (name_or_path.find('/') != std::string::npos || name_or_path.ends_with(".yaml")) return name_or_path;
  return std::string(TOEHOLD_SCENARIO_DIR) + "/" + name_or_path + ".yaml";
}

namespace {

std::string ReadFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  struct stat st {};
  if (!in || (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)))
    throw ScenarioError(path + ": cannot read the " + what);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// yaml-cpp keeps both entries of a repeated key and every lookup finds the
// first, so a second `model_mismatch:` below an empty first one would be
// dropped without a word. YAML 1.2 says keys in a mapping are unique: refuse.
void RefuseDuplicateKeys(const YAML::Node& node, const std::string& source, const std::string& path) {
  if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) RefuseDuplicateKeys(node[i], source, path + "[" + std::to_string(i) + "]");
    return;
  }
  if (!node.IsMap()) return;
  std::set<std::string> seen;
  for (const auto& kv : node) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "<non-scalar key>";
    const std::string here = path.empty() ? key : path + "." + key;
    if (!seen.insert(key).second)
      throw ScenarioError(source + ":" + std::to_string(kv.first.Mark().line + 1) + ": key '" + here +
                          "' appears twice in one mapping (expected each key once; yaml-cpp would use the first)");
    RefuseDuplicateKeys(kv.second, source, here);
  }
}

YAML::Node ParseYaml(const std::string& text, const std::string& source, const std::string& what) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(source + ": not valid YAML: " + e.what());
  }
  if (!root || root.IsNull()) throw ScenarioError(source + ": the " + what + " is empty");
  RefuseDuplicateKeys(root, source, "");
  return root;
}

}  // namespace

Scenario LoadScenario(const std::string& path, const model::Model& model) {
  Scenario s = ParseScenario(ReadFile(path, "scenario file"), path, model);
  s.path = path;
  return s;
}

std::string OverrideScenario(const std::string& text, const std::vector<std::string>& assignments,
                             const std::string& source) {
  YAML::Node root = ParseYaml(text, source, "scenario file");
  for (const std::string& a : assignments) {
    const size_t eq = a.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == a.size()) {
      throw ScenarioError(source + ": override '" + a + "': expected key.path=value");
    }
    std::vector<std::string> keys;
    std::stringstream path(a.substr(0, eq));
    for (std::string k; std::getline(path, k, '.');) {
      if (k.empty()) throw ScenarioError(source + ": override '" + a + "': empty key in the path");
      keys.push_back(k);
    }
    YAML::Node value;
    try {
      value = YAML::Load(a.substr(eq + 1));
    } catch (const YAML::ParserException& e) {
      throw ScenarioError(source + ": override '" + a + "': the value is not valid YAML: " + e.what());
    }
    // A list entry by its index in the path (the key as a number, inside the list).
    auto index_in = [&](const YAML::Node& list, const std::string& key) {
      size_t index = 0;
      try {
        index = std::stoul(key);
      } catch (const std::exception&) {
        throw ScenarioError(source + ": override '" + a + "': expected a list index at '" + key + "'");
      }
      if (index >= list.size()) {
        throw ScenarioError(source + ": override '" + a + "': index " + key + " past the list's " +
                            std::to_string(list.size()) + " entries");
      }
      return index;
    };
    // Walk down with fresh handles (yaml-cpp's operator[] on a held node rebinds it).
    std::vector<YAML::Node> chain{root};
    for (size_t i = 0; i + 1 < keys.size(); ++i) {
      YAML::Node parent = chain.back();
      if (parent.IsScalar())
        throw ScenarioError(source + ": override '" + a + "': no section to find '" + keys[i] + "' in (a value)");
      chain.push_back(parent.IsSequence() ? parent[index_in(parent, keys[i])] : parent[keys[i]]);
    }
    YAML::Node parent = chain.back();
    if (parent.IsScalar())
      throw ScenarioError(source + ": override '" + a + "': the parent of '" + keys.back() + "' is a value");
    if (parent.IsSequence()) {
      parent[index_in(parent, keys.back())] = value;
    } else {
      parent[keys.back()] = value;
    }
  }
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

Scenario LoadScenario(const std::string& path, const model::Model& model, const std::vector<std::string>& assignments) {
  if (assignments.empty()) return LoadScenario(path, model);
  std::string source = path + " with";
  for (const std::string& a : assignments) source += " " + a;
  Scenario s = ParseScenario(OverrideScenario(ReadFile(path, "scenario file"), assignments, path), source, model);
  s.path = path;
  return s;
}

FootstepPlan LoadFootstepPlan(const std::string& path) {
  return ParseFootstepPlan(ReadFile(path, "footstep plan"), path);
}

FootstepPlan ParseFootstepPlan(const std::string& text, const std::string& source) {
  Section top(ParseYaml(text, source, "footstep plan"), source, "");
  FootstepPlan plan;
  plan.swing_time = top.Number("swing_time", 0.0, 0.0, 5.0);
  YAML::Node list = top.Raw("footsteps");
  if (!Section::Present(list) || !list.IsSequence() || list.size() == 0 || list.size() > kMaxFootsteps) {
    top.Fail("footsteps", "a list of 1 to " + std::to_string(kMaxFootsteps) + " footsteps");
  }
  for (size_t i = 0; i < list.size(); ++i) {
    Section f(list[i], source, "footsteps[" + std::to_string(i) + "]");
    planner::Footstep step;
    const std::string side = f.String("side", std::nullopt);
    if (side != "left" && side != "right") f.Fail(f.KeyPath("side"), "'left' or 'right'", "'" + side + "'");
    step.foot = side == "left" ? 0 : 1;
    if (!plan.steps.empty() && plan.steps.back().foot == step.foot)
      f.Fail(f.KeyPath("side"), "the other foot than the step before", "'" + side + "'");
    step.sole = f.Vector("position", std::nullopt);
    step.yaw = f.Number("yaw", 0.0, -M_PI, M_PI);
    f.Done("side, position, yaw");
    plan.steps.push_back(step);
  }
  top.Done("swing_time, footsteps");
  return plan;
}

Scenario ParseScenario(const std::string& text, const std::string& source, const model::Model& model) {
  Section top(ParseYaml(text, source, "scenario file"), source, "");
  Scenario sc;
  sc.name = top.String("name", std::nullopt);
  sc.description = top.String("description", std::string());
  // `duration: auto`: until the walk has ended (Scenario::walk_end) and the
  // robot has stood kSettleAfterWalk on its last footsteps.
  const bool auto_duration =
      top.Has("duration") && top.node()["duration"].IsScalar() && top.node()["duration"].Scalar() == "auto";
  if (auto_duration) {
    top.Raw("duration");
  } else {
    sc.duration = top.Number("duration", std::nullopt, 0.001, 3600);
  }
  plant::PlantConfig& pc = sc.plant;

  {
    Section world = top.Child("world");
    const std::string ground = world.String("ground", std::nullopt);
    if (ground != "flat" && ground != "stairs") world.Fail("world.ground", "'flat' or 'stairs'", "'" + ground + "'");
    pc.stairs = ground == "stairs";
    if (pc.stairs) {
      Section st = world.Child("stairs");
      if (!st.node().IsDefined()) world.Fail("world.stairs", "a mapping with tread, rise, count (ground is 'stairs')");
      pc.stairs_config.tread = st.Number("tread", std::nullopt, 0.05, 2.0);
      pc.stairs_config.rise = st.Number("rise", std::nullopt, 0.0, 1.0);
      pc.stairs_config.count = st.Integer("count", std::nullopt, 1, 100);
      pc.stairs_config.start_x = st.Number("start_x", 0.2, -10, 10);
      pc.stairs_config.width = st.Number("width", 1.5, 0.2, 20);
      st.Done("tread, rise, count, start_x, width");
    } else if (world.Has("stairs")) {
      world.Fail("world.stairs", "no stairs section when ground is 'flat'");
    }
    pc.gravity = world.Bool("gravity", true);
    world.Done("ground, stairs, gravity");
  }
  {
    Section c = top.Child("contact");
    pc.contact.stiffness = c.Number("stiffness", pc.contact.stiffness, 1e3, 1e9);
    pc.contact.damping = c.Number("damping", pc.contact.damping, 0, 1e7);
    pc.contact.friction = c.Number("friction", pc.contact.friction, 0, 10);
    const std::string non_foot = c.String("non_foot", "collide");
    if (non_foot != "collide" && non_foot != "detect")
      c.Fail(c.KeyPath("non_foot"), "'collide' or 'detect'", "'" + non_foot + "'");
    pc.contact.non_foot_collide = non_foot == "collide";
    c.Done("stiffness, damping, friction, non_foot");
  }
  {
    Section s = top.Child("solver");
    pc.solver.quickstep_iterations = s.Integer("quickstep_iterations", pc.solver.quickstep_iterations, 1, 1000);
    pc.solver.substep = s.Number("substep", pc.solver.substep, 1e-6, 1e-3);
    const double per_tick = 1e-3 / pc.solver.substep;
    if (std::abs(per_tick - std::round(per_tick)) > 1e-9) {
      s.Fail("solver.substep", "a divisor of the 1 ms control period", std::to_string(pc.solver.substep));
    }
    pc.solver.substeps_per_tick = static_cast<int>(std::lround(per_tick));
    pc.solver.seed = static_cast<uint32_t>(s.Integer("seed", 1, 0, 1 << 30));
    s.Done("quickstep_iterations, substep, seed");
  }
  {
    Section r = top.Child("robot");
    Eigen::VectorXd q = model.NeutralConfiguration();
    Section joints = r.Child("joints");
    if (joints.node().IsDefined()) {
      for (const auto& kv : joints.node()) {
        const std::string name = kv.first.as<std::string>();
        const int j = model.FindJoint(name);
        if (j < 0) joints.Fail("robot.joints." + name, "a joint name of the URDF", "unknown joint '" + name + "'");
        const auto& info = model.joints()[j];
        q(model::Model::PositionIndex(j)) = joints.Number(name, std::nullopt, info.lower, info.upper);
      }
    }
    const Eigen::Vector3d rpy = r.Vector("pelvis_rpy", Eigen::Vector3d::Zero());
    model::Transform X;
    X.R = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
    YAML::Node pos = r.Raw("pelvis_position");
    Eigen::Vector3d p(0, 0, 0);
    bool auto_z = true;
    if (Section::Present(pos)) {
      if (!pos.IsSequence() || pos.size() != 3) r.Fail("robot.pelvis_position", "[x, y, z] with z a number or 'auto'");
      try {
        p.x() = pos[0].as<double>();
        p.y() = pos[1].as<double>();
        if (pos[2].as<std::string>() != "auto") {
          p.z() = pos[2].as<double>();
          auto_z = false;
        }
      } catch (const YAML::Exception&) {
        r.Fail("robot.pelvis_position", "[x, y, z] with z a number or 'auto'", "'" + Section::Text(pos) + "'");
      }
    }
    X.p = p;
    model::SetBasePose(q, X);
    if (auto_z) {
      // Put the lowest contact point of either foot on the ground (z = 0),
      // pressed in by its share of the weight so the start is at rest.
      model::Data d(model);
      model::CalcForwardKinematics(model, d, q);
      double lowest = INFINITY;
      const auto& hl = model.humanoid();
      for (int f = 0; f < 2; ++f)
        for (int c = 0; c < 4; ++c) lowest = std::min(lowest, model::FramePose(model, d, hl.contact_frame[f][c]).p.z());
      q(2) -= lowest + model.total_mass() * 9.81 / (8 * pc.contact.stiffness);
    }
    pc.initial_q = q;
    // Initial pelvis velocity (an ICP error at the start): the whole robot moves with it.
    const Eigen::Vector3d vel = r.Vector("pelvis_velocity", Eigen::Vector3d::Zero());
    pc.initial_v = Eigen::VectorXd::Zero(model.nv());
    pc.initial_v.segment<3>(3) = vel;  // no rotation: the world-origin velocity equals the pelvis velocity
    r.Done("pelvis_position, pelvis_rpy, pelvis_velocity, joints");
  }
  {
    Section s = top.Child("sensors");
    pc.noise.seed = static_cast<uint64_t>(s.Integer("seed", 1, 0, 1 << 30));
    auto noise = [&](const char* key, plant::NoiseConfig& out) {
      Section n = s.Child(key);
      if (n.node().IsDefined()) out = ReadNoise(std::move(n));
    };
    noise("joint_position", pc.noise.joint_position);
    noise("joint_velocity", pc.noise.joint_velocity);
    noise("joint_torque", pc.noise.joint_torque);
    noise("imu_orientation", pc.noise.imu_orientation);
    noise("imu_angular_velocity", pc.noise.imu_angular_velocity);
    noise("imu_linear_acceleration", pc.noise.imu_linear_acceleration);
    noise("foot_force", pc.noise.foot_force);
    s.Done(
        "seed, joint_position, joint_velocity, joint_torque, imu_orientation, imu_angular_velocity, "
        "imu_linear_acceleration, foot_force");
  }
  {
    YAML::Node list = top.Raw("perturbations");
    if (Section::Present(list) && !list.IsSequence()) top.Fail("perturbations", "a list");
    for (size_t i = 0; Section::Present(list) && i < list.size(); ++i) {
      Section p(list[i], source, "perturbations[" + std::to_string(i) + "]");
      plant::PerturbationConfig pert;
      pert.body = p.String("body", std::nullopt);
      if (model.FindBody(pert.body) < 0) p.Fail(p.KeyPath("body"), "a moving link of the URDF", "'" + pert.body + "'");
      pert.start = p.Number("start", std::nullopt, 0, 3600);
      pert.duration = p.Number("duration", std::nullopt, 0, 60);
      // The force as a vector, or (a sweep's axes) a horizontal push by
      // magnitude and heading (deg from the world's +x toward +y).
      Eigen::Vector3d force = p.Vector("force", Eigen::Vector3d::Zero());
      if (p.Has("force_magnitude") || p.Has("force_heading")) {
        if (p.Has("force")) p.Fail(p.KeyPath("force"), "either force or force_magnitude and force_heading", "both");
        const double magnitude = p.Number("force_magnitude", std::nullopt, 0, 1e5);
        const double heading = p.Number("force_heading", std::nullopt, -360, 360) * M_PI / 180;
        force = Eigen::Vector3d(magnitude * std::cos(heading), magnitude * std::sin(heading), 0);
      }
      pert.wrench << p.Vector("torque", Eigen::Vector3d::Zero()), force;
      p.Done("body, start, duration, force, force_magnitude, force_heading, torque");
      pc.perturbations.push_back(pert);
    }
  }
  {
    YAML::Node list = top.Raw("model_mismatch");
    if (Section::Present(list) && !list.IsSequence()) top.Fail("model_mismatch", "a list");
    for (size_t i = 0; Section::Present(list) && i < list.size(); ++i) {
      Section m(list[i], source, "model_mismatch[" + std::to_string(i) + "]");
      plant::MassScale s;
      s.link = m.String("link", std::nullopt);
      if (model.FindBody(s.link) < 0) m.Fail(m.KeyPath("link"), "a moving link of the URDF", "'" + s.link + "'");
      if (!m.Has("mass_scale") && !m.Has("contact_offset"))
        m.Fail(m.KeyPath("mass_scale"), "mass_scale or contact_offset (or both)");
      s.scale = m.Number("mass_scale", 1.0, 0.1, 10);
      if (m.Has("contact_offset")) {
        // A foot's four contact points where the plant has them, off the URDF's (foot body axes).
        const int body = model.FindBody(s.link);
        int foot = -1;
        for (int f = 0; f < 2 && model.has_humanoid_layout(); ++f) {
          if (model.humanoid().foot_body[f] == body) foot = f;
        }
        if (foot < 0)
          m.Fail(m.KeyPath("contact_offset"), "a foot link (contact points are on the feet)", "'" + s.link + "'");
        const Eigen::Vector3d offset = m.Vector("contact_offset", std::nullopt);
        if (!(offset.norm() <= 0.05))
          m.Fail(m.KeyPath("contact_offset"), "an offset of at most 0.05 m", std::to_string(offset.norm()) + " m");
        pc.contact_offset[static_cast<size_t>(foot)] += offset;
      }
      m.Done("link, mass_scale, contact_offset");
      if (s.scale != 1.0) pc.mass_scale.push_back(s);
    }
  }
  {
    Section w = top.Child("walking");
    planner::WalkingConfig& wc = sc.walking;
    wc.stairs = pc.stairs;
    wc.stairs_geometry = {pc.stairs_config.tread, pc.stairs_config.rise, pc.stairs_config.start_x,
                          pc.stairs_config.count};
    if (w.node().IsDefined()) {
      wc.steps = w.Integer("steps", std::nullopt, 0, 1000);
      if (pc.stairs && wc.steps > pc.stairs_config.count) {
        w.Fail(w.KeyPath("steps"), "at most world.stairs.count (" + std::to_string(pc.stairs_config.count) + ")",
               std::to_string(wc.steps));
      }
      sc.start_time = w.Number("start_time", std::nullopt, 0, 3600);
      if (!auto_duration && sc.start_time >= sc.duration)
        w.Fail(w.KeyPath("start_time"), "less than duration", std::to_string(sc.start_time));
      wc.swing_time = w.Number("swing_time", wc.swing_time, 0.1, 5);
      wc.swing_speed_max = w.Number("swing_speed_max", wc.swing_speed_max, 0.0, 10.0);
      wc.swing_lift_speed_max = w.Number("swing_lift_speed_max", wc.swing_lift_speed_max, 0.0, 10.0);
      wc.transfer_time = w.Number("transfer_time", wc.transfer_time, 0.05, 5);
      wc.transfer_cop_reach = w.Number("transfer_cop_reach", wc.transfer_cop_reach, 0, 1);
      // Backward steps plan the toe-off, the pseudo-CMP and the touchdown ICP
      // as forward ones (measured: -0.2 m steps fell at the third footstep,
      // -0.15 m ones without toe-off at reach at the fifth): refused, not
      // walked into a fall. One range check, so that -0.8 and -0.2 get the same answer.
      wc.step_length = w.Number("step_length", wc.step_length);
      if (!(wc.step_length >= 0 && wc.step_length <= 0.6))
        w.Fail(w.KeyPath("step_length"),
               "a forward step, 0 to 0.6 m (walking backward is not supported: toe-off, pseudo-CMP and touchdown ICP "
               "are planned for forward steps)",
               Section::Text(w.node()["step_length"]));
      if (pc.stairs && w.Has("step_length"))
        w.Fail(w.KeyPath("step_length"), "no step_length on stairs (tread sets it)");
      wc.step_width = w.Number("step_width", wc.step_width, 0, 0.6);
      wc.com_height = w.Number("com_height", wc.com_height, 0.5, 1.3);
      wc.height_start_fraction = w.Number("height_start_fraction", wc.height_start_fraction, 0, 1);
      wc.com_behind_toe = w.Number("com_behind_toe", wc.com_behind_toe, -0.3, 0.3);
      wc.orbital_energy_limit = w.Number("orbital_energy_limit", wc.orbital_energy_limit, 0, 10);
      wc.pcmp_back = w.Number("pcmp_back", wc.pcmp_back, 0, 0.2);
      wc.pcmp_back_flat = w.Number("pcmp_back_flat", wc.pcmp_back_flat, 0, 0.2);
      wc.swing_clearance = w.Number("swing_clearance", wc.swing_clearance, 0, 0.5);
      wc.swing_waypoint_back = w.Number("swing_waypoint_back", wc.swing_waypoint_back, 0, 0.5);
      wc.swing_pitch = w.Number("swing_pitch", wc.swing_pitch, -0.8, 0.8);
      wc.trailing_pitch = w.Number("trailing_pitch", wc.trailing_pitch, -0.8, 1.2);
      wc.toe_margin = w.Number("toe_margin", wc.toe_margin, 0, 0.1);
      wc.touchdown_min_fraction = w.Number("touchdown_min_fraction", wc.touchdown_min_fraction, 0, 1);
      wc.step_timing = w.Bool("step_timing", wc.step_timing);
      wc.step_timing_gain = w.Number("step_timing_gain", wc.step_timing_gain, 0, 100);
      wc.step_timing_rate_min = w.Number("step_timing_rate_min", wc.step_timing_rate_min, 0.1, 1);
      wc.step_timing_wait_lag = w.Number("step_timing_wait_lag", wc.step_timing_wait_lag, 0, 0.1);
      wc.step_timing_rate_max = w.Number("step_timing_rate_max", wc.step_timing_rate_max, 1, 5);
      wc.toes_only_on_stairs = w.Bool("toes_only_on_stairs", wc.toes_only_on_stairs);
      wc.close_at_top = w.Bool("close_at_top", wc.close_at_top);
      const std::string profile = w.String("height_profile", "paper");
      if (profile != "paper" && profile != "pitch_line")
        w.Fail(w.KeyPath("height_profile"), "'paper' or 'pitch_line'", "'" + profile + "'");
      wc.height_profile = profile == "pitch_line" ? planner::HeightProfile::kPitchLine : planner::HeightProfile::kPaper;
      wc.icp_gate_along = w.Number("icp_gate_along", wc.icp_gate_along, 1e-4, 1.0);
      wc.icp_gate_across = w.Number("icp_gate_across", wc.icp_gate_across, 1e-4, 1.0);
      wc.icp_gate_wait = w.Number("icp_gate_wait", wc.icp_gate_wait, 0.0, 5.0);
      wc.toe_off_fraction = w.Number("toe_off_fraction", wc.toe_off_fraction, 0.0, 1.0);
      wc.toe_off_at_reach = w.Bool("toe_off_at_reach", wc.toe_off_at_reach);
      wc.stance_knee_min = w.Number("stance_knee_min", wc.stance_knee_min, 0.0, 1.4);
      wc.toe_pitch_max = w.Number("toe_pitch_max", wc.toe_pitch_max, 0.1, 1.4);
      wc.fall_height_error = w.Number("fall_height_error", wc.fall_height_error, 0.05, 2.0);
      wc.fall_pelvis_tilt = w.Number("fall_pelvis_tilt", wc.fall_pelvis_tilt, 0.1, 3.2);
      wc.torso_lean_fraction = w.Number("torso_lean_fraction", wc.torso_lean_fraction, 0.0, 1.0);
      wc.step_adjustment = w.Bool("step_adjustment", wc.step_adjustment);
      wc.step_adjust_cop_fraction = w.Number("step_adjust_cop_fraction", wc.step_adjust_cop_fraction, 0.0, 1.0);
      wc.step_adjust_max_along = w.Number("step_adjust_max_along", wc.step_adjust_max_along, 0.0, 0.5);
      wc.step_adjust_max_outward = w.Number("step_adjust_max_outward", wc.step_adjust_max_outward, 0.0, 0.5);
      wc.step_adjust_max_inward = w.Number("step_adjust_max_inward", wc.step_adjust_max_inward, 0.0, 0.2);
      wc.step_adjust_freeze = w.Number("step_adjust_freeze", wc.step_adjust_freeze, 0.0, 5.0);
      wc.step_adjust_tread_margin = w.Number("step_adjust_tread_margin", wc.step_adjust_tread_margin, 0.0, 0.3);
      w.Done(
          "steps, start_time, swing_time, swing_speed_max, swing_lift_speed_max, transfer_time, step_length, "
          "step_width, com_height, "
          "height_start_fraction, "
          "com_behind_toe, orbital_energy_limit, pcmp_back, pcmp_back_flat, swing_clearance, swing_waypoint_back, "
          "swing_pitch, "
          "trailing_pitch, toe_margin, touchdown_min_fraction, step_timing, step_timing_gain, step_timing_rate_min, "
          "step_timing_wait_lag, "
          "step_timing_rate_max, toes_only_on_stairs, close_at_top, height_profile, "
          "icp_gate_along, "
          "icp_gate_across, icp_gate_wait, toe_off_fraction, toe_off_at_reach, stance_knee_min, toe_pitch_max, "
          "fall_height_error, "
          "fall_pelvis_tilt, "
          "torso_lean_fraction, "
          "step_adjustment, step_adjust_cop_fraction, step_adjust_max_along, step_adjust_max_outward, "
          "step_adjust_max_inward, "
          "step_adjust_freeze, step_adjust_tread_margin");
    }
  }
  top.Done(
      "name, description, duration, world, contact, solver, robot, sensors, perturbations, model_mismatch, walking");
  if (sc.start_time >= 0 && sc.walking.steps > 0 && model.has_humanoid_layout()) {
    // The walk the planner will plan at the start command, from the feet where the robot starts.
    model::Data d(model);
    model::CalcForwardKinematics(model, d, pc.initial_q);
    planner::PlannerInput in;
    for (int f = 0; f < 2; ++f) in.feet[f] = model::FramePose(model, d, model.humanoid().sole_frame[f]);
    in.pelvis = model::BasePose(pc.initial_q);
    planner::PlannerConfig config;
    config.walking = sc.walking;
    try {
      sc.walk_end = sc.start_time + planner::Planner(model, config).NominalWalkTime(in);
    } catch (const std::invalid_argument& e) {
      top.Fail("walking", "a walk the planner takes", e.what());
    }
  }
  if (auto_duration) {
    if (!(sc.walk_end > 0))
      top.Fail("duration", "a number ('auto' runs a walk to its end: walking.steps > 0, a start_time)", "'auto'");
    sc.duration = std::min(sc.walk_end + kSettleAfterWalk, 3600.0);
  }
  return sc;
}

std::string DurationWarning(const Scenario& scenario, double duration) {
  if (!(scenario.walk_end > duration)) return {};
  return fmt::format(
      "the run ends at {:.2f} s, before the walk's nominal end at {:.2f} s: it may stop mid-walk, and its metrics "
      "then count the steps landed by then (expected a duration of at least {:.2f} s; `duration: auto` runs the walk "
      "to its end)",
      duration, scenario.walk_end, scenario.walk_end + kSettleAfterWalk);
}

}  // namespace toehold::services
