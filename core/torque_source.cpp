#include "core/torque_source.hpp"

#include <algorithm>
#include <cmath>

namespace chaindyn {

TorqueTable::TorqueTable(std::vector<double> times, MatrixXd tau) : t_(std::move(times)), tau_(std::move(tau)) {
  if (t_.empty()) throw InvalidArgument("t", "t must be a non-empty array of times (s)");
  for (std::size_t i = 0; i < t_.size(); ++i) {
    if (!std::isfinite(t_[i])) throw InvalidArgument("t", "t[" + std::to_string(i) + "] is not finite");
    if (i > 0 && !(t_[i] > t_[i - 1]))
      throw InvalidArgument("t", "t[" + std::to_string(i) + "]: times must be strictly increasing");
  }
  if (tau_.rows() != static_cast<Eigen::Index>(t_.size()))
    throw InvalidArgument("tau", "tau has " + std::to_string(tau_.rows()) + " rows, t has " +
                                     std::to_string(t_.size()) + " times");
  if (!tau_.allFinite()) throw InvalidArgument("tau", "tau is not finite");
}

void TorqueTable::Evaluate(double time, VectorXd& out) const {
  const auto rows = static_cast<Eigen::Index>(t_.size());
  // held before the first and after the last row
  if (time <= t_.front()) {
    out = tau_.row(0).transpose();
    return;
  }
  if (time >= t_.back()) {
    out = tau_.row(rows - 1).transpose();
    return;
  }
  // t_j <= t < t_{j+1}:  tau = (1 - a) tau_j + a tau_{j+1},  a = (t - t_j) / (t_{j+1} - t_j)
  const auto it = std::upper_bound(t_.begin(), t_.end(), time);
  const auto j = static_cast<std::size_t>(it - t_.begin()) - 1;
  const double a = (time - t_[j]) / (t_[j + 1] - t_[j]);
  const auto r = static_cast<Eigen::Index>(j);
  out = ((1 - a) * tau_.row(r) + a * tau_.row(r + 1)).transpose();
}

TorqueFunction ConstantTorque(VecIn tau_c) {
  if (!tau_c.allFinite()) throw InvalidArgument("constant", "the constant torque is not finite");
  return [c = VectorXd(tau_c)](double, const VectorXd&, const VectorXd&, VectorXd& tau) { tau = c; };
}

TorqueFunction TableTorque(TorqueTable table) {
  return [table = std::move(table)](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
    table.Evaluate(t, tau);
  };
}

}  // namespace chaindyn
