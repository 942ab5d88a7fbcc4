// chaindyn/bench/dynamics_bench.cpp — main() of chaindyn_bench and the dynamics benchmarks.
//
// Benchmarks, per robot (ur5, panda), named <Function>/<robot>; for the generated 48-joint serial
// chain (chain48, bench/bench_robots.hpp) only MassMatrixCRBA and MassMatrixBatch:
//   InverseDynamics        Newton-Euler (book 8.3.2)
//   MassMatrixNaive        n inverse-dynamics calls (book 8.3.3)
//   MassMatrixCRBA         composite rigid body algorithm
//   ForwardDynamicsNaive   n + 1 inverse-dynamics calls + LDL^T (book 8.5)
//   ForwardDynamicsABA     articulated body algorithm
//   Simulate1000Euler      1000 x (ABA + EulerStep), dt = 1 ms, tau = 0
//   Simulate1000RK4        1000 x classic RK4 over ABA (4 ABA calls per step), dt = 1 ms
//   InverseDynamicsBatch   kBatch states in one call (core/batch.hpp), the best ISA of this CPU;
//                          InverseDynamicsBatch_<isa> the other ISAs; InverseDynamicsLoop the
//                          same states by a loop of single-state calls. These report the time
//                          per state in the counter per_state (cpu time / kBatch).
//   MassMatrixBatch, ForwardDynamicsBatch   the same kBatch states through MassMatrixBatch and
//                          ForwardDynamicsBatch (core/batch.hpp, the best ISA), per_state as above
// and DART_<Function>/<robot>: the same on DART 6.12 (bench/dart_peer.hpp), MJ_<Function>/<robot>
// on MuJoCo 2.2.2 (bench/mujoco_peer.hpp), same models, same states. Every benchmark cycles through kStates random
// states, so no library can answer from a cache of the previous call (DART skips work when setPositions sees unchanged
// values). Counter allocs_per_iter: heap allocations per iteration (bench/alloc_counter.hpp).
//
// Before any benchmark runs, the results are cross-checked (chaindyn vs DART, naive vs fast);
// a disagreement beyond the tolerance prints what differs and exits with status 1.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/alloc_counter.hpp"
#include "bench/bench_robots.hpp"
#include "core/batch.hpp"
#include "core/data.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "core/forward_dynamics.hpp"
#include "core/integrators.hpp"
#include "core/simulate.hpp"
#include "core/time_optimal.hpp"
#if CHAINDYN_BENCH_HAVE_DART
#include "bench/dart_peer.hpp"
#endif
#if CHAINDYN_BENCH_HAVE_MUJOCO
#include "bench/mujoco_peer.hpp"
#endif
#if CHAINDYN_BENCH_HAVE_URDF
#include "core/urdf/robot.hpp"
#endif

