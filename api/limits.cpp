// chaindyn/api/limits.cpp — the settings table: one row per flag, from which the flag parser,
// the environment variables, `--help` and `--help-markdown` (the README's table) are derived.
// The defaults are the member initializers of Limits and Options (limits.hpp), printed from
// there; a row names its member and its lower bound.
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
std::string Text(T v) {
  if constexpr (std::is_floating_point_v<T>) return Num(v);
  else return std::to_string(v);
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

// The member a row sets: in Limits (a request limit) or in Options (the server).
template <auto Member>
auto& Field(Options& o) {
  if constexpr (requires { o.limits.*Member; }) return o.limits.*Member;
  else return o.*Member;
}
template <auto Member>
const auto& Field(const Options& o) {
  if constexpr (requires { o.limits.*Member; }) return o.limits.*Member;
  else return o.*Member;
}

// A number >= Lo / Den; `zero` describes the value 0 when 0 means "the default of the layer
// below". The bound is an integer ratio because clang 14 (the fuzz build) takes no floating-point
// template arguments.
template <auto Member, auto Lo, int Den = 1>
Setting NumberRow(const char* flag, const char* value_name, const char* help, const char* zero = nullptr) {
  Setting s{flag, value_name, help};
  s.unset = zero;
  s.show = [](const Options& o) { return Text(Field<Member>(o)); };
  s.set = [](Options& o, const std::string& f, const std::string& v) {
    auto& field = Field<Member>(o);
    using T = std::remove_reference_t<decltype(field)>;
    if constexpr (Den == 1) field = ParseNumber<T>(f, v, Lo);
    else field = ParseNumber<T>(f, v, static_cast<T>(Lo) / Den);
  };
  return s;
}

// A NumberRow that is also at most Hi: a bound of the layer below (e.g. the renderer's largest
// picture), which the setting may lower but not raise.
template <auto Member, auto Lo, auto Hi>
Setting NumberRowAtMost(const char* flag, const char* value_name, const char* help) {
  Setting s = NumberRow<Member, Lo>(flag, value_name, help);
  s.set = [](Options& o, const std::string& f, const std::string& v) {
    auto& field = Field<Member>(o);
    using T = std::remove_reference_t<decltype(field)>;
    const T x = ParseNumber<T>(f, v, Lo);
    if (x > Hi) throw std::invalid_argument("--" + f + ": must be <= " + Text(Hi));
    field = x;
  };
  return s;
}

// --render-processes: unset (-1) means one per available core (server/main.cpp) if the executable is found.
Setting RenderProcessesRow() {
  Setting s = NumberRow<&Options::render_processes, 0>(
      "render-processes", "N",
      "child processes (chaindyn-renderer) that draw the pictures, one picture each at a time; 0 = draw in the "
      "server's own process, whose pictures llvmpipe rasterizes one at a time (one rasterizer per process)");
  s.show = [](const Options& o) { return o.render_processes < 0 ? std::string() : Text(o.render_processes); };
  s.unset = "one per available core (affinity, cgroup CPU quota) if chaindyn-renderer is beside the server, else 0";
  return s;
}

// A string (or path) member; `unset` describes the empty value.
template <auto Member>
Setting TextRow(const char* flag, const char* value_name, const char* help, const char* unset) {
  Setting s{flag, value_name, help};
  s.unset = unset;
  s.show = [](const Options& o) {
    const auto& v = Field<Member>(o);
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::filesystem::path>) return v.string();
    else return std::string(v);
  };
  s.set = [](Options& o, const std::string&, const std::string& v) { Field<Member>(o) = v; };
  return s;
}

// --help prints "(set)" for a secret, never its value.
Setting Secret(Setting s) {
  s.secret = true;
  return s;
}

