// chaindyn/api/http/metrics.cpp
#include "api/http/metrics.hpp"

#include <charconv>

namespace chaindyn::api {

Metrics::Metrics(std::vector<std::string> route_labels) : labels_(std::move(route_labels)), routes_(labels_.size() + 1) {
  labels_.push_back("UNMATCHED");
}

void Metrics::Observe(int route, int status, double seconds) {
  if (route < 0 || route >= static_cast<int>(routes_.size())) route = static_cast<int>(routes_.size()) - 1;
  PerRoute& r = routes_[static_cast<std::size_t>(route)];
  if (status < 0 || status >= 600) status = 0;
  r.by_status[static_cast<std::size_t>(status)].fetch_add(1, std::memory_order_relaxed);
  std::size_t b = 0;
  while (b < kBuckets.size() && seconds > kBuckets[b]) ++b;
  r.buckets[b].fetch_add(1, std::memory_order_relaxed);
  r.count.fetch_add(1, std::memory_order_relaxed);
  r.sum_ns.fetch_add(static_cast<std::uint64_t>(seconds * 1e9), std::memory_order_relaxed);
}

namespace {
std::string Num(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
}  // namespace

std::string Metrics::Text() const {
  std::string out;
  out += "# HELP chaindyn_http_requests_total HTTP requests by route and status.\n";
  out += "# TYPE chaindyn_http_requests_total counter\n";
  for (std::size_t i = 0; i < routes_.size(); ++i) {
    const std::string& l = labels_[i];
    const auto sp = l.find(' ');
    const std::string method = sp == std::string::npos ? "" : l.substr(0, sp);
    const std::string path = sp == std::string::npos ? l : l.substr(sp + 1);
    for (std::size_t s = 0; s < 600; ++s) {
      const auto n = routes_[i].by_status[s].load(std::memory_order_relaxed);
      if (!n) continue;
      out += "chaindyn_http_requests_total{route=\"" + path + "\",method=\"" + method + "\",status=\"" +
             std::to_string(s) + "\"} " + std::to_string(n) + "\n";
    }
  }
  out += "# HELP chaindyn_http_request_duration_seconds Time from the request's headers to its response.\n";
  out += "# TYPE chaindyn_http_request_duration_seconds histogram\n";
  for (std::size_t i = 0; i < routes_.size(); ++i) {
    const PerRoute& r = routes_[i];
    const auto count = r.count.load(std::memory_order_relaxed);
    if (!count) continue;
    const std::string& l = labels_[i];
    const auto sp = l.find(' ');
    const std::string label = "route=\"" + (sp == std::string::npos ? l : l.substr(sp + 1)) + "\",method=\"" +
                              (sp == std::string::npos ? "" : l.substr(0, sp)) + "\"";
    std::uint64_t cum = 0;
    for (std::size_t b = 0; b < kBuckets.size(); ++b) {
      cum += r.buckets[b].load(std::memory_order_relaxed);
      out += "chaindyn_http_request_duration_seconds_bucket{" + label + ",le=\"" + Num(kBuckets[b]) + "\"} " +
             std::to_string(cum) + "\n";
    }
    cum += r.buckets[kBuckets.size()].load(std::memory_order_relaxed);
    out += "chaindyn_http_request_duration_seconds_bucket{" + label + ",le=\"+Inf\"} " + std::to_string(cum) + "\n";
    out += "chaindyn_http_request_duration_seconds_sum{" + label + "} " +
           Num(static_cast<double>(r.sum_ns.load(std::memory_order_relaxed)) * 1e-9) + "\n";
    out += "chaindyn_http_request_duration_seconds_count{" + label + "} " + std::to_string(count) + "\n";
  }
  auto counter = [&](const char* name, const char* help, std::uint64_t v) {
    out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " counter\n" + name + " " +
           std::to_string(v) + "\n";
  };
  counter("chaindyn_simulations_total", "Simulations run.", simulations.load());
  counter("chaindyn_simulation_steps_total", "Integrator steps taken by simulations.", simulation_steps.load());
  counter("chaindyn_frames_rendered_total", "Simulation frames rendered (cache misses).", frames_rendered.load());
  counter("chaindyn_renders_total", "Images rendered by POST /render.", renders.load());
  counter("chaindyn_batch_states_total", "States answered in batch queries.", batch_states.load());
  counter("chaindyn_robots_uploaded_total", "Robots uploaded.", robots_uploaded.load());
  return out;
}

}  // namespace chaindyn::api
