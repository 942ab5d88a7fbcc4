#include "render/render_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <thread>
#include <unordered_set>

#include "meshconv/client.hpp"
#include "render/worker_wire.hpp"

extern char** environ;

namespace chaindyn::render {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// The child's end of the socket closed under a request (it exited or was killed): the child is
// reaped; the request may be sent again to a new one.
class ChildGone : public RenderProcessError {
 public:
  using RenderProcessError::RenderProcessError;
};

std::mutex path_mutex;
fs::path configured_path;

std::uint64_t MeshBytes(const Mesh& m) {
  std::uint64_t n = 0;
  for (const MeshPart& p : m.parts) n += 4 * (p.positions.size() + p.normals.size() + p.indices.size());
  return n;
}

// Milliseconds left until t for poll(2): at least 0, at most a day.
int MillisLeft(Clock::time_point t) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(t - Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(left, 0, 86'400'000));
}

// Waits until fd is ready for `events` or `until` passes; false on timeout.
bool WaitFor(int fd, short events, Clock::time_point until) {
  for (;;) {
    pollfd p{fd, events, 0};
    const int r = ::poll(&p, 1, MillisLeft(until));
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno != EINTR) return false;
  }
}

}  // namespace

void SetRendererPath(const fs::path& path) {
  std::lock_guard lock(path_mutex);
  configured_path = path;
}

fs::path RendererPath() {
  fs::path configured;
  {
    std::lock_guard lock(path_mutex);
    configured = configured_path;
  }
#ifdef CHAINDYN_RENDERER_BUILD_PATH
  const char* build_path = CHAINDYN_RENDERER_BUILD_PATH;
#else
  const char* build_path = nullptr;
#endif
  return meshconv::FindHelperExecutable(configured, "CHAINDYN_RENDERER", "chaindyn-renderer", build_path);
}

RenderProcess::RenderProcess(fs::path executable) : exe_(std::move(executable)) {}

RenderProcess::~RenderProcess() { Stop(false); }

// The child's fd 0 and 1 are its end of one socket (SOCK_STREAM: sends that cannot raise
// SIGPIPE in the parent); stderr is the parent's; every other descriptor closed.
void RenderProcess::Start() {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw RenderProcessError(std::string("renderer process: socketpair: ") + std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&fa);
  posix_spawnattr_init(&attr);
  posix_spawn_file_actions_adddup2(&fa, sv[1], 0);
  posix_spawn_file_actions_adddup2(&fa, sv[1], 1);
  posix_spawn_file_actions_addclosefrom_np(&fa, 3);
  // The server blocks SIGTERM/SIGINT in every thread; the child starts with none blocked and
  // the default actions (it ends with its input, or when killed).
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  const std::string exe = exe_.string();
  char* argv[] = {const_cast<char*>(exe.c_str()), nullptr};
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &fa, &attr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  ::close(sv[1]);
  if (rc != 0) {
    ::close(sv[0]);
    throw RenderProcessError("renderer process " + exe + " cannot start: " + std::strerror(rc));
  }
  pid_ = pid;
  fd_ = sv[0];
  ++starts_;
  order_.clear();
  held_.clear();
  held_bytes_ = 0;
}

