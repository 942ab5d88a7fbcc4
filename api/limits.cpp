// chaindyn/api/limits.cpp — the settings table (flags, env vars, defaults).
#include "api/limits.hpp"

#include <charconv>
#include <stdexcept>

namespace chaindyn::api {

namespace {
std::string Num(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
template <class T>
T ParseNumber(const std::string& flag, const std::string& text, T lo) {
  T v{};
  auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw std::invalid_argument("--" + flag + ": '" + text + "' is not a number");
  if (v < lo) throw std::invalid_argument("--" + flag + ": must be >= " + Num(static_cast<double>(lo)));
  return v;
}
}  // namespace

std::string EnvName(const std::string& flag) {
  std::string e = "CHAINDYN_";
  for (char c : flag) e += c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return e;
}

std::vector<Setting> Settings(const Options& d) {
  const Limits& l = d.limits;
  std::string pp;
  for (const auto& p : d.package_paths) {
    if (!pp.empty()) pp += ':';
    pp += p.string();
  }
  return {
      {"host", "ADDR", "address to listen on (0.0.0.0 in a container)", d.host},
      {"port", "PORT", "TCP port (0: any free port)", std::to_string(d.port)},
      {"robots", "DIR", "folder of bundled robots (<dir>/<name>.urdf or <dir>/<name>/<name>.urdf)",
       d.robots_dir.empty() ? "robots/ next to the binary's source tree" : d.robots_dir.string()},
      {"package-path", "DIRS", "extra roots for package:// mesh URIs, ':'-separated", pp.empty() ? "(none)" : pp},
      {"data", "DIR", "uploaded robots and simulation results (shared by replicas)",
       d.data_dir.empty() ? "./data" : d.data_dir.string()},
      {"threads", "N", "worker threads; one serves a keep-alive connection, so >= concurrent connections",
       std::to_string(d.threads)},
      {"renderers", "N",
       "OpenGL (OSMesa) contexts shared by all requests that draw; more than the cores only costs memory (~14 MB each)",
       d.renderers > 0 ? std::to_string(d.renderers) : "2 x hardware threads"},
      {"access-log", "FILE", "one line per request: '-' = stderr, 'off', or a file", d.access_log},
      {"api-key", "KEY",
       "require 'Authorization: Bearer KEY' or 'X-API-Key: KEY' on every route but /healthz (401 otherwise)",
       d.api_key.empty() ? "(none: no authentication)" : "(set)"},
      {"cors-origin", "ORIGIN", "answer CORS requests from this origin ('*' for any); CORS is off when empty",
       d.cors_origin.empty() ? "(off)" : d.cors_origin},
      {"max-body-bytes", "BYTES", "largest request body (413 above)", std::to_string(l.max_body_bytes)},
      {"max-batch", "N", "largest \"states\" batch", std::to_string(l.max_batch)},
      {"max-steps-dof", "N", "largest simulation: steps * dof", std::to_string(l.max_steps_dof)},
      {"max-frames", "N", "most frames of one simulation (duration * fps)", std::to_string(l.max_frames)},
      {"max-pixels", "N", "largest image: width * height", std::to_string(l.max_pixels)},
      {"max-image-side", "PX", "largest image width or height", std::to_string(l.max_image_side)},
      {"max-visuals", "N", "most <visual> elements of a robot that is drawn (one draw call each)",
       std::to_string(l.max_visuals)},
      {"max-urdf-bytes", "BYTES", "largest URDF text", std::to_string(l.max_urdf_bytes)},
      {"max-upload-files", "N", "most mesh files in one robot upload", std::to_string(l.max_upload_files)},
      {"max-json-depth", "N", "deepest nesting of a request document", std::to_string(l.max_json_depth)},
      {"max-ik-iterations", "N", "most inverse-kinematics iterations", std::to_string(l.max_ik_iterations)},
      {"compute-timeout", "SECONDS", "longest single computation (503 above)", Num(l.compute_timeout_s)},
      {"read-timeout", "SECONDS", "a client sending slower than this is cut off", std::to_string(l.read_timeout_s)},
      {"write-timeout", "SECONDS", "a client reading slower than this is cut off", std::to_string(l.write_timeout_s)},
      {"keep-alive-timeout", "SECONDS", "idle keep-alive connections close after this",
       std::to_string(l.keep_alive_timeout_s)},
      {"keep-alive-max", "N", "requests per keep-alive connection", std::to_string(l.keep_alive_max)},
      {"inline-robot-cache", "N", "inline URDFs kept parsed (LRU)", std::to_string(l.inline_robot_cache)},
      {"result-cache", "N", "simulation results kept in memory (LRU)", std::to_string(l.result_cache)},
      {"result-ttl", "SECONDS",
       "a simulation result (trajectory, frames, plot) is kept this long after it is made, then deleted (0 = forever)",
       std::to_string(l.result_ttl_s)},
      {"max-result-bytes", "BYTES",
       "bound of the result store; a simulation that would exceed it gets 507, live results are never evicted (0 = none)",
       std::to_string(l.max_result_bytes)},
  };
}

void SetOption(Options& o, const std::string& f, const std::string& v) {
  Limits& l = o.limits;
  if (f == "host") o.host = v;
  else if (f == "port") o.port = ParseNumber<int>(f, v, 0);
  else if (f == "robots") o.robots_dir = v;
  else if (f == "package-path") {
    std::size_t start = 0;
    while (start <= v.size()) {
      const std::size_t end = v.find(':', start);
      const std::string part = v.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (!part.empty()) o.package_paths.emplace_back(part);
      if (end == std::string::npos) break;
      start = end + 1;
    }
  } else if (f == "data") o.data_dir = v;
  else if (f == "threads") o.threads = ParseNumber<int>(f, v, 1);
  else if (f == "renderers") o.renderers = ParseNumber<int>(f, v, 1);
  else if (f == "access-log") o.access_log = v;
  else if (f == "api-key") o.api_key = v;
  else if (f == "cors-origin") o.cors_origin = v;
  else if (f == "max-body-bytes") l.max_body_bytes = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-batch") l.max_batch = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-steps-dof") l.max_steps_dof = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-frames") l.max_frames = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-pixels") l.max_pixels = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-image-side") l.max_image_side = ParseNumber<int>(f, v, 1);
  else if (f == "max-visuals") l.max_visuals = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-urdf-bytes") l.max_urdf_bytes = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-upload-files") l.max_upload_files = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "max-json-depth") l.max_json_depth = ParseNumber<int>(f, v, 2);
  else if (f == "max-ik-iterations") l.max_ik_iterations = ParseNumber<int>(f, v, 1);
  else if (f == "compute-timeout") l.compute_timeout_s = ParseNumber<double>(f, v, 0.001);
  else if (f == "read-timeout") l.read_timeout_s = ParseNumber<int>(f, v, 1);
  else if (f == "write-timeout") l.write_timeout_s = ParseNumber<int>(f, v, 1);
  else if (f == "keep-alive-timeout") l.keep_alive_timeout_s = ParseNumber<int>(f, v, 1);
  else if (f == "keep-alive-max") l.keep_alive_max = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "inline-robot-cache") l.inline_robot_cache = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "result-cache") l.result_cache = ParseNumber<std::size_t>(f, v, 1);
  else if (f == "result-ttl") l.result_ttl_s = ParseNumber<std::int64_t>(f, v, 0);
  else if (f == "max-result-bytes") l.max_result_bytes = ParseNumber<std::uint64_t>(f, v, 0);
  else throw std::invalid_argument("unknown option --" + f);
}

}  // namespace chaindyn::api
