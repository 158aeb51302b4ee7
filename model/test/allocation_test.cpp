// No algorithm allocates once Data exists: every heap allocation of the
// process is counted (malloc interposed, see tests/fixtures).
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "test_util.hpp"

namespace toehold::model {
namespace {

TEST(Allocation, AlgorithmsDoNotAllocateAfterDataIsBuilt) {
  const Model& m = test::Robot();
  Data d(m);
  std::mt19937 rng(11);
  const test::RandomState st = test::MakeRandomState(m, rng);
  Eigen::MatrixXd J(6, m.nv());
  Matrix6d Jl;
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nj());
  Eigen::VectorXd q_out(m.nq());
  const HumanoidLayout& hl = m.humanoid();
  ExternalWrench f[2] = {{hl.foot_body[0], Vector6d::Ones()}, {hl.foot_body[1], Vector6d::Ones()}};

  const long before = testkit::HeapAllocationCount();
  CalcForwardKinematics(m, d, st.q, st.v, st.vdot);
  CalcFrameJacobian(m, d, hl.sole_frame[0], ReferenceFrame::kWorld, J);
  CalcFrameJacobian(m, d, hl.sole_frame[1], ReferenceFrame::kBody, J);
  CalcFrameJacobian(m, d, hl.sole_frame[1], ReferenceFrame::kWorldAligned, J);
  Vector6d sink = CalcFrameJacobianDotTimesV(m, d, hl.sole_frame[0], ReferenceFrame::kWorldAligned);
  sink += FrameVelocity(m, d, hl.sole_frame[0], ReferenceFrame::kBody);
  CalcLegJacobian(m, d, 0, Jl);
  sink += CalcLegJacobianDotTimesV(m, d, 1, st.v);
  CalcCenterOfMass(m, d, st.q, st.v);
  CalcCentroidalMomentumMatrix(m, d, st.q, st.v);
  sink += CalcWorldMomentum(m, d, st.q, st.v);
  CalcInverseDynamics(m, d, st.q, st.v, st.vdot, f);
  CalcMassMatrix(m, d, st.q);
  CalcForwardDynamics(m, d, st.q, st.v, tau, f);
  Integrate(m, st.q, st.v, 1e-3, q_out);
  const long after = testkit::HeapAllocationCount();
  EXPECT_EQ(after - before, 0) << "heap allocations inside the algorithms";
  EXPECT_TRUE(sink.allFinite());
}

// The counter works (otherwise the test above proves nothing).
TEST(Allocation, CounterSeesAnAllocation) {
  const long before = testkit::HeapAllocationCount();
  Eigen::VectorXd* p = new Eigen::VectorXd(100);  // operator new, then Eigen's own malloc
  const long after = testkit::HeapAllocationCount();
  delete p;
  EXPECT_GE(after - before, 2);
}

}  // namespace
}  // namespace toehold::model