// Returns the child's wait status (-1 if none ran).
int RenderProcess::Stop(bool kill_now) {
  if (fd_ >= 0) ::close(fd_);  // the child reads the end of its input and exits
  fd_ = -1;
  if (pid_ <= 0) return -1;
  if (kill_now) ::kill(pid_, SIGKILL);
  int status = 0;
  const auto until = Clock::now() + std::chrono::seconds(1);
  while (::waitpid(pid_, &status, WNOHANG) == 0) {
    if (Clock::now() > until) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  pid_ = 0;
  return status;
}

void RenderProcess::Fail(const std::string& why, const RenderOptions& options) {
  Stop(true);
  if (Clock::now() > options.deadline) throw RenderTimeout();
  throw RenderProcessError("renderer process " + exe_.filename().string() + ": " + why);
}

// One request out, its reply in, by the picture's deadline plus the grace.
std::string RenderProcess::Exchange(const std::string& request, const RenderOptions& options) {
  const Clock::time_point until = options.deadline == Clock::time_point::max()
                                      ? Clock::now() + kNoDeadlineWait
                                      : std::max(options.deadline, Clock::now()) + kReplyGrace;
  const auto size = static_cast<std::uint32_t>(request.size());
  std::string out(reinterpret_cast<const char*>(&size), sizeof size);
  out += request;
  for (std::size_t sent = 0; sent < out.size();) {
    const ssize_t w = ::send(fd_, out.data() + sent, out.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (w > 0) {
      sent += static_cast<std::size_t>(w);
    } else if (w < 0 && (errno == EAGAIN || errno == EINTR)) {
      if (!WaitFor(fd_, POLLOUT, until)) Fail("did not take its request in time", options);
    } else {
      const std::string why = std::strerror(errno);
      Stop(true);
      throw ChildGone("renderer process " + exe_.filename().string() + " is gone (" + why + ")");
    }
  }
  std::string in;
  std::size_t want = sizeof(std::uint32_t);
  bool have_size = false;
  while (in.size() < want) {
    char buf[1 << 16];
    const ssize_t r = ::recv(fd_, buf, std::min(sizeof buf, want - in.size()), MSG_DONTWAIT);
    if (r > 0) {
      in.append(buf, static_cast<std::size_t>(r));
      if (!have_size && in.size() == sizeof(std::uint32_t)) {
        std::uint32_t n;
        std::memcpy(&n, in.data(), sizeof n);
        if (n > wire::kMaxMessageBytes) Fail("sent a reply of " + std::to_string(n) + " bytes", options);
        have_size = true;
        in.clear();
        in.reserve(n);
        want = n;
      }
    } else if (r < 0 && (errno == EAGAIN || errno == EINTR)) {
      if (!WaitFor(fd_, POLLIN, until)) Fail("did not answer in time", options);
    } else {
      const int status = Stop(false);
      const std::string how = status >= 0 && WIFSIGNALED(status)
                                  ? "was killed by signal " + std::to_string(WTERMSIG(status))
                                  : "exited";
      throw ChildGone("renderer process " + exe_.filename().string() + " " + how + " during a picture");
    }
  }
  return in;
}

// The request for one picture: the meshes it draws are sent unless the child holds them, and
// become the most recently drawn; what the child holds of meshes this process has freed is
// forgotten, and past kChildMeshBytes the least recently drawn (never one this picture draws).
// A mesh's id is its address: unique among live meshes, and an entry whose mesh has died (its
// address possibly reused by a new one) is told apart by its weak_ptr.
std::string RenderProcess::Prepare(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options,
                                   bool rgba) {
  wire::Request req;
  req.scene = scene;
  req.options = options;
  req.want_rgba = rgba;
  auto forget = [&](std::uint64_t id) {
    auto it = held_.find(id);
    held_bytes_ -= it->second.first.bytes;
    order_.erase(it->second.second);
    held_.erase(it);
    req.forget.push_back(id);
  };
  for (auto it = held_.begin(); it != held_.end();) {
    const std::uint64_t id = it->first;
    ++it;
    if (held_.at(id).first.mesh.expired()) forget(id);
  }
  std::unordered_set<std::uint64_t> used;
  req.visual_meshes.assign(meshes.meshes.size(), 0);
  for (std::size_t v = 0; v < meshes.meshes.size(); ++v) {
    const std::shared_ptr<const Mesh>& m = meshes.meshes[v];
    if (!m) continue;
    const auto id = static_cast<std::uint64_t>(reinterpret_cast<std::uintptr_t>(m.get()));
    req.visual_meshes[v] = id;
    if (!used.insert(id).second) continue;
    if (auto it = held_.find(id); it != held_.end()) {
      order_.splice(order_.begin(), order_, it->second.second);
      continue;
    }
    const std::uint64_t bytes = MeshBytes(*m);
    order_.push_front(id);
    held_.emplace(id, std::make_pair(Held{m, bytes}, order_.begin()));
    held_bytes_ += bytes;
    req.add.emplace_back(id, m);
  }
  while (held_bytes_ > kChildMeshBytes && !order_.empty() && !used.count(order_.back())) forget(order_.back());
  return wire::EncodeRequest(req);
}

std::string RenderProcess::Draw(const Scene& scene, const RobotMeshes& meshes, const RenderOptions& options, bool rgba,
                                Camera& camera) {
  // A child that died between pictures (killed, out of memory) is replaced before this one:
  // nothing of it was in flight.
  if (int status = 0; pid_ != 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) {
    pid_ = 0;
    Stop(false);
  }
  if (pid_ == 0) Start();
  std::string payload;
  try {
    payload = Exchange(Prepare(scene, meshes, options, rgba), options);
  } catch (const ChildGone&) {
    // Gone under this request (it may have died just before it, unseen above): once more, with
    // a new child that is sent every mesh. A second loss is this picture's failure.
    if (Clock::now() > options.deadline) throw RenderTimeout();
    Start();
    try {
      payload = Exchange(Prepare(scene, meshes, options, rgba), options);
    } catch (const ChildGone&) {
      if (Clock::now() > options.deadline) throw RenderTimeout();
      throw;
    }
  }
  wire::Reply reply;
  try {
    reply = wire::DecodeReply(payload);
  } catch (const wire::WireError& e) {
    Fail(e.what(), options);
  }
  switch (reply.kind) {
    case wire::ReplyKind::kOk:
      camera = reply.camera;
      return std::move(reply.bytes);
    case wire::ReplyKind::kTimeout:
      throw RenderTimeout();
    case wire::ReplyKind::kTooManyTriangles:
      throw TooManyTriangles(reply.triangles, reply.limit);
    case wire::ReplyKind::kInvalidArgument:
      throw InvalidArgument(reply.argument, reply.message);
    case wire::ReplyKind::kError:
      break;
  }
  throw std::runtime_error(reply.message);
}

}  // namespace chaindyn::render
