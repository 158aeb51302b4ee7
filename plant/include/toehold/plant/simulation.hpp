// What a simulated robot is and offers beyond the robot seam, in plain
// types (no ODE, no DDS): the world and robot it is built from (scenario
// files), its ground truth and the perturbations it takes at run time. The
// plant service uses SimulationInterface when its robot is a simulation;
// a real-robot bridge has none, builds without any physics engine and
// publishes no ground truth.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "toehold/model/algorithms.hpp"

namespace toehold::plant {

struct StairsConfig {
  double tread = 0.15;  // m
  double rise = 0.35;   // m
  int count = 10;
  double start_x = 0.20;  // x of the first riser (world)
  double width = 1.5;     // m, along y
};

// The staircase as solid blocks from the ground (the plant's geoms, the
// viewer's drawing): step k's top at k * rise, from its riser to the next;
// the last one a landing kLandingLength long.
struct StairBlock {
  Eigen::Vector3d centre, size;  // world, m
};
inline constexpr double kLandingLength = 2.0;  // m
inline std::vector<StairBlock> StairBlocks(const StairsConfig& s) {
  std::vector<StairBlock> blocks;
  for (int k = 1; k <= s.count; ++k) {
    const double len = k == s.count ? kLandingLength : s.tread;
    const double x0 = s.start_x + (k - 1) * s.tread;
    blocks.push_back({Eigen::Vector3d(x0 + 0.5 * len, 0, 0.5 * k * s.rise), Eigen::Vector3d(len, s.width, k * s.rise)});
  }
  return blocks;
}

struct ContactConfig {
  double stiffness = 1e6;  // N/m per contact point
  double damping = 7.1e3;  // N s/m per contact point
  double friction = 1.0;   // Coulomb mu
  double sphere_radius = model::HumanoidLayout::kContactRadius;
  // Links other than the feet' contact points: collide with the world
  // (physical), or only be detected and reported (the paper's simulator had
  // ground forces at the foot contact points only).
  bool non_foot_collide = true;
};

struct SolverConfig {
  int quickstep_iterations = 20;
  double substep = 1e-4;  // s (the paper's step)
  int substeps_per_tick = 10;
  double world_erp = 0.8;
  double world_cfm = 1e-9;
  uint32_t seed = 1;  // ODE's constraint-row shuffling (dRandSetSeed)
};

struct NoiseConfig {
  double stddev = 0;
  double bias = 0;
};

struct SensorNoiseConfig {
  uint64_t seed = 1;
  NoiseConfig joint_position, joint_velocity, joint_torque;
  NoiseConfig imu_orientation;  // rad, about each axis
  NoiseConfig imu_angular_velocity, imu_linear_acceleration, foot_force;
};

struct PerturbationConfig {
  std::string body;                                                          // link name
  double start = 0;                                                          // s
  double duration = 0;                                                       // s
  Eigen::Matrix<double, 6, 1> wrench = Eigen::Matrix<double, 6, 1>::Zero();  // (tau; f), world, at the link CoM
};

struct MassScale {
  std::string link;
  double scale = 1.0;
};

struct PlantConfig {
  bool stairs = false;  // flat ground otherwise
  StairsConfig stairs_config;
  ContactConfig contact;
  SolverConfig solver;
  SensorNoiseConfig noise;
  bool gravity = true;
  bool ground = true;         // false: no environment at all (robot in free space)
  Eigen::VectorXd initial_q;  // model configuration (nq); empty = neutral
  Eigen::VectorXd initial_v;  // nv; empty = zero
  std::vector<PerturbationConfig> perturbations;
  std::vector<MassScale> mass_scale;  // model mismatch: plant only
  // Model mismatch: each foot's contact spheres moved off the URDF's contact
  // points (foot body axes, left 0, right 1); the controller and estimator
  // keep the URDF's. Ground truth reports where they really are.
  std::array<Eigen::Vector3d, 2> contact_offset{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};

// Per-contact-point truth.
struct ContactTruth {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world
  Eigen::Vector3d force = Eigen::Vector3d::Zero();     // world, on the robot, averaged over the tick
  bool in_contact = false;
};

struct GroundTruthState {
  int64_t stamp_ns = 0;
  model::Transform X_WP;             // pelvis pose
  Eigen::Matrix<double, 6, 1> V_WP;  // (omega; pdot of the pelvis origin), world axes
  Eigen::VectorXd q, v;              // model configuration and velocity (v_p in the paper's convention)
  Eigen::Vector3d com = Eigen::Vector3d::Zero(), com_velocity = Eigen::Vector3d::Zero();
  std::array<ContactTruth, 8> contacts;   // left 0..3, right 4..7
  std::array<model::Transform, 2> soles;  // sole frame poses, left 0, right 1
  uint32_t non_foot_contact_count = 0;    // non-foot geoms touching the world this tick
  uint64_t non_foot_contact_links = 0;    // bit b: model body b touched the world
  double non_foot_penetration = 0;        // m: deepest non-foot geom inside the world this tick
};

// A simulation behind the robot seam: ground truth every tick (the
// recording's reference for every metric) and pushes on its links.
class SimulationInterface {
 public:
  virtual ~SimulationInterface() = default;
  virtual const GroundTruthState& ground_truth() const = 0;
  // A perturbation added at run time (sim/perturbation topic). `start` is sim time.
  virtual void AddPerturbation(const PerturbationConfig& p) = 0;
};

}  // namespace toehold::plant
