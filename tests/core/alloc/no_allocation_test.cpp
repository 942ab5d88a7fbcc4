// The core algorithms must not touch the heap once their Data exists (docs/architecture.md). This is a
// separate executable because it replaces malloc/calloc/realloc (which operator new and Eigen's
// dynamic matrices both end in) with counting wrappers around glibc's own allocator.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>

#include "core/coupled_dynamics.hpp"
#include "core/batch.hpp"
#include "core/energy.hpp"
#include "core/forward_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "core/simulate.hpp"
#include "../dyn_robots.hpp"  // includes test_robots.hpp
#include "../mimic_models.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define CHAINDYN_COUNT_ALLOCATIONS 0  // the sanitizer owns malloc
#else
#define CHAINDYN_COUNT_ALLOCATIONS 1
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

#if CHAINDYN_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(size_t n);
void* __libc_calloc(size_t n, size_t size);
void* __libc_realloc(void* p, size_t n);
void* __libc_memalign(size_t alignment, size_t n);

void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, n);
}
}
#endif

namespace chaindyn {
namespace {

// Number of heap allocations made by f().
template <class F>
long Allocations(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

class NoAllocation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!CHAINDYN_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocation counting is off under AddressSanitizer";
    // the counter must see both malloc (Eigen) and operator new, or every test below is vacuous
    ASSERT_GT(Allocations([] { VectorXd v(100); v.setZero(); }), 0);
    ASSERT_GT(Allocations([] { ::operator delete(::operator new(24)); }), 0);  // a call, not elidable
  }
};

TEST_F(NoAllocation, MassMatrixAndForwardDynamics) {
  for (const Model& model : {test::PandaLike(), test::AxisTree(12, 4)}) {
    Data data(model);
    const int n = model.dof();
    std::mt19937 rng(1);
    const VectorXd q = test::RandomVector(n, rng, 2), qd = test::RandomVector(n, rng, 1), tau = test::RandomVector(n, rng, 3);
    Loads loads = Loads::Of(model);
    loads.f_tip << 1, 2, 3, 4, 5, 6;
    double sink = 0;
    EXPECT_EQ(Allocations([&] {
                for (int k = 0; k < 50; ++k) sink += MassMatrix(model, data, q)(0, 0);
              }),
              0);
    EXPECT_EQ(Allocations([&] {
                for (int k = 0; k < 50; ++k) sink += ForwardDynamics(model, data, q, qd, tau, loads)[0];
              }),
              0);
    EXPECT_EQ(Allocations([&] {
                sink += KineticEnergy(model, data, q, qd) + PotentialEnergy(model, data, q, loads.gravity);
              }),
              0);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

// The coupled (mimic) dynamics reuse their CoupledData: no allocation per call.
TEST_F(NoAllocation, CoupledDynamics) {
  const Model model = test::RandomTree(7, 11);
  const JointCoupling coupling(model, test::TreeMimics());
  CoupledData cd(model, coupling);
  std::mt19937 rng(3);
  const VectorXd q = test::RandomVector(3, rng, 2), qd = test::RandomVector(3, rng, 1), tau = test::RandomVector(3, rng, 3);
  const Loads loads = Loads::Of(model);
  double sink = 0;
  EXPECT_EQ(Allocations([&] {
              for (int k = 0; k < 20; ++k) {
                sink += CoupledForwardDynamics(model, coupling, cd, q, qd, tau, loads)[0];
                sink += CoupledInverseDynamics(model, coupling, cd, q, qd, tau, loads)[0];
                sink += CoupledMassMatrix(model, coupling, cd, q)(0, 0);
                sink += CoupledFrameJacobian(model, coupling, cd, q, model.tip_frame, JacobianKind::kSpace)(0, 0);
              }
            }),
            0);
  EXPECT_TRUE(std::isfinite(sink));
}

// The batch entry point allocates nothing per call, for every ISA this CPU has and any count.
TEST_F(NoAllocation, InverseDynamicsMassMatrixAndForwardDynamicsBatch) {
  for (const Model& model : {test::PandaLike(), test::AxisTree(12, 4)}) {
    const int n = model.dof();
    std::mt19937 rng(3);
    const MatrixXd Q = MatrixXd::Random(n, 37), Qd = MatrixXd::Random(n, 37), Qdd = MatrixXd::Random(n, 37);
    MatrixXd tau(n, 37), M(n * n, 37);
    for (const BatchIsa isa : {BatchIsa::kBaseline, BatchIsa::kAvx2, BatchIsa::kAvx512}) {
      if (!BatchIsaSupported(isa)) continue;
      BatchData bd(model, isa);
      EXPECT_EQ(Allocations([&] {
                  for (int count : {1, 9, 37}) InverseDynamicsBatch(model, bd, Q.leftCols(count), Qd.leftCols(count), Qdd.leftCols(count), tau.leftCols(count));
                  for (int count : {1, 9, 37}) MassMatrixBatch(model, bd, Q.leftCols(count), M.leftCols(count));
                  for (int count : {1, 9, 37}) ForwardDynamicsBatch(model, bd, Q.leftCols(count), Qd.leftCols(count), Qdd.leftCols(count), tau.leftCols(count));
                }),
                0)
          << BatchIsaName(isa);
    }
  }
}

// Simulate allocates its result once; the steps themselves allocate nothing: the count is the
// same for 10 and for 2000 steps, for every integrator.
TEST_F(NoAllocation, SimulateStepsDoNotAllocate) {
  const Model model = test::PandaLike(0.5, 0.2);
  Data data(model);
  const VectorXd q0 = VectorXd::Constant(7, 0.3), qd0 = VectorXd::Constant(7, -0.2);
  const TorqueFunction pd = [](double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau) {
    tau = -20.0 * q - 2.0 * qd;
    tau[0] += std::sin(t);
  };
  for (Integrator integ : {Integrator::kEuler, Integrator::kSemiImplicitEuler, Integrator::kRK4}) {
    SimulationOptions opt;
    opt.integrator = integ;
    opt.loads = Loads::Of(model);
    auto count = [&](int steps) {
      opt.steps = steps;
      bool ok = false;
      const long a = Allocations([&] { ok = Simulate(model, data, q0, qd0, opt, pd).ok; });
      EXPECT_TRUE(ok);
      return a;
    };
    const long short_run = count(10), long_run = count(2000);
    EXPECT_EQ(short_run, long_run) << IntegratorName(integ);
    // the result's vectors and matrices (records, per-record contact counts) and the run's
    // workspace (stage vectors, stop buffers): a fixed number, whatever the steps
    EXPECT_LE(long_run, 44) << IntegratorName(integ);
  }
}

// The coupled run (mimic joints) likewise: the same count for 10 and 2000 steps, with a mimic's
// limit enforced as a stop of its independent coordinate.
TEST_F(NoAllocation, CoupledSimulateStepsDoNotAllocate) {
  Model model = test::RandomTree(7, 11);
  model.joints[2].limits = {-0.5, 0.5, 10.0, 100.0};
  model.joints[6].damping = 0.2;
  const JointCoupling coupling(model, test::TreeMimics());
  CoupledData cd(model, coupling);
  const TorqueFunction push = [](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
    tau << std::sin(t), 20, -0.5;
  };
  for (Integrator integ : {Integrator::kEuler, Integrator::kRK4}) {
    SimulationOptions opt;
    opt.integrator = integ;
    opt.loads = Loads::Of(model);
    opt.joint_limits = JointLimitMode::kEnforce;
    auto count = [&](int steps) {
      opt.steps = steps;
      bool ok = false;
      const long a = Allocations([&] { ok = Simulate(model, coupling, cd, VectorXd::Zero(3), VectorXd::Zero(3), opt, push).ok; });
      EXPECT_TRUE(ok);
      return a;
    };
    const long short_run = count(10), long_run = count(2000);
    EXPECT_EQ(short_run, long_run) << IntegratorName(integ);
  }
}

// The same with the joint limits enforced on a robot that hits its stops and saturates: the
// stops (clamp, LCP, impulse) and the events allocate nothing per step either.
TEST_F(NoAllocation, SimulateStopsDoNotAllocate) {
  const Model model = test::PandaWithLimits(0.05);
  Data data(model);
  VectorXd q0(9);
  q0 << 0.3, 0.5, -0.4, -1.2, 0.2, 1.6, 0.8, 0.02, 0.02;
  const TorqueFunction push = [](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau.setConstant(30.0); };
  SimulationOptions opt;
  opt.loads = Loads::Of(model);
  opt.joint_limits = JointLimitMode::kEnforce;
  auto count = [&](int steps, int* events) {
    opt.steps = steps;
    SimulationResult r;
    const long a = Allocations([&] { r = Simulate(model, data, q0, VectorXd::Zero(9), opt, push); });
    EXPECT_TRUE(r.ok) << r.message;
    *events = static_cast<int>(r.events.size());
    return a;
  };
  int few = 0, many = 0;
  const long short_run = count(10, &few), long_run = count(2000, &many);
  EXPECT_GT(many, few);  // stops and saturation happened in the long run
  EXPECT_EQ(short_run, long_run);
}

}  // namespace
}  // namespace chaindyn
