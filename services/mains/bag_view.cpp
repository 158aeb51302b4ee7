// toehold-bag view: a recording -> one self-contained HTML page that replays
// the robot in three.js (deploy/tools/viewer: the page's code, bundled with
// three.js by esbuild into the page; nothing is loaded from the network).
//
// The C++ side decodes the recording and does the kinematics with the
// project's model: at the display rate it takes the base pose (the plant's
// ground truth, else the estimator's) and the recorded joint angles
// (robot_state, else the estimator's), computes every body's pose by
// forward kinematics and writes them, with the markers (CoM, ICP, their
// references, the pseudo-CMP), the contact forces, the walking state and the
// step count, as JSON; deploy/tools/viewer/build.mjs (Node.js) puts that
// JSON, the page's code and three.js into view.html.
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include "../recorder/scenario_record.hpp"
#include "bag.hpp"
#include "toehold/mcap/mcap.hpp"
#include "toehold/model/algorithms.hpp"
#include "toehold/model/collision.hpp"
#include "toehold/services/scenario.hpp"
#include "toehold/services/topics.hpp"

extern char** environ;

namespace toehold::services::bag {
namespace {

namespace fs = std::filesystem;
using model::Transform;
using model::Vector3d;
using nlohmann::json;

// 10 µm and 1e-5 of a quaternion: far below what the eye sees, and keeps the page small.
double Round5(double x) { return std::round(x * 1e5) / 1e5; }
json Xyz(double x, double y, double z) { return json::array({Round5(x), Round5(y), Round5(z)}); }
json Xyz(const toehold_msg_Vector3& v) { return Xyz(v.x, v.y, v.z); }
json Xyz(const Vector3d& v) { return Xyz(v.x(), v.y(), v.z()); }
// Position then quaternion (w, x, y, z), appended to a flat array.
void AppendPose(json& out, const Transform& X) {
  const Eigen::Quaterniond q(X.R);
  for (double v : {X.p.x(), X.p.y(), X.p.z(), q.w(), q.x(), q.y(), q.z()}) out.push_back(Round5(v));
}
json Pose(const Transform& X) {
  json a = json::array();
  AppendPose(a, X);
  return a;
}

// One solid of the robot, in its body's frame. size: box (x, y, z),
// capsule (radius, length of the cylinder between the caps), sphere (radius).
struct Shape {
  int body = 0;
  std::string kind;
  Vector3d size = Vector3d::Zero();
  Transform X_body_shape;
  std::string part;  // "left", "right", "center": the page's colour
};

// The URDF has no visual geometry, so the robot is drawn with the shapes the
// plant collides with: for each foot its four contact spheres with a thin
// sole plate spanning them, and model::LinkCollisionShapes (the URDF's
// <collision> boxes and capsules, the ODE plant's geoms).
std::vector<Shape> RobotShapes(const model::Model& m) {
  std::vector<Shape> shapes;
  auto part = [](const std::string& n) {
    return n.starts_with("l_") ? "left" : n.starts_with("r_") ? "right" : "center";
  };
  const double r = model::HumanoidLayout::kContactRadius;
  for (int foot = 0; m.has_humanoid_layout() && foot < 2; ++foot) {
    Shape s;
    s.body = m.humanoid().foot_body[foot];
    s.part = part(m.bodies()[s.body].name);
    const model::Frame& sole = m.frames()[m.humanoid().sole_frame[foot]];
    const Transform X_sole_body = sole.X_body_frame.Inverse();
    Vector3d lo = Vector3d::Constant(1e9), hi = Vector3d::Constant(-1e9);
    for (int k = 0; k < model::HumanoidLayout::kContactsPerFoot; ++k) {
      const model::Frame& cf = m.frames()[m.humanoid().contact_frame[foot][k]];
      Shape sphere = s;
      sphere.kind = "sphere";
      sphere.size = Vector3d(r, 0, 0);
      sphere.X_body_shape.p = cf.X_body_frame.p + r * sole.X_body_frame.R.col(2);
      shapes.push_back(sphere);
      const Vector3d p_sole = X_sole_body.Apply(cf.X_body_frame.p);
      lo = lo.cwiseMin(p_sole);
      hi = hi.cwiseMax(p_sole);
    }
    constexpr double kPlate = 0.03;  // m, thickness of the drawn sole plate
    s.kind = "box";
    s.size = Vector3d(hi.x() - lo.x() + 2 * r, hi.y() - lo.y() + 2 * r, kPlate);
    Transform X_sole_plate;
    X_sole_plate.p = Vector3d(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), r + 0.5 * kPlate);
    s.X_body_shape = sole.X_body_frame * X_sole_plate;
    shapes.push_back(s);
  }
  for (const model::LinkShape& link : model::LinkCollisionShapes(m)) {
    Shape s;
    s.body = link.body;
    s.part = part(m.bodies()[link.body].name);
    s.kind = link.kind == model::LinkShape::Kind::kBox ? "box" : "capsule";
    s.size = link.size;
    s.X_body_shape = link.X_body_shape;
    shapes.push_back(s);
  }
  // In body order (the page's bodies follow it: the pelvis, the floating base, first).
  std::stable_sort(shapes.begin(), shapes.end(), [](const Shape& a, const Shape& b) { return a.body < b.body; });
  return shapes;
}

// The recorded topics the page uses.
enum Role { kTruth, kState, kEstimator, kReference, kDiagnostics, kOperator, kRoles };
constexpr std::array<const TopicInfo*, kRoles> kRoleTopics{
    &TopicOf<toehold_msg_GroundTruth>::kInfo,           &TopicOf<toehold_msg_RobotState>::kInfo,
    &TopicOf<toehold_msg_EstimatorState>::kInfo,        &TopicOf<toehold_msg_PlannerReference>::kInfo,
    &TopicOf<toehold_msg_ControllerDiagnostics>::kInfo, &TopicOf<toehold_msg_OperatorCommand>::kInfo};

// The samples of one displayed tick.
struct Frame {
  uint64_t tick = 0;
  int64_t stamp_ns = 0;
  std::optional<toehold_msg_GroundTruth> truth;
  std::optional<toehold_msg_RobotState> state;
  std::optional<toehold_msg_EstimatorState> estimator;
  std::optional<toehold_msg_PlannerReference> reference;
  std::optional<toehold_msg_ControllerDiagnostics> diagnostics;
};

// Every message starts with its Header: the decoded C struct does too.
const toehold_msg_Header& HeaderOf(const SampleDecoder& d) {
  return *static_cast<const toehold_msg_Header*>(d.sample());
}

std::string Hex(uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// Runs `argv` (argv[0] looked up on PATH), waits; throws when it cannot start or fails.
void Run(const std::vector<std::string>& args, const std::string& what) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    throw std::runtime_error(what + ": cannot run '" + args[0] + "': " + std::strerror(err) +
                             (err == ENOENT ? " (Node.js builds the page: install it, then deploy/deps)" : ""));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(what + ": waitpid: " + std::strerror(errno));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(what + ": '" + args[0] + " " + args[1] + "' failed (" +
                             (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                                                : "signal " + std::to_string(WTERMSIG(status))) +
                             ")");
  }
}

}  // namespace

