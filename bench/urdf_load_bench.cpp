// bench/urdf_load_bench.cpp — URDF load time of every bundled robot (core/urdf), registered
// as LoadUrdf/<robot>. One iteration = LoadUrdfFile: read the file, the pre-urdfdom checks
// (text scan, TinyXML scan, tree check), urdfdom, the model build, mesh URI resolution (with
// file-system checks) and the load-time mass-matrix singularity check.
#include <benchmark/benchmark.h>

#include <string>

#include "core/urdf/robot.hpp"

namespace {

void LoadUrdf(benchmark::State& state, const std::string& name) {
  const std::filesystem::path robots = CHAINDYN_ROBOTS_DIR;
  chaindyn::urdf::LoadOptions opt;
  opt.package_paths = {robots};
  const auto file = robots / name / (name + ".urdf");
  for (auto _ : state) {
    chaindyn::urdf::Robot r = chaindyn::urdf::LoadUrdfFile(file, opt);
    benchmark::DoNotOptimize(r.model.joints.data());
  }
}

const bool kRegistered = [] {
  for (const char* name : {"planar_2r", "mr_example", "ur5", "panda", "iiwa14", "scara"})
    benchmark::RegisterBenchmark((std::string("LoadUrdf/") + name).c_str(),
                                 [name](benchmark::State& s) { LoadUrdf(s, name); })
        ->Unit(benchmark::kMicrosecond);
  return true;
}();

}  // namespace
