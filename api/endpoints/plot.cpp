// chaindyn/api/endpoints/plot.cpp — GET /simulations/{id}/plot.svg: a stored result's joint
// positions, tracking error, torques and energy against time, drawn by PlotSvg
// (api/endpoints/plot_svg.hpp).
#include <cstdint>
#include <string>
#include <vector>

#include "api/endpoints/plot_svg.hpp"
#include "api/endpoints/simulations.hpp"
#include "api/http/http.hpp"
#include "api/http/service.hpp"
#include "api/wire/problem.hpp"

namespace chaindyn::api::endpoints::simulation {

namespace {

// Which joints are prismatic (their q in m, tau in N), from the robot the result ran on; all
// revolute if it cannot be loaded any more.
std::vector<bool> PrismaticJoints(Call& call, const StoredSimulation& s) {
  std::vector<bool> prismatic(static_cast<std::size_t>(s.q.cols()), false);
  try {
    const urdf::Robot& r = *SimulationRobot(call.service, s)->robot;
    // the columns are the coordinates: the independent joints (all joints of a result stored
    // with the full tree's columns)
    const bool full = prismatic.size() == r.model.joints.size();
    const std::vector<int>& independent = r.coupling.independent_joints();
    for (std::size_t j = 0; j < prismatic.size(); ++j) {
      const std::size_t k = full ? j : j < independent.size() ? static_cast<std::size_t>(independent[j]) : SIZE_MAX;
      if (k < r.model.joints.size()) prismatic[j] = r.model.joints[k].type == JointType::kPrismatic;
    }
  } catch (const std::exception&) {
  }
  return prismatic;
}

// Column j of a records x n matrix as a series in joint j's colour.
PlotSeries Column(const MatrixXd& m, Eigen::Index j, const std::string& label, bool dashed = false) {
  PlotSeries ser{label, std::vector<double>(static_cast<std::size_t>(m.rows())), static_cast<int>(j), dashed};
  for (Eigen::Index r = 0; r < m.rows(); ++r) ser.y[static_cast<std::size_t>(r)] = m(r, j);
  return ser;
}

// The panels of plot.svg: for revolute and prismatic joints apart (rad | m, N m | N) the
// positions (with the reference dashed), the tracking error and the torques; then the energy.
std::vector<PlotPanel> PlotPanels(const StoredSimulation& s, const std::vector<bool>& prismatic) {
  std::vector<PlotPanel> q_panels, e_panels, tau_panels;
  for (bool lin : {false, true}) {
    PlotPanel pq{lin ? "joint positions q (m)" : "joint angles q (rad)", {}, {}};
    PlotPanel pe{lin ? "tracking error q_ref - q (m)" : "tracking error q_ref - q (rad)", {}, {}};
    PlotPanel pt{lin ? "joint forces tau (N)" : "joint torques tau (N m)", {}, {}};
    for (Eigen::Index j = 0; j < s.q.cols(); ++j) {
      if (prismatic[static_cast<std::size_t>(j)] != lin) continue;
      const std::string label = static_cast<std::size_t>(j) < s.joints.size() ? s.joints[static_cast<std::size_t>(j)]
                                                                               : "joint " + std::to_string(j);
      pq.series.push_back(Column(s.q, j, label));
      if (s.controlled) {
        pq.series.push_back(Column(s.q_ref, j, "reference q_ref", true));
        pe.series.push_back(Column(s.error, j, label));
      }
      pt.series.push_back(Column(s.tau, j, label));
      for (const auto& ev : s.events)
        if (ev.joint == j && ev.kind != "velocity_limit")
          (ev.kind == "position_limit" ? pq : pt).markers.push_back({ev.t, ev.kind + ": " + label});
    }
    if (pq.series.empty()) continue;
    q_panels.push_back(std::move(pq));
    if (s.controlled) e_panels.push_back(std::move(pe));
    tau_panels.push_back(std::move(pt));
  }
  std::vector<PlotPanel> panels = std::move(q_panels);
  for (auto* group : {&e_panels, &tau_panels})
    for (auto& p : *group) panels.push_back(std::move(p));
  panels.push_back({"total energy (J)", {{"kinetic + potential", s.energy}}, {}});
  return panels;
}

}  // namespace

void GetPlot(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  std::string title = "simulation " + s->id.substr(0, 8) + " of " + s->robot + " (" + s->integrator + ", dt " +
                      std::to_string(s->dt) + " s, joint limits " + s->joint_limits + ")";
  if (!s->ok) title += ", stopped at step " + std::to_string(s->failed_step);
  // How the run ended and its warnings, in red under the title: a drifting or failed run does
  // not look like a fine one.
  std::vector<std::string> notes;
  if (!s->ok) notes.push_back("failed (" + s->status + ") at step " + std::to_string(s->failed_step) + ": " + s->message);
  for (const auto& w : s->warnings)
    if (s->ok || w.kind != s->status) notes.push_back("warning " + w.kind + ": " + w.detail);
  call.res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  call.ReplyText(PlotSvg(title, s->t, PlotPanels(*s, PrismaticJoints(call, *s)), 900, 220, notes), "image/svg+xml");
}

}  // namespace chaindyn::api::endpoints::simulation