// The server's own settings (address, folders, threads, logging, authentication).
std::vector<Setting> ServerRows() {
  using O = Options;
  return {
      TextRow<&O::host>("host", "ADDR", "address to listen on (0.0.0.0 in a container)", ""),
      NumberRow<&O::port, 0>("port", "PORT", "TCP port (0: any free port)"),
      TextRow<&O::robots_dir>("robots", "DIR",
                              "folder of robots and their packages: every <dir>/*.urdf, <dir>/*/*.urdf and "
                              "<dir>/*/urdf/*.urdf is a robot named by the file's stem; package:// URIs resolve to "
                              "the packages under <dir> (by package.xml name or folder name) and --package-path; "
                              "meshes are converted at start-up, as for an upload (docs/urdf.md)",
                              "robots/ next to the binary's source tree"),
      Setting{"package-path", "DIRS", "extra roots for package:// mesh URIs, ':'-separated", "(none)",
              [](const Options& o) {
                std::string pp;
                for (const auto& p : o.package_paths) pp += (pp.empty() ? "" : ":") + p.string();
                return pp;
              },
              [](Options& o, const std::string&, const std::string& v) {
                for (std::size_t start = 0; start <= v.size();) {
                  const std::size_t end = v.find(':', start);
                  const std::string part = v.substr(start, end == std::string::npos ? std::string::npos : end - start);
                  if (!part.empty()) o.package_paths.emplace_back(part);
                  if (end == std::string::npos) break;
                  start = end + 1;
                }
              }},
      TextRow<&O::data_dir>("data", "DIR", "uploaded robots and simulation results (shared by replicas)",
                            "(none: results in memory)"),
      NumberRow<&O::threads, 1>(
          "threads", "N", "worker threads: requests served at once (idle and slow-sending connections hold none)"),
      NumberRow<&O::shutdown_grace_s, 0>(
          "shutdown-grace", "SECONDS", "on SIGTERM, requests in flight get this long to finish, then the server exits"),
      NumberRow<&O::renderers, 1>(
          "renderers", "N",
          "OpenGL (OSMesa) contexts shared by all requests that draw in the server's process (--render-processes 0); "
          "more than the cores only costs memory (~14 MB each)",
          "2 x hardware threads"),
      NumberRow<&O::render_threads, 0>(
          "render-threads", "N",
          "threads llvmpipe rasterizes one picture with; 1 = the drawing thread alone, the cheapest per picture "
          "when requests already fill the cores; more cuts one picture's latency on an idle many-core machine",
          "LP_NUM_THREADS from the environment if set, else 1"),
      RenderProcessesRow(),
      TextRow<&O::access_log>("access-log", "FILE", "one line per request: '-' = stderr, 'off', or a file", ""),
      Secret(TextRow<&O::api_key>(
          "api-key", "KEY",
          "require 'Authorization: Bearer KEY' or 'X-API-Key: KEY' on every route but /healthz (401 otherwise)",
          "(none: no authentication)")),
      TextRow<&O::api_keys_file>(
          "api-keys", "FILE",
          "accept the keys of FILE as --api-key does: one key per line, optionally a name after it (results and "
          "uploads are attributed to the name); '#' comments; a bad line refuses start-up",
          "(none)"),
      TextRow<&O::admin_key_name>(
          "admin-key-name", "NAME",
          "with API keys, results, jobs and uploaded robots (for DELETE) belong to their key's name and other keys "
          "get 404; the key of this name sees and deletes all",
          "(none)"),
      TextRow<&O::cors_origin>("cors-origin", "ORIGIN",
                               "answer CORS requests from this origin ('*' for any); CORS is off when empty", "(off)"),
      TextRow<&O::trusted_proxies>(
          "trusted-proxies", "ADDRS",
          "comma-separated addresses or CIDR blocks of reverse proxies (e.g. 127.0.0.1,10.0.0.0/8): a request from "
          "one is counted for the per-client shares as the rightmost X-Forwarded-For address that is not a proxy",
          "(none)"),
  };
}

