// chaindyn/api/endpoints/simulations.hpp — what the files of the simulations family share
// (POST /simulate and the stored results under /simulations): the handlers the route table in
// simulations.cpp names, and the pieces of a stored result more than one of them writes or reads.
//
//   simulate.cpp  POST /simulate: reading the body, running core's Simulate / SimulateControl,
//                 storing the result, jobs ("async": true)
//   results.cpp   GET /simulations, GET and DELETE /simulations/{id}: the answer written, or
//                 streamed as stored (answer.json.gz)
//   frames.cpp    GET /simulations/{id}/frames/{k}.png (the draw slots, read-ahead) and the
//                 viewer page GET /simulations/{id}/view
//   plot.cpp      GET /simulations/{id}/plot.svg
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>

#include "api/route.hpp"
#include "api/storage/robots.hpp"
#include "api/storage/store.hpp"

namespace chaindyn::api {
class Service;
}  // namespace chaindyn::api

namespace chaindyn::api::endpoints::simulation {

// The handlers of the family's routes.
void Simulate(Call& call);          // simulate.cpp
void ListSimulations(Call& call);   // results.cpp
void GetSimulation(Call& call);     // results.cpp
void DeleteSimulation(Call& call);  // results.cpp
void GetFrame(Call& call);          // frames.cpp
void GetView(Call& call);           // frames.cpp
void GetPlot(Call& call);           // plot.cpp

// The whole answer of a result (POST /simulate, GET /simulations/{id}).
void WriteSimulation(Writer& w, const StoredSimulation& s);
// The whole JSON answer of a result, as stored with it (answer.json.gz) and sent by POST /simulate.
std::string SimulationJson(const StoredSimulation& s);
// Room for the answer: the fixed part plus ~22 bytes per number of t and the four n-column tables.
std::size_t SimulationReserve(const StoredSimulation& s);
// The numbers of a simulation's answer: per record t, energy and q, qd, qdd, tau (and q_ref,
// qd_ref, error of a controller run), n each.
double SimulationNumbers(double records, Eigen::Index n, bool controlled);

// The stored simulation named by the path's first parameter: 410 once expired, 404 if unknown.
SimulationPtr LoadSimulation(Call& call);
// The robot a stored simulation ran on: the live one if its URDF is unchanged, else the
// stored URDF text (so frames can be drawn after the robot was deleted or replaced).
RobotPtr SimulationRobot(Service& service, const StoredSimulation& s);

}  // namespace chaindyn::api::endpoints::simulation
