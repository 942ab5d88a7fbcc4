// chaindyn/render/render_process.hpp — pictures drawn in a chaindyn-renderer child process
// (render/worker_main.cpp; messages in render/worker_wire.hpp), so that pictures drawn at once
// are rasterized at once: one OSMesa process rasterizes its pictures one at a time
// (docs/render.md, "Renderer processes").
//
// RenderProcess is one child, used by one thread at a time (the shared renderers lend it as a
// Renderer: SetRendererProcesses in renderer.hpp). It is started on the first picture and again
// after it died. Meshes go to the child once: the parent keeps a mirror of what the child holds
// (by address, with a weak_ptr that tells a freed mesh from a new one at the same address; the
// mirror keeps no mesh alive), and the child forgets a mesh once this process has freed it, and
// the least recently drawn past kChildMeshBytes.
//
// Failures: the child's RenderTimeout, TooManyTriangles and InvalidArgument are rethrown as
// they are. A child that exits, crashes, sends garbage or does not answer by the picture's
// deadline plus kReplyGrace (kNoDeadlineWait without a deadline) is killed, and Draw throws
// RenderTimeout if the deadline has passed, else RenderProcessError; the next picture starts a
// new child. Nothing of a child's failure reaches the parent's memory.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <list>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "render/camera.hpp"
#include "render/mesh_cache.hpp"
#include "render/renderer.hpp"
#include "render/scene.hpp"

namespace chaindyn::render {

// The child failed (not the picture): it exited, crashed, broke the protocol, or hung.
class RenderProcessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RenderProcess {
 public:
  static constexpr std::uint64_t kChildMeshBytes = 128ull << 20;
  static constexpr std::chrono::seconds kReplyGrace{2};
  static constexpr std::chrono::seconds kNoDeadlineWait{120};

  explicit RenderProcess(std::filesystem::path executable);
  ~RenderProcess();  // closes the child's input (it exits), reaps it, kills it after 1 s
  RenderProcess(const RenderProcess&) = delete;
  RenderProcess& operator=(const RenderProcess&) = delete;

  // Draws in the child: the PNG (rgba = false) or the RGBA rows top to bottom; `camera` gets
  // the camera the picture was drawn with. Throws as described above.
  std::string Draw(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options, bool rgba,
                   Camera& camera);

  pid_t pid() const { return pid_; }  // 0 when no child runs
  int starts() const { return starts_; }  // children started so far

 private:
  void Start();
  int Stop(bool kill_now);  // the child's wait status, -1 if none ran
  [[noreturn]] void Fail(const std::string& why, const RenderOptions& options);
  std::string Prepare(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options, bool rgba);
  std::string Exchange(const std::string& request, const RenderOptions& options);

  std::filesystem::path exe_;
  pid_t pid_ = 0;
  int fd_ = -1;
  int starts_ = 0;
  // What the child holds: most recently drawn first.
  struct Held {
    std::weak_ptr<const Mesh> mesh;
    std::uint64_t bytes;
  };
  std::list<std::uint64_t> order_;
  std::unordered_map<std::uint64_t, std::pair<Held, std::list<std::uint64_t>::iterator>> held_;
  std::uint64_t held_bytes_ = 0;
};

// The renderer executable: SetRendererPath(path) if called, else $CHAINDYN_RENDERER, else
// `chaindyn-renderer` beside the running executable (/proc/self/exe), else the build tree's;
// empty if none is found.
void SetRendererPath(const std::filesystem::path& path);
std::filesystem::path RendererPath();

}  // namespace chaindyn::render