// The bounds on requests, answers, connections and stored results (Limits).
std::vector<Setting> LimitRows() {
  using L = Limits;
  return {
      NumberRow<&L::max_body_bytes, std::size_t{1}>("max-body-bytes", "BYTES", "largest request body (413 above)"),
      NumberRow<&L::max_batch, std::size_t{1}>("max-batch", "N", "largest \"states\" batch"),
      NumberRow<&L::max_steps_dof, std::size_t{1}>("max-steps-dof", "N", "largest simulation: steps * dof"),
      NumberRow<&L::max_response_bytes, std::uint64_t{1}>(
          "max-response-bytes", "BYTES",
          "largest answer, estimated before computing it (batch states x result, records x dof; 413 above)"),
      NumberRow<&L::max_frames, std::size_t{1}>("max-frames", "N", "most frames of one simulation (duration * fps)"),
      NumberRow<&L::frame_readahead, 0>(
          "frame-readahead", "N",
          "after drawing a simulation's frame k for a request, draw frames k+1..k+N in the background while fewer "
          "pictures than cores are being drawn, so a viewer's next requests find them drawn (0 = off)"),
      NumberRow<&L::max_pixels, std::size_t{1}>("max-pixels", "N", "largest image: width * height"),
      NumberRowAtMost<&L::max_image_side, 1, render::kMaxImageSide>(
          "max-image-side", "PX", "largest image width or height (at most the default: the renderer's largest)"),
      NumberRow<&L::max_visuals, std::size_t{1}>(
          "max-visuals", "N", "most <visual> elements of a robot that is drawn (one draw call each)"),
      NumberRow<&L::max_triangles, std::size_t{1}>(
          "max-triangles", "N",
          "most triangles of one picture (its meshes and shapes, counted before drawing; 422 above)"),
      NumberRow<&L::max_urdf_bytes, std::size_t{1}>("max-urdf-bytes", "BYTES", "largest URDF text"),
      NumberRow<&L::max_upload_files, std::size_t{1}>("max-upload-files", "N", "most mesh files in one robot upload"),
      NumberRow<&L::max_archive_bytes, std::uint64_t{1}>("max-archive-bytes", "BYTES",
                                                         "largest unpacked size of an uploaded package archive"),
      NumberRow<&L::max_archive_entry_bytes, std::uint64_t{1}>("max-archive-entry-bytes", "BYTES",
                                                               "largest unpacked file of an uploaded package archive"),
      NumberRow<&L::max_archive_files, std::size_t{1}>("max-archive-files", "N",
                                                       "most files in an uploaded package archive"),
      NumberRow<&L::max_archive_ratio, 1>("max-archive-ratio", "X",
                                          "largest unpacked size of an archive over its own size (compression bombs)"),
      NumberRow<&L::max_converters, 0>(
          "max-converters", "N",
          "mesh converter processes running at once in this server (uploads, start-up); more wait their turn",
          "the hardware threads"),
      NumberRow<&L::max_converter_memory, std::uint64_t{1}>(
          "max-converter-memory", "BYTES",
          "address space the running mesh converters may hold together, each counted at its own limit (1 GiB); one "
          "always runs"),
      NumberRow<&L::max_json_depth, 2>("max-json-depth", "N", "deepest nesting of a request document"),
      NumberRow<&L::max_decoded_bytes, std::size_t{1}>(
          "max-decoded-bytes", "BYTES",
          "memory one request document (JSON, CBOR, MessagePack) may take once decoded, counted as its values are "
          "built (413 above)"),
      NumberRow<&L::max_ik_iterations, 1>("max-ik-iterations", "N", "most inverse-kinematics iterations"),
      NumberRow<&L::compute_timeout_s, 1, 1000>(
          "compute-timeout", "SECONDS",
          "longest work of one request: a simulation, a batch, IK, a picture, the "
          "mesh conversions of an upload (503 above)"),
      NumberRow<&L::read_timeout_s, 1>("read-timeout", "SECONDS", "a client sending slower than this is cut off"),
      NumberRow<&L::write_timeout_s, 1>("write-timeout", "SECONDS", "a client reading slower than this is cut off"),
      NumberRow<&L::keep_alive_timeout_s, 1>("keep-alive-timeout", "SECONDS",
                                             "idle keep-alive connections close after this"),
      NumberRow<&L::header_timeout_s, 1>("header-timeout", "SECONDS",
                                         "a request header must arrive whole within this (408 and close otherwise)"),
      NumberRow<&L::max_client_connections, std::size_t{1}>(
          "max-client-connections", "N", "connections of one client address waiting for their header (429 above)"),
      NumberRow<&L::max_client_workers, std::size_t{0}>(
          "max-client-workers", "N",
          "requests of one client address served at once; more wait unread (behind a proxy: set to --threads)",
          "--threads / 4 (at least 1)"),
      NumberRow<&L::front_max_dof, 0>(
          "front-max-dof", "N",
          "a small one-state query (dynamics, kinematics) on a robot of at most N joints is answered by the "
          "connection-polling thread itself, saving two thread switches; larger robots' go to a worker (a mass "
          "matrix grows with the square of the joints: 64 take ~0.7 ms, 500 ~40 ms)"),
      NumberRow<&L::body_timeout_s, 1>(
          "body-timeout", "SECONDS",
          "a request body must arrive within this plus its bytes / --min-body-rate (408 and close otherwise)"),
      NumberRow<&L::min_body_rate, std::size_t{1}>("min-body-rate", "BYTES",
                                                   "bytes per second a request body must keep up after --body-timeout"),
      NumberRow<&L::keep_alive_max, std::size_t{1}>("keep-alive-max", "N", "requests per keep-alive connection"),
      NumberRow<&L::inline_robot_cache, std::size_t{1}>("inline-robot-cache", "N", "inline URDFs kept parsed (LRU)"),
      NumberRow<&L::result_cache, std::size_t{1}>("result-cache", "N", "simulation results kept in memory (LRU)"),
      NumberRow<&L::result_ttl_s, std::int64_t{0}>("result-ttl", "SECONDS",
                                                   "a simulation result (trajectory, frames, plot) is kept this long "
                                                   "after it is made, then deleted (0 = forever)"),
      NumberRow<&L::max_result_bytes, std::uint64_t{0}>("max-result-bytes", "BYTES",
                                                        "bound of the result store; a simulation that would exceed it "
                                                        "gets 507, live results are never evicted (0 = none)"),
      NumberRow<&L::max_client_result_bytes, std::uint64_t{0}>(
          "max-client-result-bytes", "BYTES",
          "results one client (its API key's name, else its address) may hold in the store; beyond it 507 with its "
          "numbers, others unaffected (0 = none)"),
      NumberRow<&L::max_robots, std::size_t{0}>("max-robots", "N",
                                                "robots one client may have uploaded (429 beyond; 0 = none)"),
      NumberRow<&L::max_robot_store_bytes, std::uint64_t{0}>(
          "max-robot-store-bytes", "BYTES", "bytes of uploads one client may have stored (507 beyond; 0 = none)"),
      NumberRow<&L::max_jobs, 1>("max-jobs", "N",
                                 "simulation jobs (\"async\": true) run at once; more wait in a queue"),
      NumberRow<&L::max_queued_jobs, std::size_t{0}>("max-queued-jobs", "N",
                                                     "jobs waiting for a worker; a job past that gets 429"),
      NumberRow<&L::max_client_queued_jobs, std::size_t{0}>(
          "max-client-queued-jobs", "N",
          "jobs of one client (its API key's name, else its address) waiting for a worker; its job past that gets "
          "429 while others' still queue. A free worker takes the oldest job of the client with the fewest running",
          "--max-queued-jobs / 4 (at least 1)"),
      NumberRow<&L::job_lease_s, 1, 10>(
          "job-lease", "SECONDS",
          "a queued or running job whose record was not refreshed this long (its server died) reads failed"),
  };
}

