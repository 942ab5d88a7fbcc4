// chaindyn/core/torque_source.hpp — the open-loop joint torques a simulation applies
// (core/simulate.hpp's TorqueFunction): a constant, or a time table. The closed-loop source, a
// controller tracking a reference, is SimulateControl (core/control.hpp).
//
//   ConstantTorque(tau_c):  tau(t) = tau_c
//   TableTorque(table):     tau(t) = piecewise-linear interpolation of the rows (t_j, tau_j):
//                             t <= t_0:             tau_0
//                             t_j <= t < t_{j+1}:   (1 - a) tau_j + a tau_{j+1},  a = (t - t_j) / (t_{j+1} - t_j)
//                             t >= t_last:          tau_last
//                           (held constant outside the table; a one-row table is a constant).
// Units: t (s), tau (N m | N), one entry per joint (n).
#pragma once

#include <vector>

#include "core/simulate.hpp"

namespace chaindyn {

class TorqueTable {
 public:
  // times: m >= 1 strictly increasing finite times (s); tau: m x n finite torques, row j at
  // times[j]. Throws InvalidArgument naming "t" (empty, not finite or not increasing, with the
  // index) or "tau" (rows != m or not finite).
  TorqueTable(std::vector<double> times, MatrixXd tau);

  int dof() const { return static_cast<int>(tau_.cols()); }
  const std::vector<double>& times() const { return t_; }
  const MatrixXd& torques() const { return tau_; }
  // tau(t) as above into out (resized to n if needed: size it once to avoid allocating).
  void Evaluate(double t, VectorXd& out) const;

 private:
  std::vector<double> t_;
  MatrixXd tau_;
};

// tau(t) = tau_c (n x 1, finite: InvalidArgument("constant") otherwise).
TorqueFunction ConstantTorque(VecIn tau_c);
// tau(t) from the table (copied into the function).
TorqueFunction TableTorque(TorqueTable table);

}  // namespace chaindyn
