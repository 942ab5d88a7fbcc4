// chaindyn/core/types.hpp — fixed-size Eigen types shared by every algorithm.
//
// Twists and wrenches are in the book's order, angular part first:
//   V = (omega, v) in R^6,  F = (m, f) in R^6.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <stdexcept>
#include <string>

namespace chaindyn {

using Vector3d = Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix3d = Eigen::Matrix3d;
using Matrix4d = Eigen::Matrix4d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using VectorXd = Eigen::VectorXd;
using MatrixXd = Eigen::MatrixXd;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// Read-only views of caller vectors/matrices: accept VectorXd, segments and maps without copies.
using VecIn = const Eigen::Ref<const VectorXd>&;
using MatIn = const Eigen::Ref<const MatrixXd>&;

// Thrown at public entry points when an argument has the wrong size or a non-finite value.
// `argument()` names the offending argument (e.g. "q", "f_tip") so callers can map it to an
// error that points at the field.
class InvalidArgument : public std::invalid_argument {
 public:
  InvalidArgument(std::string argument, const std::string& what)
      : std::invalid_argument(what), argument_(std::move(argument)) {}
  const std::string& argument() const noexcept { return argument_; }

 private:
  std::string argument_;
};

// Thrown when the model itself cannot answer (e.g. a singular mass matrix).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace chaindyn