namespace chaindyn::bench {
namespace {

constexpr int kStates = 64;  // power of two: the index wraps with a mask
constexpr int kBatch = 1000;  // states per InverseDynamicsBatch call
constexpr int kSimSteps = 1000;
constexpr double kDt = 1e-3;
// Relative agreement required between chaindyn and DART (and naive vs fast) at startup.
constexpr double kTol = 1e-12;
// After 1000 steps of a chaotic free swing, round-off differences grow: a looser bound.
constexpr double kSimTol = 1e-10;
// MuJoCo stores body and inertia orientations as unit quaternions (written with 17 digits here
// and renormalised by its compiler): agreement to a few 1e-14, not 1e-15.
constexpr double kMjTol = 1e-12;

struct BenchRobot {
  std::string name;
  Model model;
  std::string source;  // "urdf:<path>" or "in-code"
  std::vector<VectorXd> q, qd, qdd, tau;
  MatrixXd Bq, Bqd, Bqdd, Btau;  // kBatch states, one per column
#if CHAINDYN_BENCH_HAVE_DART
  std::unique_ptr<DartPeer> dart;
#endif
#if CHAINDYN_BENCH_HAVE_MUJOCO
  std::unique_ptr<MujocoPeer> mj;
#endif
};

// ---- models ------------------------------------------------------------------------------------

// The bundled URDF if it exists, loads and has the expected DOF; else the in-code model.
BenchRobot LoadRobot(const std::string& name, int expected_dof, Model (*in_code)()) {
  BenchRobot r;
  r.name = name;
#if CHAINDYN_BENCH_HAVE_URDF
  const char* env = std::getenv("CHAINDYN_ROBOTS_DIR");
  const std::filesystem::path file =
      std::filesystem::path(env && *env ? env : CHAINDYN_ROBOTS_DIR) / name / (name + ".urdf");
  if (std::filesystem::exists(file)) {
    try {
      urdf::LoadOptions options;
      options.package_paths = {file.parent_path().parent_path()};  // package://<robot>/... under robots/
      urdf::Robot robot = urdf::LoadUrdfFile(file, options);
      if (robot.model.dof() == expected_dof) {
        r.model = std::move(robot.model);
        r.source = "urdf:" + file.string();
      } else {
        std::fprintf(stderr, "chaindyn_bench: %s has %d DOF, expected %d; using the in-code model\n",
                     file.c_str(), robot.model.dof(), expected_dof);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "chaindyn_bench: cannot load %s (%s); using the in-code model\n", file.c_str(),
                   e.what());
    }
  }
#endif
  if (r.source.empty()) {
    r.model = in_code();
    r.source = "in-code";
  }
  (void)expected_dof;
  return r;
}

void FillStates(BenchRobot& r, unsigned seed) {
  std::mt19937 rng(seed);
  const int n = r.model.dof();
  auto random = [&](double scale) {
    std::uniform_real_distribution<double> U(-scale, scale);
    VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = U(rng);
    return v;
  };
  for (int k = 0; k < kStates; ++k) {
    r.q.push_back(random(2.5));     // rad
    r.qd.push_back(random(2.0));    // rad/s
    r.qdd.push_back(random(5.0));   // rad/s^2
    r.tau.push_back(random(10.0));  // N m
  }
  r.Bq.resize(n, kBatch);
  r.Bqd.resize(n, kBatch);
  r.Bqdd.resize(n, kBatch);
  r.Btau.resize(n, kBatch);
  for (int s = 0; s < kBatch; ++s) {
    r.Bq.col(s) = random(2.5);
    r.Bqd.col(s) = random(2.0);
    r.Bqdd.col(s) = random(5.0);
    r.Btau.col(s) = random(10.0);
  }
}

#if CHAINDYN_BENCH_HAVE_DART || CHAINDYN_BENCH_HAVE_MUJOCO
PeerModel ToPeerModel(const Model& m) {
  PeerModel pm;
  for (int i = 0; i < 3; ++i) pm.gravity[i] = m.gravity[i];
  for (int i = 0; i < m.dof(); ++i) {
    const Joint& j = m.joints[i];
    if (std::abs(j.scale - 1) > 1e-12)
      throw std::runtime_error("peer model: joint '" + j.name + "' has a non-unit screw axis");
    PeerBody b;
    b.parent = m.parent[i];
    const Matrix4d M = m.M[i].matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) b.M[4 * r + c] = M(r, c);
    for (int k = 0; k < 6; ++k) b.A[k] = j.unit[k];
    b.prismatic = j.type == JointType::kPrismatic;
    const SpatialInertia& I = m.inertia[i];
    b.mass = I.mass;
    for (int k = 0; k < 3; ++k) b.com[k] = I.com[k];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) b.Ic[3 * r + c] = I.inertia_com(r, c);
    pm.bodies.push_back(b);
  }
  return pm;
}
#endif

// ---- agreement checks ----------------------------------------------------------------------------

// ||a - b||_inf / ||b||_inf (absolute if b = 0)
double RelErr(const double* a, const double* b, int size) {
  double num = 0, den = 0;
  for (int i = 0; i < size; ++i) {
    num = std::max(num, std::abs(a[i] - b[i]));
    den = std::max(den, std::abs(b[i]));
  }
  return den > 0 ? num / den : num;
}

struct Checker {
  bool ok = true;
  void Expect(const std::string& what, double err, double tol) {
    const bool pass = err <= tol && std::isfinite(err);
    std::fprintf(stderr, "  %-52s max rel. diff %.2e  (tol %.0e)%s\n", what.c_str(), err, tol,
                 pass ? "" : "  <-- DISAGREE");
    ok = ok && pass;
  }
};