ReplayScene::ReplayScene(const model::Model& model, const std::string& scenario,
                         const std::vector<std::string>& overrides)
    : ReplayScene(model,
                  scenario.empty() ? std::nullopt
                                   : std::optional<Scenario>(LoadScenario(ScenarioPath(scenario), model, overrides)),
                  scenario, scenario.empty() ? "none" : "--scenario") {}

ReplayScene::ReplayScene(const model::Model& model, const std::optional<Scenario>& scenario, const std::string& label,
                         const std::string& source)
    : model_(model), data_(model), q_(model.NeutralConfiguration()) {
  // The world: flat ground, or the scenario's stairs (built as the plant builds them).
  world_ = {{"ground", true}, {"stairs", json::array()}, {"scenario", label}, {"scenario_source", source}};
  if (scenario) {
    const Scenario& sc = *scenario;
    world_["ground"] = sc.plant.ground;
    if (sc.plant.ground && sc.plant.stairs) {
      for (const plant::StairBlock& block : plant::StairBlocks(sc.plant.stairs_config)) {
        world_["stairs"].push_back({{"center", Xyz(block.centre)}, {"size", Xyz(block.size)}});
      }
    }
  }
  // The robot: its shapes in their bodies' frames, and the soles (the page reports where it puts them).
  const std::vector<Shape> shapes = RobotShapes(model);
  for (const Shape& s : shapes)
    if (drawn_.empty() || drawn_.back() != s.body) drawn_.push_back(s.body);
  robot_ = {{"bodies", json::array()},
            {"shapes", json::array()},
            {"soles", json::array()},
            {"contact_radius", model::HumanoidLayout::kContactRadius}};
  for (int b : drawn_) robot_["bodies"].push_back(model.bodies()[b].name);
  auto drawn_index = [&](int body) {
    return static_cast<int>(std::find(drawn_.begin(), drawn_.end(), body) - drawn_.begin());
  };
  for (const Shape& s : shapes) {
    robot_["shapes"].push_back({{"body", drawn_index(s.body)},
                                {"kind", s.kind},
                                {"size", Xyz(s.size)},
                                {"pose", Pose(s.X_body_shape)},
                                {"part", s.part}});
  }
  if (model.has_humanoid_layout()) {
    for (int foot = 0; foot < 2; ++foot) {
      const model::Frame& sole = model.frames()[model.humanoid().sole_frame[foot]];
      robot_["soles"].push_back({{"body", drawn_index(sole.body)}, {"pose", Pose(sole.X_body_frame)}});
    }
  }
}

