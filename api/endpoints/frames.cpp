// chaindyn/api/endpoints/frames.cpp — the frames of a stored simulation,
// GET /simulations/{id}/frames/{k}.png (drawn on first request, cached in the store), and the
// viewer page that plays them, GET /simulations/{id}/view.
//
// A frame is drawn with the renderer (render/frames.hpp) under a slot of DrawSlots: frames a
// request waits for take one at once, frames drawn ahead of a viewer (ReadAhead, on the
// Service's background threads) only while a core is idle. Two requests for one frame draw it
// once (FrameFlights).
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "api/endpoints/picture.hpp"
#include "api/endpoints/simulations.hpp"
#include "api/endpoints/single_flight.hpp"
#include "api/http/background.hpp"
#include "api/http/http.hpp"
#include "api/http/service.hpp"
#include "api/wire/problem.hpp"
#include "render/frames.hpp"
#include "render/mesh_cache.hpp"
#include "render/viewer_page.hpp"

namespace chaindyn::api::endpoints::simulation {

namespace {

// Frames are drawn at the requested fps, or (no render requested) at up to 30 fps.
render::RenderOptions FrameOptions(const StoredSimulation& s) {
  render::RenderOptions o;
  o.width = s.width;
  o.height = s.height;
  if (!s.camera_json.empty()) {
    const auto c = nlohmann::json::parse(s.camera_json);
    render::Camera cam;
    auto v3 = [&](const char* k, Vector3d& out) {
      if (c.contains(k)) out = Vector3d(c[k][0].get<double>(), c[k][1].get<double>(), c[k][2].get<double>());
    };
    v3("position", cam.position);
    v3("target", cam.target);
    v3("up", cam.up);
    if (c.contains("fov_deg")) cam.fov_deg = c["fov_deg"].get<double>();
    o.camera = cam;
  }
  return o;
}

render::FrameSampler Sampler(const StoredSimulation& s) {
  render::FrameLimits fl;
  fl.max_frames = std::max(1, s.frame_count);
  fl.max_fps = std::max(fl.max_fps, s.fps);
  return render::FrameSampler(s.t, s.q, s.fps, render::Sampling::kInterpolate, fl);
}

// The camera and grid box of every frame of a simulation: fixed by a sweep over the whole
// trajectory (render::TrajectoryFraming), made once per simulation and kept here, not once per
// frame request (the sweep is one scene per frame: O(frames) work for every frame fetched).
// Bounded: past kMaxEntries it starts again empty. Ids are never reused, so an entry is never
// stale; a deleted simulation's entry just waits for the next clear.
class FramingCache {
 public:
  // `options` with the simulation's camera and grid box (the rest, e.g. the request's deadline,
  // stays the caller's).
  render::RenderOptions Framed(const std::string& id, const urdf::Robot& robot, const render::RobotMeshes& meshes,
                               const render::FrameSampler& frames, render::RenderOptions options) {
    {
      std::lock_guard lock(mutex_);
      if (auto it = framing_.find(id); it != framing_.end()) {
        options.camera = it->second.camera;
        options.frame_bounds = it->second.bounds;
        return options;
      }
    }
    options = render::TrajectoryFraming(robot, meshes, frames, options);
    std::lock_guard lock(mutex_);
    if (framing_.size() >= kMaxEntries) framing_.clear();
    framing_.emplace(id, Framing{*options.camera, *options.frame_bounds});
    return options;
  }

 private:
  struct Framing {
    render::Camera camera;
    render::AlignedBox3d bounds;
  };
  static constexpr std::size_t kMaxEntries = 4096;
  std::mutex mutex_;
  std::map<std::string, Framing> framing_;
};

// Never destroyed (as the two below): a frame drawn ahead by a background thread of a Service
// that is itself a static (the fuzz harness's) may still run while static destructors do.
FramingCache& Framings() {
  static FramingCache* cache = new FramingCache;
  return *cache;
}

// A frame drawn, and whether the store kept it (frames are drawn ahead only while it does).
struct DrawnFrame {
  std::string png;
  bool cached = false;
};

// Frames being drawn: a second request for a frame in progress waits for that one.
SingleFlight<DrawnFrame>& FrameFlights() {
  static SingleFlight<DrawnFrame>* flights = new SingleFlight<DrawnFrame>;
  return *flights;
}

// Simulation frames being drawn now, for requests and ahead of them. A request's frame is drawn
// at once; a frame drawn ahead waits until fewer than `cores` are being drawn, so read-ahead
// fills idle cores the moment they free and never competes with what clients wait for.
class DrawSlots {
 public:
  void Enter() {
    std::lock_guard lock(mutex_);
    ++active_;
  }
  // Enters once fewer than `cores` frames are being drawn; false if that takes beyond `until`.
  bool EnterBelow(int cores, std::chrono::steady_clock::time_point until) {
    std::unique_lock lock(mutex_);
    if (!freed_.wait_until(lock, until, [&] { return active_ < cores; })) return false;
    ++active_;
    return true;
  }
  void Leave() {
    {
      std::lock_guard lock(mutex_);
      --active_;
    }
    freed_.notify_one();
  }

