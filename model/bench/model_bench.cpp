// model-bench: cost of the rigid-body algorithms at a random configuration
// of the 26-DoF robot. Prints Google Benchmark JSON with --benchmark_format=json.
//   build/bin/model-bench --benchmark_format=json
#include <benchmark/benchmark.h>

#include "../test/test_util.hpp"

namespace {

using namespace toehold::model;

struct Fixture {
  const Model& m = test::Robot();
  Data d{m};
  test::RandomState st;
  Eigen::MatrixXd J{6, m.nv()};
  Matrix6d Jl;
  Fixture() {
    std::mt19937 rng(42);
    st = test::MakeRandomState(m, rng);
  }
};

void BM_ForwardKinematics(benchmark::State& state) {
  Fixture f;
  for (auto _ : state) {
    CalcForwardKinematics(f.m, f.d, f.st.q, f.st.v);
    benchmark::DoNotOptimize(f.d.V.back());
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_FootJacobians(benchmark::State& state) {
  Fixture f;
  CalcForwardKinematics(f.m, f.d, f.st.q, f.st.v);
  const auto& h = f.m.humanoid();
  for (auto _ : state) {
    CalcFrameJacobian(f.m, f.d, h.sole_frame[0], ReferenceFrame::kWorld, f.J);
    CalcFrameJacobian(f.m, f.d, h.sole_frame[1], ReferenceFrame::kWorld, f.J);
    benchmark::DoNotOptimize(f.J.data());
  }
}
BENCHMARK(BM_FootJacobians);

void BM_LegJacobiansAndJdotV(benchmark::State& state) {
  Fixture f;
  CalcForwardKinematics(f.m, f.d, f.st.q, f.st.v);
  for (auto _ : state) {
    Vector6d s = Vector6d::Zero();
    for (int foot = 0; foot < 2; ++foot) {
      CalcLegJacobian(f.m, f.d, foot, f.Jl);
      s += CalcLegJacobianDotTimesV(f.m, f.d, foot, f.st.v);
    }
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(f.Jl.data());
  }
}
BENCHMARK(BM_LegJacobiansAndJdotV);

void BM_CenterOfMass(benchmark::State& state) {
  Fixture f;
  for (auto _ : state) {
    CalcCenterOfMass(f.m, f.d, f.st.q, f.st.v);
    benchmark::DoNotOptimize(f.d.com);
  }
}
BENCHMARK(BM_CenterOfMass);

void BM_CentroidalMomentumMatrix(benchmark::State& state) {
  Fixture f;
  for (auto _ : state) {
    CalcCentroidalMomentumMatrix(f.m, f.d, f.st.q, f.st.v);
    benchmark::DoNotOptimize(f.d.Agdot_v);
  }
}
BENCHMARK(BM_CentroidalMomentumMatrix);

void BM_InverseDynamics(benchmark::State& state) {
  Fixture f;
  const auto& h = f.m.humanoid();
  ExternalWrench w[2] = {{h.foot_body[0], Vector6d::Ones()}, {h.foot_body[1], Vector6d::Ones()}};
  for (auto _ : state) {
    CalcInverseDynamics(f.m, f.d, f.st.q, f.st.v, f.st.vdot, w);
    benchmark::DoNotOptimize(f.d.tau.data());
  }
}
BENCHMARK(BM_InverseDynamics);

void BM_MassMatrix(benchmark::State& state) {
  Fixture f;
  for (auto _ : state) {
    CalcMassMatrix(f.m, f.d, f.st.q);
    benchmark::DoNotOptimize(f.d.M.data());
  }
}
BENCHMARK(BM_MassMatrix);

// What the controller needs per tick: A and Adot v, both leg Jacobians with
// Jdot v, and RNEA with the two foot wrenches (the 10 us budget).
void BM_ControllerBundle(benchmark::State& state) {
  Fixture f;
  const auto& h = f.m.humanoid();
  ExternalWrench w[2] = {{h.foot_body[0], Vector6d::Ones()}, {h.foot_body[1], Vector6d::Ones()}};
  for (auto _ : state) {
    CalcForwardKinematics(f.m, f.d, f.st.q, f.st.v);  // once per tick
    CalcCentroidalMomentumMatrixFromKinematics(f.m, f.d, f.st.v);
    Vector6d s = Vector6d::Zero();
    for (int foot = 0; foot < 2; ++foot) {
      CalcLegJacobian(f.m, f.d, foot, f.Jl);
      s += CalcLegJacobianDotTimesV(f.m, f.d, foot, f.st.v);
    }
    CalcInverseDynamicsFromKinematics(f.m, f.d, f.st.v, f.st.vdot, w);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(f.d.tau.data());
  }
}
BENCHMARK(BM_ControllerBundle);

}  // namespace

BENCHMARK_MAIN();
