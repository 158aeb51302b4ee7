// controller-bench: the controller tick (paper section IV, steps 1-4, at 26
// DoF) and the estimator tick, on states of the ODE plant standing and
// swaying under the standing test controller. Each tick is timed on its own;
// prints JSON with p50 / p99 / max in microseconds:
//   build/bin/controller-bench [--ticks 20000]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "robot_fixtures.hpp"
#include "standing_controller.hpp"
#include "toehold/controller/controller.hpp"
#include "toehold/estimator/estimator.hpp"
#include "toehold/plant/ode_plant.hpp"

using namespace toehold;

namespace {

nlohmann::json Percentiles(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  auto at = [&](double p) { return us[static_cast<size_t>(p * static_cast<double>(us.size() - 1))]; };
  return {{"p50_us", at(0.5)}, {"p90_us", at(0.9)}, {"p99_us", at(0.99)}, {"max_us", us.back()}, {"ticks", us.size()}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"controller-bench: controller and estimator tick times"};
  int ticks = 20000;
  app.add_option("--ticks", ticks);
  CLI11_PARSE(app, argc, argv);
  const model::Model m = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  // States: the plant standing, pushed sideways, with sensors.
  plant::PlantConfig cfg;
  const Eigen::VectorXd q = testkit::StandingPose(m, 0.4, testkit::StaticPenetration(m));
  model::Data d(m);
  cfg.initial_q = q;
  cfg.perturbations.push_back({"pelvis", 0.2, 0.1, (model::Vector6d() << 0, 0, 0, 0, 30, 0).finished()});
  plant::OdePlant sim(m, cfg);
  const testkit::StandingController standing(m, q);
  std::vector<Eigen::VectorXd> qs, vs;
  std::vector<estimator::SensorInput> inputs;
  plant::SensorReading s;
  const int n_states = 1000;
  for (int k = 0; k < n_states; ++k) {
    const auto& g = sim.ground_truth();
    qs.push_back(g.q);
    vs.push_back(g.v);
    sim.ReadSensors(s);
    inputs.push_back(testkit::ToSensorInput(s));
    sim.WriteCommand({plant::CommandMode::kTorque, standing.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    sim.Step();
  }
  controller::MomentumController ctrl(m);
  controller::Reference ref;
  model::CalcForwardKinematics(m, d, q);
  for (int f = 0; f < 2; ++f) ref.feet[f].X_d = model::FramePose(m, d, m.humanoid().sole_frame[f]);
  ref.z_d = 1.05;
  ref.icp_d = model::Vector3d(0.04, 0, 0);
  ref.q_u_d = Eigen::VectorXd::Zero(14);
  ref.v_u_d = Eigen::VectorXd::Zero(14);
  std::vector<double> c_us, e_us;
  c_us.reserve(static_cast<size_t>(ticks));
  e_us.reserve(static_cast<size_t>(ticks));
  int failures = 0;
  for (int k = 0; k < ticks; ++k) {
    const size_t i = static_cast<size_t>(k % n_states);
    const auto t0 = std::chrono::steady_clock::now();
    failures += !ctrl.Compute(qs[i], vs[i], ref);
    c_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  estimator::Estimator est(m);
  for (int k = 0; k < ticks; ++k) {
    if (k % n_states == 0) est.Reset();
    const auto t0 = std::chrono::steady_clock::now();
    est.Update(inputs[static_cast<size_t>(k % n_states)]);
    e_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  nlohmann::json j;
  j["controller_tick"] = Percentiles(c_us);
  j["controller_tick"]["safe_mode_ticks"] = failures;
  j["estimator_tick"] = Percentiles(e_us);
  j["dof"] = m.nv();
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}
