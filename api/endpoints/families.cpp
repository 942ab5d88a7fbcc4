// chaindyn/api/endpoints/families.cpp — the families in the order GET / and /openapi.json
// list them, and the route table joined from them.
#include "api/endpoints/families.hpp"

namespace chaindyn::api {

const std::vector<EndpointFamily>& Families() {
  static const std::vector<EndpointFamily> families = {endpoints::kMeta, endpoints::kRobots, endpoints::kDynamics,
                                                       endpoints::kTrajectory, endpoints::kSimulations, endpoints::kRender};
  return families;
}

const std::vector<Route>& Routes() {
  static const std::vector<Route> routes = [] {
    std::vector<Route> all;
    for (const EndpointFamily& f : Families())
      for (const Route& r : f.routes()) all.push_back(r);
    return all;
  }();
  return routes;
}

}  // namespace chaindyn::api
