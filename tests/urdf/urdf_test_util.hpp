// Helpers shared by the URDF tests.
#pragma once

#include <random>
#include <string>

#include "core/data.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/urdf/robot.hpp"

namespace chaindyn::test {

inline std::filesystem::path RobotsDir() { return CHAINDYN_ROBOTS_DIR; }

inline urdf::Robot LoadBundled(const std::string& name) {
  urdf::LoadOptions opt;
  opt.package_paths = {RobotsDir()};
  opt.require_meshes = true;
  return urdf::LoadUrdfFile(RobotsDir() / name / (name + ".urdf"), opt);
}

// M(q) column by column: M e_i = tau(q, 0, e_i) with g = 0, F_tip = 0 (book 8.4's method).
inline MatrixXd MassMatrixById(const Model& model, const VectorXd& q) {
  Data data(model);
  const int n = model.dof();
  MatrixXd M(n, n);
  const VectorXd zero = VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    VectorXd e = VectorXd::Zero(n);
    e[i] = 1;
    M.col(i) = InverseDynamics(model, data, q, zero, e, Loads::NoGravity());
  }
  return M;
}

inline VectorXd Tau(const Model& model, const VectorXd& q, const VectorXd& qd, const VectorXd& qdd, const Loads& loads) {
  Data data(model);
  return InverseDynamics(model, data, q, qd, qdd, loads);
}

// A random state inside the joint limits (finite ranges), +-2 elsewhere.
inline VectorXd RandomQ(const Model& model, std::mt19937& rng) {
  VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const auto& L = model.joints[i].limits;
    const double lo = std::isfinite(L.lower) ? L.lower : -2.0, hi = std::isfinite(L.upper) ? L.upper : 2.0;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

inline double RelErr(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

}  // namespace chaindyn::test
