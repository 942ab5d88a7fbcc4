// chaindyn/bench/render_bench.cpp — the renderer's speed on the bundled robots (docs/render.md).
//
//   RenderFrame/<robot>        BuildScene + draw + readback + PNG of one 640x480 frame, one
//                              thread, the pose changing every iteration (goal Panda <= 12 ms)
//   RenderOnly/<robot>         the same without the PNG (draw + 2x2 resolve)
//   RenderFrameNoAA/<robot>    RenderFrame without the 2x2 supersampling
//   EncodePng/640x480          the PNG encoder alone on a rendered Panda frame
//   FirstFrame/<robot>         empty mesh cache: load the meshes, build, draw, PNG (goal <= 100 ms)
//   CreateContext              a new OSMesa context (once per worker thread)
//   SimulationFrames/<robot>/<threads>  all 120 frames of a 2 s simulation at 60 fps through
//                              RenderFramesPng; items/s = frames/s (goal >= 150 on both cores)
//   FramesBy/panda/processes:P/threads:T  the same 120 frames, T threads with a renderer each,
//                              in this process (P = 0) or in chaindyn-renderer children (P = 1)
//
// The robots are robots/<name>/<name>.urdf loaded with package paths = robots/.
// On a loaded machine run with LP_NUM_THREADS=0: llvmpipe then rasterises on the calling
// thread, so the CPU column is the whole cost of a frame (docs/render.md).
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <thread>
#include <map>
#include <memory>
#include <string>

#include "render/frames.hpp"
#include "render/png.hpp"
#include "render/render_process.hpp"
#include "render/renderer.hpp"

#ifdef CHAINDYN_BENCH_HAVE_URDF
#include "core/urdf/robot.hpp"

