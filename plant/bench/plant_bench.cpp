// plant-bench: cost of one 0.1 ms ODE substep with the robot standing on the
// paper's stairs, and the plant alone's sim-seconds per wall-second.
//   build/bin/plant-bench --benchmark_format=json
#include <benchmark/benchmark.h>

#include "robot_fixtures.hpp"
#include "standing_controller.hpp"
#include "toehold/plant/ode_plant.hpp"

namespace {

using namespace toehold;

plant::PlantConfig StandingOnStairs(const model::Model& m, int iterations) {
  plant::PlantConfig cfg;
  cfg.stairs = true;
  cfg.solver.quickstep_iterations = iterations;
  cfg.initial_q = testkit::StandingPose(m, 0.4);
  return cfg;
}

void BM_PlantTick(benchmark::State& state) {
  static const model::Model m = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  plant::PlantConfig cfg = StandingOnStairs(m, static_cast<int>(state.range(0)));
  plant::OdePlant p(m, cfg);
  const testkit::StandingController controller(m, cfg.initial_q);
  plant::SensorReading s;
  for (auto _ : state) {
    const auto& g = p.ground_truth();
    p.WriteCommand({plant::CommandMode::kTorque, controller.Torque(g.q.tail(m.nj()), g.v.tail(m.nj())), 0});
    p.Step();
    p.ReadSensors(s);
    benchmark::DoNotOptimize(s.q.data());
  }
  const double ticks = static_cast<double>(state.iterations());
  // One iteration is one 1 ms tick of 10 substeps.
  state.SetLabel("iteration = one 1 ms tick of 10 substeps");
  state.counters["s_per_substep"] = benchmark::Counter(ticks * cfg.solver.substeps_per_tick,
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(ticks * 1e-3, benchmark::Counter::kIsRate);
  state.counters["max_anchor_separation_um"] = p.stats().max_anchor_separation * 1e6;
}
BENCHMARK(BM_PlantTick)->Arg(10)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
