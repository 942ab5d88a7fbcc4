// chaindyn/api/http/metrics.hpp — Prometheus counters and histograms, lock-free on the hot path.
//
//   chaindyn_http_requests_total{route, method, status}
//   chaindyn_http_request_duration_seconds{route} (histogram)
//   chaindyn_simulations_total, chaindyn_simulation_steps_total, chaindyn_frames_rendered_total,
//   chaindyn_batch_states_total, chaindyn_robots_uploaded_total
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace chaindyn::api {

class Metrics {
 public:
  // route_labels[i] = "METHOD path" of route i; one extra slot for unmatched requests.
  explicit Metrics(std::vector<std::string> route_labels);

  void Observe(int route, int status, double seconds);
  std::string Text() const;  // Prometheus text exposition format 0.0.4

  std::atomic<std::uint64_t> simulations{0}, simulation_steps{0}, frames_rendered{0}, batch_states{0},
      robots_uploaded{0}, renders{0};

  static constexpr std::array<double, 14> kBuckets = {0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01,
                                                      0.025,  0.05,    0.1,    0.25,  0.5,   1,     5};

 private:
  struct PerRoute {
    std::array<std::atomic<std::uint64_t>, 600> by_status{};
    std::array<std::atomic<std::uint64_t>, kBuckets.size() + 1> buckets{};
    std::atomic<std::uint64_t> count{0};
    std::atomic<std::uint64_t> sum_ns{0};
  };
  std::vector<std::string> labels_;
  std::vector<PerRoute> routes_;
};

}  // namespace chaindyn::api