// Chaindyn's simulation loops, shared by the checks and the benchmarks. tau is constant.
// 1000 x (ABA + EulerStep):  q += qd dt + 1/2 qdd dt^2,  qd += qdd dt
void SimulateEuler(const Model& model, Data& data, VectorXd& q, VectorXd& qd, const VectorXd& tau) {
  for (int s = 0; s < kSimSteps; ++s) EulerStep(q, qd, ForwardDynamics(model, data, q, qd, tau), kDt);
}
// 1000 x classic RK4 on x = (q, qd), xdot = (qd, ABA(q, qd, tau)), in Data's integrator scratch.
void SimulateRk4(const Model& model, Data& d, VectorXd& q, VectorXd& qd, const VectorXd& tau) {
  const double h = kDt;
  for (int s = 0; s < kSimSteps; ++s) {
    d.k1q = qd;
    d.k1v = ForwardDynamics(model, d, q, qd, tau);
    d.qtmp = q + (0.5 * h) * d.k1q;
    d.vtmp = qd + (0.5 * h) * d.k1v;
    d.k2q = d.vtmp;
    d.k2v = ForwardDynamics(model, d, d.qtmp, d.vtmp, tau);
    d.qtmp = q + (0.5 * h) * d.k2q;
    d.vtmp = qd + (0.5 * h) * d.k2v;
    d.k3q = d.vtmp;
    d.k3v = ForwardDynamics(model, d, d.qtmp, d.vtmp, tau);
    d.qtmp = q + h * d.k3q;
    d.vtmp = qd + h * d.k3v;
    d.k4q = d.vtmp;
    d.k4v = ForwardDynamics(model, d, d.qtmp, d.vtmp, tau);
    q += (h / 6) * (d.k1q + 2 * d.k2q + 2 * d.k3q + d.k4q);
    qd += (h / 6) * (d.k1v + 2 * d.k2v + 2 * d.k3v + d.k4v);
  }
}

// chaindyn::Simulate (the API's entry point) from (q0, qd0), tau = 0, recording only the ends.
SimulationResult SimulateApi(const Model& model, Data& data, VecIn q0, VecIn qd0, Integrator integrator) {
  SimulationOptions opt;
  opt.dt = kDt;
  opt.steps = kSimSteps;
  opt.integrator = integrator;
  opt.loads = Loads::Of(model);
  opt.record_every = kSimSteps;
  return Simulate(model, data, q0, qd0, opt, TorqueFunction());
}

#if CHAINDYN_BENCH_HAVE_MUJOCO
// chaindyn against MuJoCo, same model, same states
void CheckMujoco(BenchRobot& r, Data& data, Checker& c) {
  const int n = r.model.dof();
  double e_id = 0, e_m = 0, e_fd = 0;
  VectorXd other(n);
  MatrixXd Mother(n, n);
  for (int k = 0; k < kStates; ++k) {
    r.mj->InverseDynamics(r.q[k].data(), r.qd[k].data(), r.qdd[k].data(), other.data());
    e_id = std::max(e_id, RelErr(InverseDynamics(r.model, data, r.q[k], r.qd[k], r.qdd[k]).data(), other.data(), n));
    r.mj->MassMatrix(r.q[k].data(), Mother.data());
    e_m = std::max(e_m, RelErr(MassMatrix(r.model, data, r.q[k]).data(), Mother.data(), n * n));
    r.mj->ForwardDynamics(r.q[k].data(), r.qd[k].data(), r.tau[k].data(), other.data());
    e_fd = std::max(e_fd, RelErr(ForwardDynamics(r.model, data, r.q[k], r.qd[k], r.tau[k]).data(), other.data(), n));
  }
  c.Expect("InverseDynamics vs MuJoCo mj_rne", e_id, kMjTol);
  c.Expect("MassMatrix vs MuJoCo mj_crb + mj_fullM", e_m, kMjTol);
  c.Expect("ForwardDynamics vs MuJoCo mj_crb + mj_rne + mj_solveM", e_fd, kMjTol);
  const VectorXd zero = VectorXd::Zero(n);
  VectorXd q = r.q[0], qd = r.qd[0], qo = r.q[0], qdo = r.qd[0], x(2 * n), xo(2 * n);
  SimulateRk4(r.model, data, q, qd, zero);
  r.mj->SimulateRk4(qo.data(), qdo.data(), zero.data(), kSimSteps, kDt);
  x << q, qd;
  xo << qo, qdo;
  c.Expect("Simulate1000RK4 final state vs MuJoCo", RelErr(x.data(), xo.data(), 2 * n), kSimTol);
}
#endif

