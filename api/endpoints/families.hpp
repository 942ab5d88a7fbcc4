// chaindyn/api/endpoints/families.hpp — the endpoint families, one file each in this folder.
#pragma once

#include "api/route.hpp"

namespace chaindyn::api::endpoints {

extern const EndpointFamily kMeta;         // meta.cpp: GET /, /healthz, /metrics, /openapi.json
extern const EndpointFamily kRobots;       // robots.cpp: /robots...
extern const EndpointFamily kDynamics;     // dynamics.cpp: the query endpoints
extern const EndpointFamily kTrajectory;   // trajectory.cpp: POST /trajectory, /time-optimal
extern const EndpointFamily kSimulations;  // simulations.cpp: POST /simulate, /simulations/...
extern const EndpointFamily kRender;       // render.cpp: POST /render

}  // namespace chaindyn::api::endpoints