namespace chaindyn::bench {
namespace {
namespace fs = std::filesystem;
using namespace chaindyn::render;

struct LoadedRobot {
  urdf::Robot robot;
  RobotMeshes meshes;
};

fs::path RobotsDir() { return fs::path(CHAINDYN_ROBOTS_DIR); }

urdf::Robot Load(const std::string& name) {
  urdf::LoadOptions o;
  o.package_paths = {RobotsDir()};
  return urdf::LoadUrdfFile(RobotsDir() / name / (name + ".urdf"), o);
}

const LoadedRobot& Robot(const std::string& name) {
  static std::map<std::string, std::unique_ptr<LoadedRobot>> robots;
  auto& slot = robots[name];
  if (!slot) {
    slot = std::make_unique<LoadedRobot>();
    slot->robot = Load(name);
    slot->meshes = LoadRobotMeshes(slot->robot, DefaultMeshCache(), true);
  }
  return *slot;
}

// A 2 s swing through the joint ranges sampled at 1 kHz: q_i(t) = c_i + a_i sin(pi t + i).
FrameSampler Swing(const Model& m, double fps) {
  const int N = 2001;
  std::vector<double> t(N);
  MatrixXd q(N, m.dof());
  for (int j = 0; j < N; ++j) {
    t[j] = j * 1e-3;
    for (int i = 0; i < m.dof(); ++i) {
      const JointLimits& l = m.joints[i].limits;
      const bool bounded = std::isfinite(l.lower) && std::isfinite(l.upper);
      const double c = bounded ? 0.5 * (l.lower + l.upper) : 0.0, a = bounded ? 0.3 * (l.upper - l.lower) : 1.0;
      q(j, i) = c + a * std::sin(3.14159265358979 * t[j] + i);
    }
  }
  return FrameSampler(std::move(t), std::move(q), fps);
}

void RenderFrame(benchmark::State& state, const std::string& name, bool png, int supersample) {
  const LoadedRobot& r = Robot(name);
  const FrameSampler frames = Swing(r.robot.model, 30);
  RenderOptions o;
  o.supersample = supersample;
  o.camera = TrajectoryCamera(r.robot, r.meshes, frames, o);
  o.frame_bounds = TrajectoryBounds(r.robot, r.meshes, frames);
  Renderer& renderer = ThreadRenderer();
  Data data(r.robot.model);
  VectorXd q;
  int k = 0;
  size_t bytes = 0;
  for (auto _ : state) {
    frames.StateAt(k, q);
    k = (k + 1) % frames.frame_count();
    const Scene scene = BuildScene(r.robot, data, q, &r.meshes.local_bounds);
    if (png) {
      const std::string out = renderer.RenderPng(scene, r.meshes, o);
      bytes += out.size();
      benchmark::DoNotOptimize(out.data());
    } else {
      const Image img = renderer.Render(scene, r.meshes, o);
      benchmark::DoNotOptimize(img.rgba.data());
    }
  }
  state.counters["triangles"] = static_cast<double>(r.meshes.triangles);
  if (png) state.counters["png_kB"] = bytes / 1e3 / std::max<double>(1, state.iterations());
}

void FirstFrame(benchmark::State& state, const std::string& name) {
  const urdf::Robot robot = Load(name);
  const VectorXd q = VectorXd::Zero(robot.model.dof());
  Renderer& renderer = ThreadRenderer();
  RenderOptions o;
  for (auto _ : state) {
    MeshCache cache;  // nothing loaded yet
    const RobotMeshes meshes = LoadRobotMeshes(robot, cache, true);
    const Scene scene = BuildScene(robot, q, &meshes.local_bounds);
    const std::string png = renderer.RenderPng(scene, meshes, o);
    benchmark::DoNotOptimize(png.data());
  }
}

void SimulationFrames(benchmark::State& state, const std::string& name) {
  const LoadedRobot& r = Robot(name);
  const FrameSampler frames = Swing(r.robot.model, 60);  // 120 frames
  const int threads = static_cast<int>(state.range(0));
  RenderOptions o;
  for (auto _ : state) {
    size_t bytes = 0;
    RenderFramesPng(r.robot, r.meshes, frames, o, 0, frames.frame_count(), threads,
                    [&](int, std::string&& png) { __atomic_add_fetch(&bytes, png.size(), __ATOMIC_RELAXED); });
    benchmark::DoNotOptimize(bytes);
  }
  state.SetItemsProcessed(state.iterations() * frames.frame_count());
  state.counters["frames"] = frames.frame_count();
}

// 120 frames of the swing drawn by `threads` threads, each with its own renderer: in this
// process (processes = 0: llvmpipe rasterizes one picture of the process at a time) or each a
// chaindyn-renderer child (processes = 1). Wall time; the CPU column misses the children's.
void FramesBy(benchmark::State& state, const std::string& name) {
  const LoadedRobot& r = Robot(name);
  const FrameSampler frames = Swing(r.robot.model, 60);
  const bool processes = state.range(0) != 0;
  const int threads = static_cast<int>(state.range(1));
  std::vector<std::unique_ptr<Renderer>> renderers;
  for (int i = 0; i < threads; ++i)
    renderers.push_back(processes ? std::make_unique<Renderer>(std::make_unique<RenderProcess>(RendererPath()))
                                  : std::make_unique<Renderer>());
  const RenderOptions fixed = TrajectoryFraming(r.robot, r.meshes, frames, RenderOptions());
  auto draw = [&](Renderer& renderer, std::atomic<int>& next) {
    Data data(r.robot.model);
    VectorXd q;
    for (int k = next++; k < frames.frame_count(); k = next++) {
      frames.StateAt(k, q);
      benchmark::DoNotOptimize(renderer.RenderPng(BuildScene(r.robot, data, q, &r.meshes.local_bounds), r.meshes, fixed));
    }
  };
  std::atomic<int> warm{0};
  for (auto& renderer : renderers) draw(*renderer, warm);  // contexts made, meshes sent
  for (auto _ : state) {
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    for (int i = 1; i < threads; ++i) pool.emplace_back(draw, std::ref(*renderers[i]), std::ref(next));
    draw(*renderers[0], next);
    for (auto& t : pool) t.join();
  }
  state.SetItemsProcessed(state.iterations() * frames.frame_count());
}

void EncodePngBench(benchmark::State& state) {
  const LoadedRobot& r = Robot("panda");
  const Scene scene = BuildScene(r.robot, VectorXd::Zero(r.robot.model.dof()), &r.meshes.local_bounds);
  const Image img = ThreadRenderer().Render(scene, r.meshes, RenderOptions());
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string png = EncodePng(img.rgba.data(), img.width, img.height);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_kB"] = bytes / 1e3;
}

void CreateContext(benchmark::State& state) {
  for (auto _ : state) {
    Renderer r;
    benchmark::DoNotOptimize(&r);
  }
}

bool Register() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(RobotsDir(), ec))
    if (fs::exists(e.path() / (e.path().filename().string() + ".urdf"))) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  for (const std::string& n : names) {
    benchmark::RegisterBenchmark(("RenderFrame/" + n).c_str(), RenderFrame, n, true, 2)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("RenderOnly/" + n).c_str(), RenderFrame, n, false, 2)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("RenderFrameNoAA/" + n).c_str(), RenderFrame, n, true, 1)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("FirstFrame/" + n).c_str(), FirstFrame, n)->Unit(benchmark::kMillisecond);
  }
  for (const char* n : {"panda", "ur5"})
    if (std::find(names.begin(), names.end(), n) != names.end())
      benchmark::RegisterBenchmark((std::string("SimulationFrames/") + n).c_str(), SimulationFrames, std::string(n))
          ->Arg(1)
          ->Arg(2)
          ->MeasureProcessCPUTime()
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
  if (std::find(names.begin(), names.end(), "panda") != names.end()) {
    benchmark::RegisterBenchmark("EncodePng/640x480", EncodePngBench)->Unit(benchmark::kMillisecond);
    if (!RendererPath().empty())
      benchmark::RegisterBenchmark("FramesBy/panda", FramesBy, std::string("panda"))
          ->ArgNames({"processes", "threads"})
          ->Args({0, 1})
          ->Args({0, 2})
          ->Args({1, 1})
          ->Args({1, 2})
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("CreateContext", CreateContext)->Unit(benchmark::kMillisecond);
  return true;
}

const bool registered = Register();

}  // namespace
}  // namespace chaindyn::bench
#endif  // CHAINDYN_BENCH_HAVE_URDF