bool CheckAgreement(BenchRobot& r) {
  const int n = r.model.dof();
  Data data(r.model);
  Checker c;
  std::fprintf(stderr, "chaindyn_bench: %s (%d DOF, %s), %d states\n", r.name.c_str(), n, r.source.c_str(),
               kStates);
  // chaindyn's fast algorithms against its naive (book) ones
  double e_crba = 0, e_aba = 0;
  for (int k = 0; k < kStates; ++k) {
    const MatrixXd Mn = MassMatrixNaive(r.model, data, r.q[k]);
    e_crba = std::max(e_crba, RelErr(MassMatrix(r.model, data, r.q[k]).data(), Mn.data(), n * n));
    const VectorXd qddn = ForwardDynamicsNaive(r.model, data, r.q[k], r.qd[k], r.tau[k]);
    e_aba = std::max(e_aba, RelErr(ForwardDynamics(r.model, data, r.q[k], r.qd[k], r.tau[k]).data(), qddn.data(), n));
  }
  c.Expect("MassMatrixCRBA vs MassMatrixNaive", e_crba, kTol);
  c.Expect("ForwardDynamicsABA vs ForwardDynamicsNaive", e_aba, kTol);

  // the batch entry point, every ISA of this CPU, against the single-state recursion
  MatrixXd Btau(n, kBatch);
  for (const BatchIsa isa : {BatchIsa::kBaseline, BatchIsa::kAvx2, BatchIsa::kAvx512}) {
    if (!BatchIsaSupported(isa)) continue;
    BatchData bd(r.model, isa);
    InverseDynamicsBatch(r.model, bd, r.Bq, r.Bqd, r.Bqdd, Btau);
    double e = 0;
    for (int s = 0; s < kBatch; ++s)
      e = std::max(e, RelErr(Btau.col(s).data(), InverseDynamics(r.model, data, r.Bq.col(s), r.Bqd.col(s), r.Bqdd.col(s)).data(), n));
    c.Expect(std::string("InverseDynamicsBatch (") + BatchIsaName(isa) + ") vs InverseDynamics", e, 1e-13);
    MatrixXd BM(n * n, kBatch), Bqdd(n, kBatch);
    MassMatrixBatch(r.model, bd, r.Bq, BM);
    ForwardDynamicsBatch(r.model, bd, r.Bq, r.Bqd, r.Btau, Bqdd);
    double em = 0, ef = 0, efn = 0, eabn = 0;
    for (int s = 0; s < kBatch; ++s) {
      em = std::max(em, RelErr(BM.col(s).data(), MassMatrix(r.model, data, r.Bq.col(s)).data(), n * n));
      const VectorXd aba = ForwardDynamics(r.model, data, r.Bq.col(s), r.Bqd.col(s), r.Btau.col(s));
      ef = std::max(ef, RelErr(Bqdd.col(s).data(), aba.data(), n));
      const VectorXd& naive = ForwardDynamicsNaive(r.model, data, r.Bq.col(s), r.Bqd.col(s), r.Btau.col(s));
      efn = std::max(efn, RelErr(Bqdd.col(s).data(), naive.data(), n));
      eabn = std::max(eabn, RelErr(aba.data(), naive.data(), n));
    }
    if (isa == BestBatchIsa()) {
      c.Expect("ForwardDynamicsBatch vs ForwardDynamicsNaive", efn, kTol);
      c.Expect("ForwardDynamicsABA vs ForwardDynamicsNaive (the batch's states)", eabn, kTol);
    }
    c.Expect(std::string("MassMatrixBatch (") + BatchIsaName(isa) + ") vs MassMatrix", em, 1e-13);
    // the same ABA in another order of operations: the difference is the rounding of the ABA
    // amplified by the conditioning of M, as between ForwardDynamics and ForwardDynamicsNaive
    // (kTol; ~1e-12 on the UR5 URDF, whose wrist inertias are ~1e-4 of the base's)
    c.Expect(std::string("ForwardDynamicsBatch (") + BatchIsaName(isa) + ") vs ForwardDynamics", ef, kTol);
  }

  // the benchmark's simulation loops against chaindyn::Simulate
  const VectorXd zero = VectorXd::Zero(n);
  VectorXd x(2 * n), xo(2 * n);
  for (const Integrator integrator : {Integrator::kEuler, Integrator::kRK4}) {
    VectorXd q = r.q[0], qd = r.qd[0];
    if (integrator == Integrator::kEuler) SimulateEuler(r.model, data, q, qd, zero);
    else SimulateRk4(r.model, data, q, qd, zero);
    const SimulationResult res = SimulateApi(r.model, data, r.q[0], r.qd[0], integrator);
    x << q, qd;
    xo << res.q.bottomRows<1>().transpose(), res.qd.bottomRows<1>().transpose();
    c.Expect(std::string("Simulate1000") + (integrator == Integrator::kEuler ? "Euler" : "RK4") +
                 " loop vs chaindyn::Simulate",
             res.ok ? RelErr(x.data(), xo.data(), 2 * n) : INFINITY, kSimTol);
  }

#if CHAINDYN_BENCH_HAVE_DART
  // chaindyn against DART, same model, same states
  double e_id = 0, e_m = 0, e_mn = 0, e_fd = 0, e_fdn = 0;
  VectorXd other(n);
  MatrixXd Mother(n, n);
  for (int k = 0; k < kStates; ++k) {
    const VectorXd tau = InverseDynamics(r.model, data, r.q[k], r.qd[k], r.qdd[k]);
    r.dart->InverseDynamics(r.q[k].data(), r.qd[k].data(), r.qdd[k].data(), other.data());
    e_id = std::max(e_id, RelErr(tau.data(), other.data(), n));

    const MatrixXd M = MassMatrix(r.model, data, r.q[k]);
    r.dart->MassMatrix(r.q[k].data(), Mother.data());
    e_m = std::max(e_m, RelErr(M.data(), Mother.data(), n * n));
    r.dart->MassMatrixNaive(r.q[k].data(), Mother.data());
    e_mn = std::max(e_mn, RelErr(M.data(), Mother.data(), n * n));

    const VectorXd qdd = ForwardDynamics(r.model, data, r.q[k], r.qd[k], r.tau[k]);
    r.dart->ForwardDynamics(r.q[k].data(), r.qd[k].data(), r.tau[k].data(), other.data());
    e_fd = std::max(e_fd, RelErr(qdd.data(), other.data(), n));
    r.dart->ForwardDynamicsNaive(r.q[k].data(), r.qd[k].data(), r.tau[k].data(), other.data());
    e_fdn = std::max(e_fdn, RelErr(qdd.data(), other.data(), n));
  }
  c.Expect("InverseDynamics vs DART computeInverseDynamics", e_id, kTol);
  c.Expect("MassMatrix vs DART getMassMatrix", e_m, kTol);
  c.Expect("MassMatrix vs DART naive (n x ID)", e_mn, kTol);
  c.Expect("ForwardDynamics vs DART computeForwardDynamics", e_fd, kTol);
  c.Expect("ForwardDynamics vs DART naive (ID + LDLT)", e_fdn, kTol);
  // Whole simulations from state 0 with tau = 0: final (q, qd) after 1000 steps.
  for (int rk4 = 0; rk4 < 2; ++rk4) {
    VectorXd q = r.q[0], qd = r.qd[0], qo = r.q[0], qdo = r.qd[0];
    if (rk4) SimulateRk4(r.model, data, q, qd, zero);
    else SimulateEuler(r.model, data, q, qd, zero);
    r.dart->Simulate(qo.data(), qdo.data(), zero.data(), kSimSteps, kDt, rk4 != 0);
    x << q, qd;
    xo << qo, qdo;
    c.Expect(std::string(rk4 ? "Simulate1000RK4" : "Simulate1000Euler") + " final state vs DART",
             RelErr(x.data(), xo.data(), 2 * n), kSimTol);
  }
#endif
#if CHAINDYN_BENCH_HAVE_MUJOCO
  CheckMujoco(r, data, c);
#endif
  return c.ok;
}

