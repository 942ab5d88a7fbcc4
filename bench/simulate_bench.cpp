// bench/simulate_bench.cpp — the core's time for exactly what POST /simulate computes, so the
// service's overhead is a like-for-like ratio (docs/load.md). One iteration = core Simulate on
// the bundled URDF robot as the server loads it (the Panda's fingers are a mimic pair, so the
// coupled entry point over its 8 coordinates), every step recorded, the energy per record:
//
//   SimulateRequest10sRK4/<robot>/<limits>   10 s at dt = 1 ms, RK4, from rest at the middle of
//                                            every joint's range, no torque; limits = enforce
//                                            (the API's default: the arm falls onto its stops
//                                            and rests there) or ignore (the book's equations)
//
// The request it stands for: {"robot": "panda", "q0": mid-range, "qd0": 0, "dt": 0.001,
// "duration": 10, "integrator": "rk4", "joint_limits": ...} (bench/load/cpu_per_request.py).
#include <benchmark/benchmark.h>

#ifdef CHAINDYN_BENCH_HAVE_URDF
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/coupled_dynamics.hpp"
#include "core/joint_coupling.hpp"
#include "core/simulate.hpp"
#include "core/urdf/robot.hpp"

namespace {
using namespace chaindyn;

void SimulateRequest(benchmark::State& state, const std::string& name, JointLimitMode limits) {
  const std::filesystem::path robots = CHAINDYN_ROBOTS_DIR;
  urdf::LoadOptions lo;
  lo.package_paths = {robots};
  const urdf::Robot robot = urdf::LoadUrdfFile(robots / name / (name + ".urdf"), lo);
  const std::vector<Joint> coords = CoordinateJoints(robot.model, robot.coupling);
  const int n = robot.coupling.dof();
  VectorXd q0(n), qd0 = VectorXd::Zero(n);
  for (int a = 0; a < n; ++a) {
    const JointLimits& l = coords[a].limits;
    q0[a] = std::isfinite(l.lower) && std::isfinite(l.upper) ? 0.5 * (l.lower + l.upper) : 0.0;
  }
  SimulationOptions opt;
  opt.dt = 1e-3;
  opt.steps = 10000;
  opt.integrator = Integrator::kRK4;
  opt.joint_limits = limits;
  CoupledData data(robot.model, robot.coupling);
  for (auto _ : state) {
    SimulationResult r = Simulate(robot.model, robot.coupling, data, q0, qd0, opt, TorqueFunction());
    if (!r.ok) state.SkipWithError("the simulation failed");
    benchmark::DoNotOptimize(r.q.data());
  }
}

const bool kRegistered = [] {
  for (const char* name : {"panda", "ur5"})
    for (JointLimitMode mode : {JointLimitMode::kEnforce, JointLimitMode::kIgnore})
      benchmark::RegisterBenchmark(
          (std::string("SimulateRequest10sRK4/") + name + "/" + JointLimitModeName(mode)).c_str(),
          [name, mode](benchmark::State& s) { SimulateRequest(s, name, mode); })
          ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace
#endif