json ReplayScene::Frame(double t, uint64_t tick, const Samples& in) {
  const toehold_msg_Pose& pelvis = *in.pelvis;
  q_.head<3>() << pelvis.position.x, pelvis.position.y, pelvis.position.z;
  q_.segment<4>(3) =
      Eigen::Vector4d(pelvis.orientation.x, pelvis.orientation.y, pelvis.orientation.z, pelvis.orientation.w)
          .normalized();
  for (int j = 0; j < model_.nj(); ++j) q_[model::Model::PositionIndex(j)] = in.q[j];
  model::CalcForwardKinematics(model_, data_, q_);

  // Which pose the bodies hang on: the plant's ground truth, or (a robot, or
  // a live stack before its first ground_truth sample) the estimator's.
  const bool on_truth = in.truth && in.pelvis == &in.truth->pelvis;
  json fr = {{"t", Round5(t)}, {"tick", tick}, {"base", on_truth ? "ground_truth" : "estimator_state"}};
  json bodies = json::array();
  for (int b : drawn_) AppendPose(bodies, data_.X_WB[b]);
  fr["bodies"] = std::move(bodies);
  if (in.truth) {
    fr["com"] = Xyz(in.truth->com);
    json contacts = json::array();  // position, force (N, on the robot), per contact point in contact
    for (const auto& c : in.truth->contacts) {
      if (!c.in_contact) continue;
      for (double v : {c.position.x, c.position.y, c.position.z, c.force.x, c.force.y, c.force.z})
        contacts.push_back(Round5(v));
    }
    fr["contacts"] = std::move(contacts);
  }
  if (in.estimator && in.estimator->valid) {
    fr["com_est"] = Xyz(in.estimator->com);
    fr["icp"] = Xyz(in.estimator->icp);
    if (!in.truth) fr["com"] = fr["com_est"];
  }
  if (in.reference) {
    const auto& ref = *in.reference;
    fr["icp_ref"] = Xyz(ref.icp);
    fr["com_height_ref"] = Round5(ref.com_height);
    fr["walking"] = static_cast<int>(ref.state);
    fr["support"] = static_cast<int>(ref.support);
    fr["steps"] = {ref.steps_completed, ref.steps_planned};
  }
  if (in.diagnostics) fr["cmp"] = Xyz(in.diagnostics->pseudo_cmp);
  return fr;
}

void CheckPageBuild(const std::string& tools_dir, const std::string& output) {
  const fs::path script = fs::path(tools_dir) / "viewer" / "build.mjs";
  if (!fs::exists(script)) throw std::runtime_error("view: no " + script.string() + " (the page's build script)");
  for (const char* dep : {"three", "esbuild"}) {
    if (!fs::exists(fs::path(tools_dir) / "node_modules" / dep)) {
      throw std::runtime_error("view: " + (fs::path(tools_dir) / "node_modules" / dep).string() +
                               " is missing: run deploy/deps (npm ci in deploy/tools)");
    }
  }
  const fs::path output_dir = fs::absolute(output).parent_path();
  if (!fs::is_directory(output_dir))
    throw std::runtime_error("view: cannot write " + output + ": no directory " + output_dir.string());
}