// The generated robots (no peers): CRBA vs the book's n ID calls, the batch on every ISA vs
// the single-state CRBA.
bool CheckGenerated(BenchRobot& r) {
  const int n = r.model.dof();
  Data data(r.model);
  Checker c;
  std::fprintf(stderr, "chaindyn_bench: %s (%d DOF, %s), %d states\n", r.name.c_str(), n, r.source.c_str(), kStates);
  double e_crba = 0;
  for (int k = 0; k < kStates; ++k) {
    const MatrixXd Mn = MassMatrixNaive(r.model, data, r.q[k]);
    e_crba = std::max(e_crba, RelErr(MassMatrix(r.model, data, r.q[k]).data(), Mn.data(), n * n));
  }
  c.Expect("MassMatrixCRBA vs MassMatrixNaive", e_crba, kTol);
  MatrixXd BM(n * n, kBatch);
  for (const BatchIsa isa : {BatchIsa::kBaseline, BatchIsa::kAvx2, BatchIsa::kAvx512}) {
    if (!BatchIsaSupported(isa)) continue;
    BatchData bd(r.model, isa);
    MassMatrixBatch(r.model, bd, r.Bq, BM);
    double em = 0;
    for (int s = 0; s < kBatch; ++s)
      em = std::max(em, RelErr(BM.col(s).data(), MassMatrix(r.model, data, r.Bq.col(s)).data(), n * n));
    c.Expect(std::string("MassMatrixBatch (") + BatchIsaName(isa) + ") vs MassMatrix", em, 1e-13);
  }
  return c.ok;
}

// ---- benchmarks ----------------------------------------------------------------------------------

// Runs body(k) for state k = 0, 1, ..., kStates-1, 0, ... and reports allocs_per_iter.
template <class Body>
void Loop(benchmark::State& st, Body&& body) {
  int k = 0;
  const std::uint64_t a0 = AllocationCount();
  for (auto _ : st) {
    body(k);
    k = (k + 1) & (kStates - 1);
  }
  const std::uint64_t allocs = AllocationCount() - a0;
  st.counters["allocs_per_iter"] =
      benchmark::Counter(static_cast<double>(allocs) / static_cast<double>(std::max<benchmark::IterationCount>(1, st.iterations())));
}