std::vector<Setting> Table() {
  std::vector<Setting> t = ServerRows();
  const std::vector<Setting> limits = LimitRows();
  t.insert(t.end(), limits.begin(), limits.end());
  return t;
}

}  // namespace

const std::vector<Setting>& SettingsTable() {
  static const std::vector<Setting> table = Table();
  return table;
}

std::string Setting::DefaultText(const Options& d) const {
  const std::string v = show(d);
  if (secret && !v.empty()) return "(set)";
  const bool described = unset && *unset;
  if (described && (v.empty() || v == "0")) return unset;
  return v;
}

Options ServerDefaults() {
  Options o;
  o.data_dir = "data";
  return o;
}

std::string EnvName(const std::string& flag) {
  std::string e = "CHAINDYN_";
  for (char c : flag) e += c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return e;
}

void SetOption(Options& o, const std::string& flag, const std::string& value) {
  for (const Setting& s : SettingsTable())
    if (flag == s.flag) return s.set(o, flag, value);
  throw std::invalid_argument("unknown option --" + flag);
}

std::string HelpText(const Options& d) {
  std::string out = "usage: chaindyn-server [--flag VALUE]...\n\n";
  char line[1024];
  for (const Setting& s : SettingsTable()) {
    std::snprintf(line, sizeof line, "  --%-20s %-8s %s\n  %-31s env %s, default %s\n", s.flag, s.value_name, s.help, "",
                  EnvName(s.flag).c_str(), s.DefaultText(d).c_str());
    out += line;
  }
  return out;
}

std::string SettingsMarkdown(const Options& d) {
  std::string out = "| flag | env | default | meaning |\n|---|---|---|---|\n";
  for (const Setting& s : SettingsTable()) {
    std::string help = s.help;
    for (std::size_t at = 0; (at = help.find('|', at)) != std::string::npos; at += 2) help.replace(at, 1, "\\|");
    out += "| `--" + std::string(s.flag) + " " + s.value_name + "` | `" + EnvName(s.flag) + "` | " + s.DefaultText(d) +
           " | " + help + " |\n";
  }
  return out;
}

}  // namespace chaindyn::api