void BuildPage(const json& page, const std::string& tools_dir, const std::string& output) {
  // node deploy/tools/viewer/build.mjs bundles the page with three.js; the JSON goes through a temporary file.
  std::string tmp = (fs::temp_directory_path() / "toehold-view-XXXXXX").string();
  const int fd = mkstemp(tmp.data());
  if (fd < 0) throw std::runtime_error("view: cannot create a temporary file: " + std::string(std::strerror(errno)));
  close(fd);
  struct Remove {
    std::string path;
    ~Remove() { std::remove(path.c_str()); }
  } remove_tmp{tmp};
  {
    std::ofstream f(tmp);
    f << page.dump();
    if (!f.flush()) throw std::runtime_error("view: writing " + tmp + " failed");
  }
  Run({"node", (fs::path(tools_dir) / "viewer" / "build.mjs").string(), "--data", tmp, "--out", output}, "view");
}

int View(const ViewOptions& opt) {
  if (!(opt.rate > 0)) throw std::invalid_argument("view: --rate must be > 0");
  const std::string output =
      opt.output.empty() ? (fs::path(opt.recording).parent_path() / "view.html").string() : opt.output;
  CheckPageBuild(opt.tools_dir, output);  // before the work
  const mcap::Reader r(opt.recording);
  const model::Model model = model::Model::FromUrdfFile(opt.urdf);
  constexpr int kWireJoints = sizeof(toehold_msg_RobotState::q) / sizeof(double);
  static_assert(kWireJoints == sizeof(toehold_msg_EstimatorState::q) / sizeof(double));
  if (model.nj() != kWireJoints) {
    throw std::invalid_argument("view: the URDF '" + opt.urdf + "' has " + std::to_string(model.nj()) +
                                " joints, the wire contract's messages " + std::to_string(kWireJoints));
  }

  // Which channel is which, checked against this build's types.
  std::array<int, kRoles> channel{};
  channel.fill(-1);
  std::string found;
  const auto& counts = r.statistics().channel_message_counts;
  for (const auto& [id, ch] : r.channels()) {
    const auto n = counts.find(id);
    const uint64_t count = n == counts.end() ? 0 : n->second;
    found += (found.empty() ? "" : ", ") + ch.topic + " (" + std::to_string(count) + ")";
    for (int k = 0; k < kRoles; ++k) {
      if (ch.topic != kRoleTopics[k]->name || count == 0) continue;
      const auto sc = r.schemas().find(ch.schema_id);
      const std::string type = sc == r.schemas().end() ? "?" : sc->second.name;
      if (type != kRoleTopics[k]->type_name) {
        throw std::invalid_argument("view: channel '" + ch.topic + "' has type '" + type + "'; this build reads " +
                                    std::string(kRoleTopics[k]->type_name));
      }
      channel[k] = id;
    }
  }
  // The base pose and the joint angles are what the robot is drawn from.
  const Role base = channel[kTruth] >= 0 ? kTruth : kEstimator;
  const Role joints = channel[kState] >= 0 ? kState : kEstimator;
  if (channel[base] < 0 || channel[joints] < 0) {
    throw std::invalid_argument(
        "view: the recording has no base pose or no joint angles: expected toehold/ground_truth or "
        "toehold/estimator_state, and toehold/robot_state or toehold/estimator_state; found: " +
        (found.empty() ? std::string("no channel") : found));
  }

  // Pass 1: the displayed ticks, at the display rate, from the base topic's stamps.
  std::array<std::unique_ptr<SampleDecoder>, kRoles> decoders;
  for (int k = 0; k < kRoles; ++k) decoders[k] = std::make_unique<SampleDecoder>(kRoleTopics[k]->descriptor);
  std::array<uint64_t, kRoles> refused{};
  std::string why;
  std::vector<Frame> frames;
  std::unordered_map<uint64_t, size_t> frame_of_tick;
  int64_t t0 = 0;
  double next_t = 0;
  r.ForEachMessage([&](const mcap::Message& m) {
    if (m.channel_id != channel[base]) return true;
    if (!decoders[base]->Decode(m.data, why)) return true;  // counted in pass 2
    const toehold_msg_Header& h = HeaderOf(*decoders[base]);
    if (frames.empty()) t0 = h.stamp_ns;
    const double t = static_cast<double>(h.stamp_ns - t0) * 1e-9;
    if (t + 1e-9 < next_t || frame_of_tick.contains(h.tick)) return true;
    frame_of_tick[h.tick] = frames.size();
    Frame& f = frames.emplace_back();
    f.tick = h.tick;
    f.stamp_ns = h.stamp_ns;
    next_t = (std::floor(t * opt.rate + 1e-6) + 1) / opt.rate;
    return true;
  });

  // Pass 2: each displayed tick's samples.
  std::string operator_scenario;  // the scenario name the operator's command carries
  r.ForEachMessage([&](const mcap::Message& m) {
    int k = 0;
    while (k < kRoles && channel[k] != m.channel_id) ++k;
    if (k == kRoles) return true;
    SampleDecoder& d = *decoders[k];
    if (!d.Decode(m.data, why)) {
      if (refused[k]++ == 0) spdlog::warn("view: {}: a message not shown: {}", kRoleTopics[k]->name, why);
      return true;
    }
    if (k == kOperator) {
      const auto& c = *static_cast<const toehold_msg_OperatorCommand*>(d.sample());
      if (operator_scenario.empty() && c.scenario[0] != '\0') operator_scenario = c.scenario;
      return true;
    }
    const auto it = frame_of_tick.find(HeaderOf(d).tick);
    if (it == frame_of_tick.end()) return true;
    Frame& f = frames[it->second];
    switch (k) {
      case kTruth:
        f.truth = *static_cast<const toehold_msg_GroundTruth*>(d.sample());
        break;
      case kState:
        f.state = *static_cast<const toehold_msg_RobotState*>(d.sample());
        break;
      case kEstimator:
        f.estimator = *static_cast<const toehold_msg_EstimatorState*>(d.sample());
        break;
      case kReference:
        f.reference = *static_cast<const toehold_msg_PlannerReference*>(d.sample());
        break;
      case kDiagnostics:
        f.diagnostics = *static_cast<const toehold_msg_ControllerDiagnostics*>(d.sample());
        break;
      default:
        break;
    }
    return true;
  });
  for (int k = 0; k < kRoles; ++k) {
    if (refused[k])
      spdlog::warn("view: {}: {} messages could not be decoded and are not shown", kRoleTopics[k]->name, refused[k]);
  }

  // The world: --scenario, else the recording's own scenario (its
  // toehold.scenario record: the YAML text and overrides it ran with, parsed
  // by the services' loader), else the scenario file the operator's command
  // names (recordings from before the record), else flat ground.
  std::optional<Scenario> scenario;
  std::string label, source;
  const std::string with_overrides = [&] {
    std::string s;
    for (const std::string& o : opt.scenario_overrides) s += " " + o;
    return s.empty() ? s : " with --set" + s;
  }();
  if (!opt.scenario.empty()) {
    scenario = LoadScenario(ScenarioPath(opt.scenario), model, opt.scenario_overrides);
    label = opt.scenario;
    source = "--scenario";
    spdlog::info("view: scenario '{}' from --scenario ({}){}", scenario->name, scenario->path, with_overrides);
  } else if (std::optional<RecordedScenario> recorded = FindRecordedScenario(r)) {
    std::string recorded_overrides;
    for (const std::string& o : recorded->overrides) recorded_overrides += (recorded_overrides.empty() ? "" : ", ") + o;
    recorded->overrides.insert(recorded->overrides.end(), opt.scenario_overrides.begin(), opt.scenario_overrides.end());
    scenario = ParseRecordedScenario(*recorded, model, opt.recording);
    label = recorded->name;
    source = "recording";
    spdlog::info("view: scenario '{}' from the recording's {} record (the YAML of {}{}){}", recorded->name,
                 kScenarioMetadataName, recorded->path.empty() ? std::string("?") : recorded->path,
                 recorded_overrides.empty() ? "" : ", recorded overrides: " + recorded_overrides, with_overrides);
    if (!recorded->urdf_sha256.empty()) {
      std::ifstream in(opt.urdf, std::ios::binary);
      const std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (Sha256Hex(urdf) != recorded->urdf_sha256) {
        spdlog::warn(
            "view: the URDF '{}' is not the one the recording was made with ('{}', SHA-256 {}): give its --urdf",
            opt.urdf, recorded->urdf, recorded->urdf_sha256);
      }
    }
  } else if (!operator_scenario.empty()) {
    scenario = LoadScenario(ScenarioPath(operator_scenario), model, opt.scenario_overrides);
    label = operator_scenario;
    source = "operator command";
    spdlog::warn(
        "view: the recording stores no scenario ({} record): drawing '{}', the scenario its operator command "
        "names, as filed now ({}){}",
        kScenarioMetadataName, operator_scenario, scenario->path, with_overrides);
  } else {
    if (!opt.scenario_overrides.empty()) {
      throw std::invalid_argument(
          "view: --set changes a scenario, but the recording stores none and names none: give --scenario");
    }
    source = "none";
    spdlog::warn(
        "view: the recording stores no scenario ({} record), names none, and no --scenario was given: "
        "drawing flat ground",
        kScenarioMetadataName);
  }
  ReplayScene scene(model, scenario, label, source);
  json out_frames = json::array();
  bool hash_checked = false;
  uint64_t skipped = 0;
  for (const Frame& f : frames) {
    ReplayScene::Samples in;
    in.pelvis =
        base == kTruth ? (f.truth ? &f.truth->pelvis : nullptr) : (f.estimator ? &f.estimator->pelvis : nullptr);
    in.q = joints == kState ? (f.state ? f.state->q : nullptr) : (f.estimator ? f.estimator->q : nullptr);
    if (!in.pelvis || !in.q) {
      ++skipped;
      continue;
    }
    if (f.state && !hash_checked) {
      if (f.state->joint_name_hash != model.joint_name_hash()) {
        throw std::invalid_argument("view: the recording's robot_state has joint_name_hash " +
                                    Hex(f.state->joint_name_hash) + ", the URDF '" + opt.urdf + "' " +
                                    Hex(model.joint_name_hash()) + ": give the --urdf the recording was made with");
      }
      hash_checked = true;
    }
    in.truth = f.truth ? &*f.truth : nullptr;
    in.estimator = f.estimator ? &*f.estimator : nullptr;
    in.reference = f.reference ? &*f.reference : nullptr;
    in.diagnostics = f.diagnostics ? &*f.diagnostics : nullptr;
    out_frames.push_back(scene.Frame(static_cast<double>(f.stamp_ns - t0) * 1e-9, f.tick, in));
  }
  if (out_frames.empty()) {
    throw std::invalid_argument("view: no tick of the recording has both a base pose (" +
                                std::string(kRoleTopics[base]->name) + ") and joint angles (" +
                                std::string(kRoleTopics[joints]->name) + ")");
  }
  if (skipped)
    spdlog::warn("view: {} of {} displayed ticks lack a base pose or joint angles and are left out", skipped,
                 frames.size());

  json topics = json::object();
  for (int k = 0; k < kRoles; ++k) topics[std::string(kRoleTopics[k]->name)] = channel[k] >= 0;
  json page = {{"recording", fs::path(opt.recording).filename().string()},
               {"rate", opt.rate},
               {"base_pose", kRoleTopics[base]->name},
               {"joint_angles", kRoleTopics[joints]->name},
               {"topics", topics},
               {"world", scene.world()},
               {"robot", scene.robot()}};
  const size_t frame_count = out_frames.size();
  page["frames"] = std::move(out_frames);

  BuildPage(page, opt.tools_dir, output);
  std::printf("%s\n", output.c_str());
  spdlog::info(
      "view: {} frames at {:g} Hz of {} ({}) -> {}", frame_count, opt.rate, opt.recording,
      scenario ? "scenario " + label + " from " + (source == "recording" ? "the recording" : source) : "flat ground",
      output);
  return 0;
}

}  // namespace toehold::services::bag
