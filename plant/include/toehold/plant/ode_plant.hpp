// The ODE world of the robot: one rigid body per link, hinge joints with
// stops at the URDF limits, torque actuation, four contact points per foot
// as the paper's spring-damper with Coulomb friction, stairs or flat ground,
// sensors with seeded noise, perturbations and model mismatch. No DDS.
#pragma once

#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "toehold/model/algorithms.hpp"
#include "toehold/plant/robot_interface.hpp"
#include "toehold/plant/simulation.hpp"

namespace toehold::plant {

struct PlantStats {
  uint64_t torque_clamps = 0;        // joint-ticks with |tau| above the effort limit
  double max_anchor_separation = 0;  // m, joint-anchor error over the run
  double last_anchor_separation = 0;
  uint64_t substeps = 0;
};

class OdePlant final : public RobotInterface, public SimulationInterface {
 public:
  // Builds the world from `model` with config.mass_scale applied (the plant
  // keeps its own copy: model mismatch never reaches the controller's model).
  OdePlant(const model::Model& model, PlantConfig config);
  ~OdePlant() override;
  OdePlant(const OdePlant&) = delete;
  OdePlant& operator=(const OdePlant&) = delete;

  int num_joints() const override { return model_.nj(); }
  void ReadSensors(SensorReading& out) override;
  void WriteCommand(const JointCommandIn& cmd) override;
  int64_t Step() override;  // one control tick (substeps_per_tick substeps)
  int64_t Now() const override { return stamp_ns_; }

  void AddPerturbation(const PerturbationConfig& p) override;
  const GroundTruthState& ground_truth() const override { return truth_; }
  const PlantStats& stats() const { return stats_; }
  const model::Model& model() const { return model_; }
  const PlantConfig& config() const { return config_; }
  // Contact stiffness/damping mapped to ODE's per-substep ERP/CFM.
  double soft_erp() const { return soft_erp_; }
  double soft_cfm() const { return soft_cfm_; }

 private:
  struct Impl;
  model::Model model_;
  PlantConfig config_;
  std::unique_ptr<Impl> impl_;
  int64_t stamp_ns_ = 0;
  double soft_erp_ = 0, soft_cfm_ = 0;
  GroundTruthState truth_;
  PlantStats stats_;
  void Substep();
  void UpdateTruth();
};

// The model with each listed link's mass scaled; throws std::invalid_argument
// naming an unknown link or a non-positive scale.
model::Model ApplyMassScale(const model::Model& model, const std::vector<MassScale>& scales);

}  // namespace toehold::plant