// For a benchmark whose iteration handles kBatch states: per_state = cpu time per state.
void PerState(benchmark::State& st) {
  st.SetItemsProcessed(st.iterations() * kBatch);
  st.counters["per_state"] = benchmark::Counter(kBatch, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void Register(const std::string& name, std::function<void(benchmark::State&)> fn) {
  benchmark::RegisterBenchmark(name.c_str(), [fn](benchmark::State& st) { fn(st); });
}

void RegisterMassMatrixBatch(BenchRobot& r) {
  const BenchRobot* R = &r;
  Register("MassMatrixBatch/" + r.name, [R](benchmark::State& st) {
    BatchData bd(R->model);
    MatrixXd M(R->model.dof() * R->model.dof(), kBatch);
    Loop(st, [&](int) {
      MassMatrixBatch(R->model, bd, R->Bq, M);
      benchmark::DoNotOptimize(M.data());
    });
    PerState(st);
  });
}

void RegisterMassMatrixCrba(BenchRobot& r) {
  const BenchRobot* R = &r;
  Register("MassMatrixCRBA/" + r.name, [R](benchmark::State& st) {
    Data d(R->model);
    Loop(st, [&](int k) { benchmark::DoNotOptimize(MassMatrix(R->model, d, R->q[k]).data()); });
  });
}

// The generated large-n robots: only the mass-matrix rows (the batch's cost per dof at large n).
void RegisterGenerated(BenchRobot& r) {
  RegisterMassMatrixCrba(r);
  RegisterMassMatrixBatch(r);
}

void RegisterChaindyn(BenchRobot& r) {
  const BenchRobot* R = &r;
  const std::string s = "/" + r.name;
  Register("InverseDynamics" + s, [R](benchmark::State& st) {
    Data d(R->model);
    Loop(st, [&](int k) { benchmark::DoNotOptimize(InverseDynamics(R->model, d, R->q[k], R->qd[k], R->qdd[k]).data()); });
  });
  for (const BatchIsa isa : {BatchIsa::kAvx512, BatchIsa::kAvx2, BatchIsa::kBaseline}) {
    if (!BatchIsaSupported(isa)) continue;
    const std::string name =
        isa == BestBatchIsa() ? "InverseDynamicsBatch" : std::string("InverseDynamicsBatch_") + BatchIsaName(isa);
    Register(name + s, [R, isa](benchmark::State& st) {
      BatchData bd(R->model, isa);
      MatrixXd tau(R->model.dof(), kBatch);
      Loop(st, [&](int) {
        InverseDynamicsBatch(R->model, bd, R->Bq, R->Bqd, R->Bqdd, tau);
        benchmark::DoNotOptimize(tau.data());
      });
      PerState(st);
    });
  }
  RegisterMassMatrixBatch(r);
  Register("ForwardDynamicsBatch" + s, [R](benchmark::State& st) {
    BatchData bd(R->model);
    MatrixXd qdd(R->model.dof(), kBatch);
    Loop(st, [&](int) {
      ForwardDynamicsBatch(R->model, bd, R->Bq, R->Bqd, R->Btau, qdd);
      benchmark::DoNotOptimize(qdd.data());
    });
    PerState(st);
  });
  Register("InverseDynamicsLoop" + s, [R](benchmark::State& st) {
    Data d(R->model);
    MatrixXd tau(R->model.dof(), kBatch);
    Loop(st, [&](int) {
      for (int k = 0; k < kBatch; ++k) tau.col(k) = InverseDynamics(R->model, d, R->Bq.col(k), R->Bqd.col(k), R->Bqdd.col(k));
      benchmark::DoNotOptimize(tau.data());
    });
    PerState(st);
  });
  Register("MassMatrixNaive" + s, [R](benchmark::State& st) {
    Data d(R->model);
    Loop(st, [&](int k) { benchmark::DoNotOptimize(MassMatrixNaive(R->model, d, R->q[k]).data()); });
  });
  RegisterMassMatrixCrba(r);
  Register("ForwardDynamicsNaive" + s, [R](benchmark::State& st) {
    Data d(R->model);
    Loop(st, [&](int k) { benchmark::DoNotOptimize(ForwardDynamicsNaive(R->model, d, R->q[k], R->qd[k], R->tau[k]).data()); });
  });
  Register("ForwardDynamicsABA" + s, [R](benchmark::State& st) {
    Data d(R->model);
    Loop(st, [&](int k) { benchmark::DoNotOptimize(ForwardDynamics(R->model, d, R->q[k], R->qd[k], R->tau[k]).data()); });
  });
  Register("Simulate1000Euler" + s, [R](benchmark::State& st) {
    Data d(R->model);
    const VectorXd zero = VectorXd::Zero(R->model.dof());
    VectorXd q(R->model.dof()), qd(R->model.dof());
    Loop(st, [&](int k) {
      q = R->q[k];
      qd = R->qd[k];
      SimulateEuler(R->model, d, q, qd, zero);
      benchmark::DoNotOptimize(q.data());
    });
  });
  Register("Simulate1000RK4" + s, [R](benchmark::State& st) {
    Data d(R->model);
    const VectorXd zero = VectorXd::Zero(R->model.dof());
    VectorXd q(R->model.dof()), qd(R->model.dof());
    Loop(st, [&](int k) {
      q = R->q[k];
      qd = R->qd[k];
      SimulateRk4(R->model, d, q, qd, zero);
      benchmark::DoNotOptimize(q.data());
    });
  });
  // The time-optimal time scaling (core/time_optimal.hpp) of a natural cubic spline through five
  // of the random states, on a 1000-point grid: three batched inverse dynamics over the grid plus
  // the backward and forward passes. Torque limits: the model's efforts where finite, else 100.
  Register("TimeOptimal1000" + s, [R](benchmark::State& st) {
    const int n = R->model.dof();
    MatrixXd waypoints(5, n);
    for (int k = 0; k < 5; ++k) waypoints.row(k) = R->q[k].transpose();
    const CubicSplinePath path(waypoints);
    TimeOptimalOptions o;
    o.tau_max.resize(n);
    for (int j = 0; j < n; ++j) {
      const double e = R->model.joints[j].limits.effort;
      o.tau_max[j] = std::isfinite(e) ? e : 100.0;
    }
    o.gravity = R->model.gravity;
    o.grid = 1000;
    o.joint_limits = false;
    try {
      Loop(st, [&](int) {
        const TimeOptimalResult res = TimeOptimalScaling(R->model, path, o);
        benchmark::DoNotOptimize(res.tau.data());
      });
    } catch (const std::exception& e) {
      st.SkipWithError(e.what());
    }
  });
  // chaindyn::Simulate as the API calls it (1001 dynamics evaluations, energy at both ends);
  // its allocations are the SimulationResult's storage, once per call, none per step.
  for (const Integrator integrator : {Integrator::kEuler, Integrator::kRK4}) {
    Register(std::string("SimulateApi1000") + (integrator == Integrator::kEuler ? "Euler" : "RK4") + s,
             [R, integrator](benchmark::State& st) {
               Data d(R->model);
               Loop(st, [&](int k) {
                 const SimulationResult res = SimulateApi(R->model, d, R->q[k], R->qd[k], integrator);
                 benchmark::DoNotOptimize(res.q.data());
               });
             });
  }
}

#if CHAINDYN_BENCH_HAVE_DART
void RegisterDart(BenchRobot& r) {
  BenchRobot* R = &r;
  const std::string s = "/" + r.name;
  const int n = r.model.dof();
  Register("DART_InverseDynamics" + s, [R, n](benchmark::State& st) {
    VectorXd out(n);
    Loop(st, [&](int k) {
      R->dart->InverseDynamics(R->q[k].data(), R->qd[k].data(), R->qdd[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  Register("DART_MassMatrixNaive" + s, [R, n](benchmark::State& st) {
    MatrixXd out(n, n);
    Loop(st, [&](int k) {
      R->dart->MassMatrixNaive(R->q[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  Register("DART_MassMatrixCRBA" + s, [R, n](benchmark::State& st) {
    MatrixXd out(n, n);
    Loop(st, [&](int k) {
      R->dart->MassMatrix(R->q[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  Register("DART_ForwardDynamicsNaive" + s, [R, n](benchmark::State& st) {
    VectorXd out(n);
    Loop(st, [&](int k) {
      R->dart->ForwardDynamicsNaive(R->q[k].data(), R->qd[k].data(), R->tau[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  Register("DART_ForwardDynamicsABA" + s, [R, n](benchmark::State& st) {
    VectorXd out(n);
    Loop(st, [&](int k) {
      R->dart->ForwardDynamics(R->q[k].data(), R->qd[k].data(), R->tau[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  for (int rk4 = 0; rk4 < 2; ++rk4) {
    Register(std::string(rk4 ? "DART_Simulate1000RK4" : "DART_Simulate1000Euler") + s, [R, n, rk4](benchmark::State& st) {
      const VectorXd zero = VectorXd::Zero(n);
      VectorXd q(n), qd(n);
      Loop(st, [&](int k) {
        q = R->q[k];
        qd = R->qd[k];
        R->dart->Simulate(q.data(), qd.data(), zero.data(), kSimSteps, kDt, rk4 != 0);
        benchmark::DoNotOptimize(q.data());
      });
    });
  }
}
#endif

#if CHAINDYN_BENCH_HAVE_MUJOCO
void RegisterMujoco(BenchRobot& r) {
  BenchRobot* R = &r;
  const std::string s = "/" + r.name;
  const int n = r.model.dof();
  Register("MJ_InverseDynamics" + s, [R, n](benchmark::State& st) {
    VectorXd out(n);
    Loop(st, [&](int k) {
      R->mj->InverseDynamics(R->q[k].data(), R->qd[k].data(), R->qdd[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  Register("MJ_MassMatrixCRBA" + s, [R, n](benchmark::State& st) {
    MatrixXd out(n, n);
    Loop(st, [&](int k) {
      R->mj->MassMatrix(R->q[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  Register("MJ_ForwardDynamicsABA" + s, [R, n](benchmark::State& st) {
    VectorXd out(n);
    Loop(st, [&](int k) {
      R->mj->ForwardDynamics(R->q[k].data(), R->qd[k].data(), R->tau[k].data(), out.data());
      benchmark::DoNotOptimize(out.data());
    });
  });
  Register("MJ_Simulate1000RK4" + s, [R, n](benchmark::State& st) {
    const VectorXd zero = VectorXd::Zero(n);
    VectorXd q(n), qd(n);
    Loop(st, [&](int k) {
      q = R->q[k];
      qd = R->qd[k];
      R->mj->SimulateRk4(q.data(), qd.data(), zero.data(), kSimSteps, kDt);
      benchmark::DoNotOptimize(q.data());
    });
  });
}
#endif

}  // namespace
}  // namespace chaindyn::bench

int main(int argc, char** argv) {
  using namespace chaindyn::bench;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;

  static std::vector<BenchRobot> robots;  // outlives the registered benchmarks
  static std::vector<BenchRobot> generated;  // the large-n rows: no peers, mass matrix only
  robots.reserve(2);
  try {
    robots.push_back(LoadRobot("ur5", 6, &Ur5Model));
    robots.push_back(LoadRobot("panda", 7, &PandaModel));
    unsigned seed = 1;
    for (BenchRobot& r : robots) {
      FillStates(r, seed++);
#if CHAINDYN_BENCH_HAVE_DART
      r.dart = std::make_unique<DartPeer>(ToPeerModel(r.model));
#endif
#if CHAINDYN_BENCH_HAVE_MUJOCO
      r.mj = std::make_unique<MujocoPeer>(ToPeerModel(r.model));
#endif
    }
    BenchRobot chain;
    chain.name = "chain48";
    chain.model = ChainModel(48);
    chain.source = "generated (bench/bench_robots.hpp ChainModel)";
    FillStates(chain, seed++);
    generated.push_back(std::move(chain));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chaindyn_bench: setting up the robots failed: %s\n", e.what());
    return 1;
  }

  {
    // The allocation counter must see Eigen's malloc and operator new, or allocs_per_iter lies.
    const std::uint64_t a0 = AllocationCount();
    { const chaindyn::VectorXd v = chaindyn::VectorXd::Ones(100); benchmark::DoNotOptimize(v.data()); }
    { auto p = std::make_unique<double>(1.0); benchmark::DoNotOptimize(p.get()); }
    if (AllocationCount() - a0 < 2) {
      std::fprintf(stderr, "chaindyn_bench: the allocation counter does not see allocations\n");
      return 1;
    }
  }

  bool ok = true;
  for (BenchRobot& r : robots) {
    ok = CheckAgreement(r) && ok;
    benchmark::AddCustomContext(r.name + "_model", r.source);
  }
  for (BenchRobot& r : generated) {
    ok = CheckGenerated(r) && ok;
    benchmark::AddCustomContext(r.name + "_model", r.source);
  }
  if (!ok) {
    std::fprintf(stderr, "chaindyn_bench: the libraries disagree (see above); not benchmarking\n");
    return 1;
  }
#if CHAINDYN_BENCH_HAVE_DART
  benchmark::AddCustomContext("dart", "DART 6.12 (libdart-dev)");
#endif
#if CHAINDYN_BENCH_HAVE_MUJOCO
  benchmark::AddCustomContext("mujoco", "MuJoCo " + MujocoPeer::Version());
#endif
  benchmark::AddCustomContext("batch_isa", chaindyn::BatchIsaName(chaindyn::BestBatchIsa()));

  for (BenchRobot& r : robots) RegisterChaindyn(r);
  for (BenchRobot& r : generated) RegisterGenerated(r);
#if CHAINDYN_BENCH_HAVE_DART
  for (BenchRobot& r : robots) RegisterDart(r);
#endif
#if CHAINDYN_BENCH_HAVE_MUJOCO
  for (BenchRobot& r : robots) RegisterMujoco(r);
#endif
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
