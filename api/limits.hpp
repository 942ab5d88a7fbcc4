// chaindyn/api/limits.hpp — every limit and setting of the service. Each member's initializer
// is its default, written only here; the settings table (limits.cpp) adds its flag, its
// environment variable, its help and its bounds, and from it come the flag parser, `--help`,
// `--help-markdown` (the README's table) and the limits quoted in /openapi.json.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "render/limits.hpp"

namespace chaindyn::api {

struct Limits {
  std::size_t max_body_bytes = 64u << 20;      // request body (413 above)
  std::size_t max_batch = 100000;              // entries of "states"
  std::size_t max_steps_dof = 4000000;         // simulation steps * dof
  std::uint64_t max_response_bytes = 256ull << 20;  // an answer whose size is known before computing it
  std::size_t max_frames = 2000;               // frames of one simulation (duration * fps)
  int frame_readahead = 4;                     // frames drawn ahead of a viewer on idle cores (0 = none)
  std::size_t max_pixels = 1920u * 1080u;      // width * height of one image
  int max_image_side = render::kMaxImageSide;  // width and height each (at most the renderer's largest)
  std::size_t max_visuals = 1024;              // <visual>s of a robot drawn in one picture (~1.4 ms each)
  std::size_t max_triangles = 4000000;         // triangles of one picture, summed before drawing
  std::size_t max_urdf_bytes = 8u << 20;       // one URDF text
  std::size_t max_upload_files = 256;          // mesh files of one upload (each written and fsynced)
  std::uint64_t max_archive_bytes = 256ull << 20;        // an uploaded package archive, unpacked
  std::uint64_t max_archive_entry_bytes = 128ull << 20;  // one file of it, unpacked
  std::size_t max_archive_files = 4096;                  // files of it
  double max_archive_ratio = 200;                        // unpacked size / archive size (bombs)
  int max_converters = 0;                                // mesh converter processes at once (0: hardware threads)
  std::uint64_t max_converter_memory = 2ull << 30;       // their address-space limits together
  int max_json_depth = 64;                     // nesting of a request document
  std::size_t max_decoded_bytes = 256u << 20;  // memory one request document may take decoded (413 above)
  int max_ik_iterations = 1000;                // inverse kinematics iterations
  double compute_timeout_s = 30;               // one request's work (simulate, batch, IK, pictures, upload conversion)
  int read_timeout_s = 10;                     // a client that sends too slowly is cut off
  int write_timeout_s = 10;                    // a client that reads too slowly is cut off
  int keep_alive_timeout_s = 5;                // idle keep-alive connection closed after this
  int header_timeout_s = 10;                   // a request header must be complete within this
  std::size_t max_client_connections = 128;    // connections of one address waiting for a header
  std::size_t max_client_workers = 0;          // requests of one address served at once (0: threads / 4)
  int front_max_dof = 64;                      // joints of a robot whose one-state queries the front answers
  int body_timeout_s = 10;                     // a request body gets this long before the rate floor applies
  std::size_t min_body_rate = 8192;            // bytes/s a body must keep up after body_timeout_s (408 below)
  std::size_t keep_alive_max = 100000;         // requests per keep-alive connection
  std::size_t inline_robot_cache = 32;         // parsed inline URDFs kept (LRU)
  std::size_t result_cache = 16;               // simulation results kept in memory (LRU)
  std::int64_t result_ttl_s = 86400;           // a result is kept this long (0 = forever)
  std::uint64_t max_result_bytes = 2ull << 30; // bound of the result store (0 = none)
  std::uint64_t max_client_result_bytes = 256ull << 20;  // results of one client (0 = none)
  std::size_t max_robots = 32;                 // uploaded robots of one client (0 = none)
  std::uint64_t max_robot_store_bytes = 512ull << 20;    // uploads of one client (0 = none)
  int max_jobs = 2;                            // simulation jobs ("async": true) run at once
  std::size_t max_queued_jobs = 64;            // jobs waiting beyond them (429 above)
  std::size_t max_client_queued_jobs = 0;      // jobs of one client waiting (0: max_queued_jobs / 4, at least 1)
  double job_lease_s = 10;                     // a job without heartbeat this long is failed
};

struct Options {
  std::string host = "127.0.0.1";
  int port = 8080;
  std::filesystem::path robots_dir;            // bundled robots (read-only)
  std::vector<std::filesystem::path> package_paths;  // extra package:// roots for meshes
  std::filesystem::path data_dir;              // uploads and simulation results (read-write)
  int threads = 64;                            // pool threads (requests computed at once)
  double shutdown_grace_s = 10;                // SIGTERM: requests in flight get this long
  int renderers = 0;                           // shared OSMesa renderers (0 = 2 x hardware threads)
  int render_threads = 0;                      // llvmpipe threads per picture (0 = LP_NUM_THREADS, else 1)
  int render_processes = -1;                   // chaindyn-renderer children (-1 = one per available core, 0 = none)
  std::string access_log = "-";                // "-" = stderr, "off", or a file path
  std::string api_key;                         // non-empty: every route but /healthz needs it
  std::filesystem::path api_keys_file;         // non-empty: keys (one a line, with a name) accepted too
  std::string admin_key_name;                  // with keys: the key name that sees every client's results and jobs
  std::string cors_origin;                     // non-empty: CORS for this origin; empty: CORS off
  std::string trusted_proxies;                 // addresses / CIDR blocks whose X-Forwarded-For is believed
  Limits limits;
};

// One row of the settings table per flag: --name VALUE, or the environment variable
// CHAINDYN_NAME (upper case, '-' -> '_'; flags win). The default is the member's initializer
// above (ServerDefaults() for the server), printed by show().
struct Setting {
  const char* flag;        // without the leading "--"
  const char* value_name;  // e.g. "N", "DIR", "BYTES"
  const char* help;
  const char* unset = nullptr;  // printed instead of an empty value (or of 0 for a number)
  std::string (*show)(const Options&) = nullptr;  // the member's value as text
  // Parses `value` into the member, within the row's bounds; throws std::invalid_argument.
  void (*set)(Options&, const std::string& flag, const std::string& value) = nullptr;
  bool secret = false;  // printed as "(set)"

  std::string DefaultText(const Options& defaults) const;
};
// Every setting, in the order --help lists them.
const std::vector<Setting>& SettingsTable();
// The defaults of chaindyn-server: Options{} with the data dir ./data (robots_dir is found from
// the binary's location by the server).
Options ServerDefaults();
// Sets the option named `flag` from its text; throws std::invalid_argument with a message.
void SetOption(Options& options, const std::string& flag, const std::string& value);
// The environment variable for a flag: "max-body-bytes" -> "CHAINDYN_MAX_BODY_BYTES".
std::string EnvName(const std::string& flag);
// `chaindyn-server --help`: every flag, its env variable and its default in `defaults`.
std::string HelpText(const Options& defaults);
// `chaindyn-server --help-markdown`: the same as a Markdown table (the README's settings).
std::string SettingsMarkdown(const Options& defaults);

}  // namespace chaindyn::api
