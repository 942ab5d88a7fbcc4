#include "render/frames.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "render/caption.hpp"

namespace chaindyn::render {

FrameSampler::FrameSampler(std::vector<double> times, MatrixXd q, double fps, Sampling sampling,
                           const FrameLimits& limits)
    : t_(std::move(times)), q_(std::move(q)), fps_(fps), sampling_(sampling) {
  if (t_.empty()) throw InvalidArgument("times", "times is empty: a trajectory needs at least one sample");
  if (static_cast<Eigen::Index>(t_.size()) != q_.rows())
    throw InvalidArgument("q", "q has " + std::to_string(q_.rows()) + " rows, times has " + std::to_string(t_.size()) +
                                   " entries");
  for (size_t j = 0; j < t_.size(); ++j) {
    if (!std::isfinite(t_[j])) throw InvalidArgument("times", "times[" + std::to_string(j) + "] is not finite");
    if (j > 0 && t_[j] < t_[j - 1])
      throw InvalidArgument("times", "times is not non-decreasing at index " + std::to_string(j));
  }
  if (!q_.allFinite()) throw InvalidArgument("q", "q is not finite");
  if (!std::isfinite(fps) || fps <= 0 || fps > limits.max_fps)
    throw InvalidArgument("fps", "fps must be in (0, " + std::to_string(static_cast<int>(limits.max_fps)) + "]");
  // K = max(1, ceil(duration fps - 1e-9))
  const double duration = t_.back() - t_.front();
  const double k = std::ceil(duration * fps - 1e-9);
  if (k > limits.max_frames)
    throw InvalidArgument("fps", "a " + std::to_string(duration) + " s trajectory at " + std::to_string(fps) +
                                     " fps has " + std::to_string(static_cast<long long>(k)) +
                                     " frames, the limit is " + std::to_string(limits.max_frames));
  frames_ = std::max(1, static_cast<int>(k));
}

double FrameSampler::frame_time(int k) const {
  if (k < 0 || k >= frames_)
    throw InvalidArgument("frame", "frame " + std::to_string(k) + " is outside [0, " + std::to_string(frames_) + ")");
  return t_.front() + k / fps_;
}

void FrameSampler::StateAt(int k, VectorXd& out) const {
  const double t = frame_time(k);
  // j: the last sample with t_j <= t (upper_bound - 1); t >= t_0 always
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const size_t j = static_cast<size_t>(std::max<std::ptrdiff_t>(0, (it - t_.begin()) - 1));
  if (j + 1 >= t_.size()) {
    out = q_.row(static_cast<Eigen::Index>(t_.size() - 1)).transpose();
    return;
  }
  const double t0 = t_[j], t1 = t_[j + 1];
  if (sampling_ == Sampling::kNearest) {
    out = q_.row(static_cast<Eigen::Index>((t1 - t < t - t0) ? j + 1 : j)).transpose();
    return;
  }
  // q = q_j + s (q_{j+1} - q_j),  s = (t - t_j) / (t_{j+1} - t_j)
  const double s = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
  out = (q_.row(static_cast<Eigen::Index>(j)) * (1 - s) + q_.row(static_cast<Eigen::Index>(j + 1)) * s).transpose();
}

VectorXd FrameSampler::StateAt(int k) const {
  VectorXd q;
  StateAt(k, q);
  return q;
}

namespace {
// The states of a robot with mimic joints are over its independent coordinates (coupling.dof()
// columns); the full tree's (model.dof()) are accepted too.
void CheckFrameColumns(const urdf::Robot& robot, const FrameSampler& frames) {
  if (frames.dof() != robot.coupling.dof() && frames.dof() != robot.model.dof())
    throw InvalidArgument("q", "q has " + std::to_string(frames.dof()) + " columns, the robot has " +
                                   std::to_string(robot.coupling.dof()) + " joints");
}

// What BuildScene draws: q_full = G q + o (the interpolation is linear and the coupling affine,
// so expanding the interpolated state equals interpolating the expanded ones).
const VectorXd& FullJoints(const urdf::Robot& robot, const VectorXd& q, VectorXd& q_full) {
  if (robot.coupling.identity() || q.size() == robot.model.dof()) return q;
  q_full.resize(robot.model.dof());
  robot.coupling.ToFull(q, q_full);
  return q_full;
}

// Hull points and bounds of the frames, for framing (frames.hpp): all of frame 0, and of the
// other frames the points within kReachFactor R0 of the base origin, R0 the largest distance of
// a frame-0 point from it. Base-fixed links are in every frame; a part that flies away (a
// diverged run) is left out of the camera and the grid instead of shrinking the robot.
// Throws RenderTimeout once `deadline` has passed (checked per frame).
void Sweep(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames, AlignedBox3d* box,
           std::vector<Vector3d>* hull,
           std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max()) {
  CheckFrameColumns(robot, frames);
  const std::vector<AlignedBox3d>* mb = meshes.local_bounds.size() == robot.visuals.size() ? &meshes.local_bounds : nullptr;
  Data data(robot.model);
  VectorXd q, q_full;
  double reach = 0;
  for (int k = 0; k < frames.frame_count(); ++k) {
    if (std::chrono::steady_clock::now() > deadline) throw RenderTimeout();
    frames.StateAt(k, q);
    const Scene s = BuildScene(robot, data, FullJoints(robot, q, q_full), mb);
    if (k == 0) {
      for (const Vector3d& p : s.hull) reach = std::max(reach, p.norm());
      reach = kReachFactor * std::max(reach, 0.1);
    }
    for (const Vector3d& p : s.hull) {
      if (!(p.norm() <= reach)) continue;
      if (box) box->extend(p);
      if (hull) hull->push_back(p);
    }
  }
}
}  // namespace

AlignedBox3d TrajectoryBounds(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames) {
  AlignedBox3d box;
  Sweep(robot, meshes, frames, &box, nullptr);
  return box;
}

Camera TrajectoryCamera(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames,
                        const RenderOptions& options) {
  CheckRenderOptions(options);
  if (options.camera) return *options.camera;
  if (options.frame_bounds && !options.frame_bounds->isEmpty())
    return DefaultCamera(*options.frame_bounds, options.width, options.height);
  std::vector<Vector3d> hull;
  Sweep(robot, meshes, frames, nullptr, &hull, options.deadline);
  return DefaultCamera(hull, options.width, options.height);
}

RenderOptions TrajectoryFraming(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames,
                                const RenderOptions& options) {
  CheckRenderOptions(options);
  RenderOptions o = options;
  if (o.camera && o.frame_bounds) return o;
  AlignedBox3d box;
  std::vector<Vector3d> hull;
  Sweep(robot, meshes, frames, &box, &hull, options.deadline);
  if (!o.camera)
    o.camera = o.frame_bounds && !o.frame_bounds->isEmpty() ? DefaultCamera(*o.frame_bounds, o.width, o.height)
                                                           : DefaultCamera(hull, o.width, o.height);
  if (!o.frame_bounds) o.frame_bounds = box;
  return o;
}

namespace {
std::string RenderOne(Renderer& renderer, const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames,
                      int k, const RenderOptions& fixed, Data& data, VectorXd& q) {
  frames.StateAt(k, q);
  const std::vector<AlignedBox3d>* mb = meshes.local_bounds.size() == robot.visuals.size() ? &meshes.local_bounds : nullptr;
  VectorXd q_full;
  const Scene scene = BuildScene(robot, data, FullJoints(robot, q, q_full), mb);
  if (fixed.caption.empty() && fixed.time_caption) {
    RenderOptions o = fixed;
    o.caption = TimeCaption(frames.frame_time(k));
    return renderer.RenderPng(scene, meshes, o);
  }
  return renderer.RenderPng(scene, meshes, fixed);
}
}  // namespace

std::string RenderFramePng(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames, int k,
                           const RenderOptions& options) {
  frames.frame_time(k);  // checks k
  CheckRenderOptions(options);
  const RenderOptions fixed = TrajectoryFraming(robot, meshes, frames, options);
  Data data(robot.model);
  VectorXd q;
  return RenderOne(*AcquireRenderer(), robot, meshes, frames, k, fixed, data, q);
}

void RenderFramesPng(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames,
                     const RenderOptions& options, int first, int last, int threads,
                     const std::function<void(int, std::string&&)>& sink) {
  if (first < 0 || last > frames.frame_count() || first > last)
    throw InvalidArgument("frames", "frame range [" + std::to_string(first) + ", " + std::to_string(last) +
                                        ") is outside [0, " + std::to_string(frames.frame_count()) + ")");
  CheckRenderOptions(options);
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, std::max(1, last - first));
  const RenderOptions fixed = TrajectoryFraming(robot, meshes, frames, options);

  std::atomic<int> next{first};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](bool on_caller) {
    try {
      // one OSMesa context per worker; the caller borrows a shared one
      std::unique_ptr<Renderer> own;
      std::optional<RendererLease> lease;
      Renderer* renderer = nullptr;
      if (on_caller) renderer = &*lease.emplace(AcquireRenderer());
      else renderer = (own = std::make_unique<Renderer>()).get();
      Data data(robot.model);
      VectorXd q;
      for (int k = next++; k < last && !failed; k = next++) sink(k, RenderOne(*renderer, robot, meshes, frames, k, fixed, data, q));
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(work, false);
  work(true);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace chaindyn::render
