// chaindyn/render/worker_wire.hpp — the messages between a process that draws through a
// renderer process (render/render_process.hpp) and that process (chaindyn-renderer,
// render/worker_main.cpp).
//
// Why processes: llvmpipe has one rasterizer per screen and OSMesa one screen per process; a
// context queues its scene to that rasterizer under the screen's mutex, so the pictures of one
// process are rasterized one at a time whatever the number of contexts (docs/render.md). A
// process per core gives each core its own rasterizer.
//
// Framing: every message is a little-endian u32 byte count followed by that many bytes.
//   request  "CDR1", u32 n_forget, n_forget x u64 mesh id   (meshes the worker drops)
//            u32 n_new, n_new x (u64 id, Mesh)               (meshes it keeps from now on)
//            u32 n_visuals, n_visuals x u64 id (0 = none)    (RobotMeshes::meshes by visual)
//            Scene, RenderOptions, u8 want (0 = PNG, 1 = RGBA pixels)
//   reply    u8 kind, then by kind:
//            kOk              Camera (the one drawn with), then the PNG or the rows of RGBA
//            kTimeout         nothing (RenderTimeout)
//            kTooManyTriangles u64 triangles, u64 limit
//            kInvalidArgument string argument, string message
//            kError           string message
// Doubles and floats travel as their bytes: a picture drawn in the worker is bit-identical to
// the one drawn in process (tested). The deadline travels as steady_clock nanoseconds
// (CLOCK_MONOTONIC, the same clock in every process of the machine).
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "render/camera.hpp"
#include "render/mesh_cache.hpp"
#include "render/renderer.hpp"
#include "render/scene.hpp"

namespace chaindyn::render::wire {

// Most bytes one message may hold (a request with new meshes, a reply with 4096 x 4096 RGBA).
inline constexpr std::uint32_t kMaxMessageBytes = 512u << 20;

// A message that does not decode: short, over a bound, an unknown kind.
class WireError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Request {
  std::vector<std::uint64_t> forget;
  std::vector<std::pair<std::uint64_t, std::shared_ptr<const Mesh>>> add;
  std::vector<std::uint64_t> visual_meshes;  // per visual; 0 = no mesh (primitive or placeholder)
  Scene scene;
  RenderOptions options;
  bool want_rgba = false;
};

enum class ReplyKind : std::uint8_t { kOk = 0, kTimeout = 1, kTooManyTriangles = 2, kInvalidArgument = 3, kError = 4 };

struct Reply {
  ReplyKind kind = ReplyKind::kError;
  Camera camera;
  std::string bytes;               // kOk: the PNG or the RGBA rows (top to bottom)
  std::uint64_t triangles = 0, limit = 0;
  std::string argument, message;
};

// Payloads (without the u32 byte count in front).
std::string EncodeRequest(const Request& r);
Request DecodeRequest(std::string_view payload);
std::string EncodeReply(const Reply& r);
Reply DecodeReply(std::string_view payload);

}  // namespace chaindyn::render::wire
