#include "core/torque_source.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_robots.hpp"

namespace chaindyn {
namespace {

// Held before the first and after the last row, linear in between, exact at the rows.
TEST(TorqueTable, PiecewiseLinearAndHeld) {
  MatrixXd tau(3, 2);
  tau << 1, -2, 3, 0, -1, 4;
  const TorqueTable table({0.5, 1.0, 2.0}, tau);
  VectorXd out(2);
  auto at = [&](double t) {
    table.Evaluate(t, out);
    return out;
  };
  EXPECT_EQ(at(-3.0), tau.row(0).transpose());
  EXPECT_EQ(at(0.5), tau.row(0).transpose());
  EXPECT_EQ(at(1.0), tau.row(1).transpose());
  EXPECT_EQ(at(2.0), tau.row(2).transpose());
  EXPECT_EQ(at(9.0), tau.row(2).transpose());
  // a = (0.75 - 0.5) / 0.5 = 1/2;  a = (1.25 - 1) / 1 = 1/4
  EXPECT_NEAR(at(0.75)[0], 2.0, 1e-15);
  EXPECT_NEAR(at(0.75)[1], -1.0, 1e-15);
  EXPECT_NEAR(at(1.25)[0], 0.75 * 3 + 0.25 * -1, 1e-15);
  EXPECT_NEAR(at(1.25)[1], 0.25 * 4, 1e-15);
  // one row: a constant
  const TorqueTable one({0.0}, tau.topRows(1));
  one.Evaluate(5.0, out);
  EXPECT_EQ(out, tau.row(0).transpose());
}

TEST(TorqueTable, RejectsBadTables) {
  auto arg = [](std::vector<double> t, const MatrixXd& tau) -> std::string {
    try {
      TorqueTable table(std::move(t), tau);
    } catch (const InvalidArgument& e) {
      return e.argument();
    }
    return "";
  };
  EXPECT_EQ(arg({}, MatrixXd::Zero(0, 2)), "t");
  EXPECT_EQ(arg({0.0, 0.0}, MatrixXd::Zero(2, 2)), "t");
  EXPECT_EQ(arg({0.0, NAN}, MatrixXd::Zero(2, 2)), "t");
  EXPECT_EQ(arg({0.0, 1.0}, MatrixXd::Zero(3, 2)), "tau");
  EXPECT_EQ(arg({0.0}, MatrixXd::Constant(1, 2, INFINITY)), "tau");
  EXPECT_EQ(arg({0.0, 1.0}, MatrixXd::Zero(2, 2)), "");
  EXPECT_THROW(ConstantTorque(Eigen::Vector2d(1, NAN)), InvalidArgument);
}

// The sources as Simulate sees them: a table run is the run of its hand-interpolated torque.
TEST(TorqueSources, DriveASimulation) {
  const Model model = test::BookChain();
  Data data(model);
  MatrixXd tau(2, 3);
  tau << 1, 2, 3, -3, 0, 1;
  SimulationOptions opt;
  opt.dt = 0.01;
  opt.steps = 30;
  opt.loads = Loads::Of(model);
  const SimulationResult a = Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt,
                                      TableTorque(TorqueTable({0.0, 0.2}, tau)));
  const SimulationResult b = Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt,
                                      [&](double t, const VectorXd&, const VectorXd&, VectorXd& out) {
                                        const double s = std::clamp(t / 0.2, 0.0, 1.0);
                                        out = ((1 - s) * tau.row(0) + s * tau.row(1)).transpose();
                                      });
  EXPECT_LT((a.q - b.q).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a.tau - b.tau).cwiseAbs().maxCoeff(), 1e-12);
  const SimulationResult c =
      Simulate(model, data, VectorXd::Zero(3), VectorXd::Zero(3), opt, ConstantTorque(Eigen::Vector3d(1, 2, 3)));
  for (int k = 0; k < c.tau.rows(); ++k) EXPECT_EQ(c.tau.row(k), Eigen::RowVector3d(1, 2, 3));
}

}  // namespace
}  // namespace chaindyn
