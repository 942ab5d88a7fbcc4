// chaindyn/render/frames.hpp — the frames of a simulation: which state each video frame shows,
// one camera for all of them, and rendering many frames in parallel.
//
// Frame k (k = 0 .. K-1) shows time t_k = t_0 + k / fps, with
//   K = max(1, ceil((t_end - t_0) fps - 1e-9)),
// so a 2 s simulation at 30 fps has 60 frames (t = 0 .. 59/30 s) whatever its time step.
// The state at t_k is linearly interpolated between the two samples around it,
//   q(t_k) = q_j + (t_k - t_j) / (t_{j+1} - t_j) (q_{j+1} - q_j),   t_j <= t_k < t_{j+1},
// or, with Sampling::kNearest, the sample nearest in time (ties to the earlier one).
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "render/renderer.hpp"

namespace chaindyn::render {

enum class Sampling { kInterpolate, kNearest };

// max_frames is the caller's bound (the API passes each simulation's frame count, itself
// bounded by its --max-frames); unbounded by default.
struct FrameLimits {
  double max_fps = 240;
  int max_frames = std::numeric_limits<int>::max();
};

class FrameSampler {
 public:
  // times: s, non-decreasing, finite (N samples, N >= 1); q: N x n, one row per sample.
  // Throws InvalidArgument("times" / "q" / "fps" / "frames") naming what is wrong.
  FrameSampler(std::vector<double> times, MatrixXd q, double fps, Sampling sampling = Sampling::kInterpolate,
               const FrameLimits& limits = {});

  int frame_count() const { return frames_; }
  int dof() const { return static_cast<int>(q_.cols()); }
  double fps() const { return fps_; }
  // t_k (s). Throws InvalidArgument("frame") for k outside [0, frame_count()).
  double frame_time(int k) const;
  // q(t_k) into out (n x 1).
  void StateAt(int k, VectorXd& out) const;
  VectorXd StateAt(int k) const;

 private:
  std::vector<double> t_;
  MatrixXd q_;
  double fps_;
  Sampling sampling_;
  int frames_;
};

// Framing a trajectory: the camera and the grid cover the whole robot at frame 0 (q0) and, of
// every other frame, what lies within kReachFactor R0 of the base origin, R0 the largest
// distance of a frame-0 point from it (at least 0.1 m). A chain's reach changes with its pose,
// but not by this much; what goes beyond (a part flying away in a diverged run) leaves the
// picture rather than shrinking the robot to a speck.
inline constexpr double kReachFactor = 3.0;

// Frames carry their time as a caption (TimeCaption(t_k), "t = 1.20 s") unless
// options.caption is set or options.time_caption is false.

// The box the grid of every frame covers (the framed points above).
AlignedBox3d TrajectoryBounds(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames);

// The camera every frame of this simulation is drawn with when options.camera is unset: the
// auto-framed 3/4 view of the framed hull points (of options.frame_bounds if set).
// Cheap enough to recompute per frame request (one FK per frame), or cache it with the
// simulation and pass it as options.camera.
Camera TrajectoryCamera(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames,
                        const RenderOptions& options);

// `options` with the camera and the grid box fixed for every frame of this trajectory: unset
// ones become TrajectoryCamera's camera and TrajectoryBounds's box (one sweep over every frame
// for both). A caller that draws the frames of one trajectory over many calls computes this once
// and passes it: RenderFramePng with both set draws without sweeping the trajectory again.
RenderOptions TrajectoryFraming(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames,
                                const RenderOptions& options);

// Frame k as a PNG, on this thread's renderer. options.camera unset: TrajectoryCamera, so a
// lone frame is the same picture as the same frame of RenderFramesPng.
std::string RenderFramePng(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames, int k,
                           const RenderOptions& options);

// Renders frames [first, last) on `threads` workers (each with its own OSMesa context; 0 = the
// hardware concurrency) and hands each PNG to sink(k, png) on the worker thread that made it
// (sink must be thread-safe; frames arrive out of order). The first exception stops the rest
// and is rethrown here.
void RenderFramesPng(const urdf::Robot& robot, const RobotMeshes& meshes, const FrameSampler& frames,
                     const RenderOptions& options, int first, int last, int threads,
                     const std::function<void(int, std::string&&)>& sink);

}  // namespace chaindyn::render
