// chaindyn-renderer — draws pictures for the process that started it (render/render_process.hpp),
// with its own OSMesa screen, so that N such processes rasterize N pictures at once
// (render/worker_wire.hpp says why and what the messages hold).
//
// Reads requests from fd 0 and writes one reply per request to fd 1 (both ends of one socket);
// stderr is the parent's. Keeps the meshes it is sent until told to forget them. Exits 0 at the
// end of its input (the parent closed it or died), 2 on a message it cannot decode (the parent
// then starts a new one). Takes no arguments and opens no files.
#include <malloc.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>

#include "render/renderer.hpp"
#include "render/worker_wire.hpp"

namespace {

using namespace chaindyn::render;

// false at the end of the input (before any byte of the message).
bool ReadAll(int fd, char* p, std::size_t n, bool at_start) {
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd, p + got, n - got);
    if (r > 0) {
      got += static_cast<std::size_t>(r);
    } else if (r == 0) {
      if (got == 0 && at_start) return false;
      std::fprintf(stderr, "chaindyn-renderer: input ended inside a message\n");
      std::exit(2);
    } else if (errno != EINTR) {
      std::fprintf(stderr, "chaindyn-renderer: read: %s\n", std::strerror(errno));
      std::exit(2);
    }
  }
  return true;
}

void WriteAll(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) std::exit(0);  // the parent is gone
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

wire::Reply Draw(Renderer& renderer, const wire::Request& req, const RobotMeshes& meshes) {
  wire::Reply reply;
  try {
    if (req.want_rgba) {
      Image img = renderer.Render(req.scene, meshes, req.options);
      reply.bytes.assign(reinterpret_cast<const char*>(img.rgba.data()), img.rgba.size());
    } else {
      reply.bytes = renderer.RenderPng(req.scene, meshes, req.options);
    }
    reply.camera = renderer.last_camera();
    reply.kind = wire::ReplyKind::kOk;
  } catch (const RenderTimeout&) {
    reply.kind = wire::ReplyKind::kTimeout;
  } catch (const TooManyTriangles& e) {
    reply.kind = wire::ReplyKind::kTooManyTriangles;
    reply.triangles = e.triangles();
    reply.limit = e.limit();
  } catch (const chaindyn::InvalidArgument& e) {
    reply.kind = wire::ReplyKind::kInvalidArgument;
    reply.argument = e.argument();
    reply.message = e.what();
  } catch (const std::exception& e) {
    reply.kind = wire::ReplyKind::kError;
    reply.message = e.what();
  }
  return reply;
}

}  // namespace

int main(int argc, char**) {
  if (argc != 1) {
    std::fprintf(stderr, "chaindyn-renderer takes no arguments: it is started by chaindyn-server\n");
    return 2;
  }
  std::signal(SIGPIPE, SIG_IGN);
  // As the server: freed picture buffers (a supersampled frame is ~5 MB) stay mapped for the
  // next picture instead of going back to the kernel and faulting in again, zeroed, every frame.
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (!(tunables && std::strstr(tunables, "glibc.malloc.")) && !std::getenv("MALLOC_MMAP_THRESHOLD_") &&
      !std::getenv("MALLOC_TRIM_THRESHOLD_")) {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
  }
  std::unordered_map<std::uint64_t, std::shared_ptr<const Mesh>> kept;
  std::optional<Renderer> renderer;
  std::string payload;
  for (;;) {
    std::uint32_t n = 0;
    if (!ReadAll(0, reinterpret_cast<char*>(&n), sizeof n, true)) return 0;
    if (n > wire::kMaxMessageBytes) {
      std::fprintf(stderr, "chaindyn-renderer: a message of %u bytes is over the bound\n", n);
      return 2;
    }
    payload.resize(n);
    ReadAll(0, payload.data(), n, false);
    wire::Request req;
    try {
      req = wire::DecodeRequest(payload);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "chaindyn-renderer: %s\n", e.what());
      return 2;
    }
    for (std::uint64_t id : req.forget) kept.erase(id);
    for (auto& [id, mesh] : req.add) kept[id] = std::move(mesh);
    RobotMeshes meshes;
    meshes.meshes.resize(req.visual_meshes.size());
    for (std::size_t v = 0; v < req.visual_meshes.size(); ++v)
      if (const std::uint64_t id = req.visual_meshes[v]; id != 0) {
        const auto it = kept.find(id);
        if (it == kept.end()) {
          std::fprintf(stderr, "chaindyn-renderer: visual %zu names mesh %llu, which it was not sent\n", v,
                       static_cast<unsigned long long>(id));
          return 2;
        }
        meshes.meshes[v] = it->second;
      }
    wire::Reply reply;
    try {
      if (!renderer) renderer.emplace();  // the context, made on the first request
      reply = Draw(*renderer, req, meshes);
    } catch (const std::exception& e) {
      reply.kind = wire::ReplyKind::kError;
      reply.message = e.what();
    }
    const std::string out = wire::EncodeReply(reply);
    const auto size = static_cast<std::uint32_t>(out.size());
    WriteAll(1, reinterpret_cast<const char*>(&size), sizeof size);
    WriteAll(1, out.data(), out.size());
  }
}