 private:
  std::mutex mutex_;
  std::condition_variable freed_;
  int active_ = 0;
};

DrawSlots& Slots() {
  static DrawSlots* slots = new DrawSlots;  // never destroyed, as FrameFlights
  return *slots;
}

// Holds a slot of Slots() for its scope (entered by the caller).
struct SlotHeld {
  ~SlotHeld() { Slots().Leave(); }
};

// Draws frame k of simulation s (within `deadline`) and caches it in the store. Takes a slot of
// Slots() while it draws, unless the caller holds one for it (`take_slot` false).
DrawnFrame DrawFrame(Service& service, const StoredSimulation& s, int k,
                     std::chrono::steady_clock::time_point deadline, bool take_slot = true) {
  RobotPtr robot = SimulationRobot(service, s);
  CheckVisuals(service.limits(), *robot->robot, "");
  const render::RobotMeshes meshes = render::LoadRobotMeshes(*robot->robot, render::DefaultMeshCache(), false);
  const render::FrameSampler sampler = Sampler(s);
  render::RenderOptions options = FrameOptions(s);
  options.max_triangles = service.limits().max_triangles;
  options.deadline = deadline;
  options = Framings().Framed(s.id, *robot->robot, meshes, sampler, options);
  DrawnFrame frame;
  {
    std::optional<SlotHeld> own;
    if (take_slot) {
      Slots().Enter();
      own.emplace();
    }
    frame.png = render::RenderFramePng(*robot->robot, meshes, sampler, k, options);
  }
  service.metrics().frames_rendered.fetch_add(1, std::memory_order_relaxed);
  try {
    frame.cached = service.store().WriteFrame(s.id, k, frame.png);
  } catch (const std::exception&) {
    // The cache is an optimisation: a full disk still serves the frame.
  }
  return frame;
}

std::string FrameKey(const StoredSimulation& s, int k) { return s.id + "/" + std::to_string(k); }

// Speculative: a frame that finds the cores busy this long is not worth its wait (and a
// stopping server joins the pool's threads within it).
constexpr std::chrono::milliseconds kSlotWait{500};

// Frames first..last (at most the last frame) queued for the background threads. Each waits
// (up to kSlotWait) until fewer frames than cores are being drawn, then is drawn unless it is
// cached or being drawn by then; a request for it meanwhile joins the draw (FrameFlights).
// Called when the store keeps frames: the asked frame came from its cache, or was just kept
// (a frame drawn ahead and not kept would be drawn again).
void ReadAhead(Service& service, const SimulationPtr& s, int first, int last) {
  BackgroundPool& pool = service.background();
  const int cores = static_cast<int>(pool.threads());
  for (int j = first; j <= std::min(last, s->frame_count - 1); ++j)
    pool.Post(FrameKey(*s, j), [&service, s, j, cores] {
      if (!Slots().EnterBelow(cores, std::chrono::steady_clock::now() + kSlotWait)) return;
      const SlotHeld slot;
      std::string png;
      if (service.store().ReadFrame(s->id, j, png)) return;
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::microseconds(static_cast<long long>(service.limits().compute_timeout_s * 1e6));
      FrameFlights().TryDo(FrameKey(*s, j), [&] { return DrawFrame(service, *s, j, deadline, false); });
    });
}

}  // namespace

void GetFrame(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  const std::string& ks = call.params.at(1);
  int k = -1;
  if (ks.empty() || ks.size() > 9 || ks.find_first_not_of("0123456789") != std::string::npos ||
      (k = std::stoi(ks)) >= s->frame_count)
    throw NotFound("simulation " + s->id + " has frames 0.." + std::to_string(s->frame_count - 1) + ", not " + ks);
  // A viewer asks for the frames in order, one at a time: without read-ahead a core idles while
  // each frame travels to the client and its next request comes back. So frames k+1..k+N
  // (--frame-readahead) are drawn in the background: all of them after a cold frame, the one
  // frame entering the window after a cached one.
  const int n = call.service.limits().frame_readahead;
  std::string png;
  if (call.service.store().ReadFrame(s->id, k, png)) {
    if (n > 0) ReadAhead(call.service, s, k + n, k + n);
  } else {
    DrawnFrame frame = FrameFlights().Do(FrameKey(*s, k), [&] { return DrawFrame(call.service, *s, k, call.deadline); });
    png = std::move(frame.png);
    if (n > 0 && frame.cached) ReadAhead(call.service, s, k + 1, k + n);
  }
  call.res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  call.ReplyText(std::move(png), "image/png");
}

void GetView(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  render::ViewerPageOptions o;
  o.title = "chaindyn: " + s->robot + " simulation " + s->id.substr(0, 8);
  o.frame_urls = render::SimulationFrameUrls(s->frame_count);
  o.fps = s->fps;
  o.t0 = s->t.empty() ? 0 : s->t.front();
  o.plot_url = render::kSimulationPlotUrl;
  o.width = s->width;
  o.height = s->height;
  if (!s->ok) o.notes.push_back("failed (" + s->status + ") at step " + std::to_string(s->failed_step) + ": " + s->message);
  for (const auto& w : s->warnings)
    if (s->ok || w.kind != s->status) o.notes.push_back("warning " + w.kind + ": " + w.detail);
  // The URLs are relative to the page's own route /simulations/{id}/view: "frames/k.png".
  call.ReplyText(render::ViewerPage(o), "text/html; charset=utf-8");
}

}  // namespace chaindyn::api::endpoints::simulation
