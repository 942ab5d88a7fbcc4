#include "core/batch.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/forward_dynamics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "dyn_robots.hpp"  // includes test_robots.hpp

namespace chaindyn {
namespace {

std::vector<BatchIsa> SupportedIsas() {
  std::vector<BatchIsa> out;
  for (const BatchIsa isa : {BatchIsa::kBaseline, BatchIsa::kAvx2, BatchIsa::kAvx512})
    if (BatchIsaSupported(isa)) out.push_back(isa);
  return out;
}

MatrixXd RandomStates(int n, int count, std::mt19937& rng, double scale) {
  MatrixXd X(n, count);
  for (int s = 0; s < count; ++s) X.col(s) = test::RandomVector(n, rng, scale);
  return X;
}

// max_s ||tau_batch_s - tau_single_s||_inf / max(1, ||tau_single_s||_inf)
double MaxRelToSingle(const Model& model, const MatrixXd& Q, const MatrixXd& Qd, const MatrixXd& Qdd,
                      const Loads& loads, const MatrixXd& tau) {
  Data data(model);
  double err = 0;
  for (Eigen::Index s = 0; s < Q.cols(); ++s) {
    const VectorXd& t = InverseDynamics(model, data, Q.col(s), Qd.col(s), Qdd.col(s), loads);
    err = std::max(err, (tau.col(s) - t).cwiseAbs().maxCoeff() / std::max(1.0, t.cwiseAbs().maxCoeff()));
  }
  return err;
}

TEST(InverseDynamicsBatch, BaselineIsAlwaysSupportedAndBestIsSupported) {
  EXPECT_TRUE(BatchIsaSupported(BatchIsa::kBaseline));
  EXPECT_TRUE(BatchIsaSupported(BestBatchIsa()));
  EXPECT_EQ(BatchIsaLanes(BatchIsa::kAvx512), 8);
  EXPECT_EQ(BatchIsaLanes(BatchIsa::kAvx2), 4);
  EXPECT_EQ(BatchIsaLanes(BatchIsa::kBaseline), 2);
}

// Every ISA on this CPU equals the single-state recursion for odd counts (1, lanes - 1, lanes,
// lanes + 1, 37), on trees and chains with every joint kind, with gravity and a tip wrench.
TEST(InverseDynamicsBatch, EqualsSingleStateForEveryIsaAndCount) {
  std::mt19937 rng(5);
  const std::vector<Model> models = {test::PandaLike(), test::AxisTree(12, 3), test::AxisTree(7, 4, true),
                                     test::RandomTree(9, 8), test::BookChain()};
  for (const BatchIsa isa : SupportedIsas()) {
    const int W = BatchIsaLanes(isa);
    for (const Model& model : models) {
      const int n = model.dof();
      BatchData bd(model, isa);
      for (const int count : {1, W - 1, W, W + 1, 37}) {
        if (count < 1) continue;
        const MatrixXd Q = RandomStates(n, count, rng, 3), Qd = RandomStates(n, count, rng, 2),
                       Qdd = RandomStates(n, count, rng, 5);
        Loads loads = Loads::Of(model);
        loads.gravity << 0.3, -1.2, -9.7;
        loads.f_tip << 0.4, -0.2, 0.9, 3, -5, 7;
        MatrixXd tau(n, count);
        InverseDynamicsBatch(model, bd, Q, Qd, Qdd, loads, tau);
        EXPECT_LT(MaxRelToSingle(model, Q, Qd, Qdd, loads, tau), 1e-13)
            << BatchIsaName(isa) << " " << model.name << " n " << n << " count " << count;
      }
    }
  }
}

// Large joint angles (continuous joints wrap many times): the vector sin/cos stay accurate.
TEST(InverseDynamicsBatch, LargeAnglesEqualSingleState) {
  std::mt19937 rng(9);
  const Model model = test::PandaLike();
  for (const BatchIsa isa : SupportedIsas()) {
    BatchData bd(model, isa);
    const MatrixXd Q = RandomStates(7, 19, rng, 1e4), Qd = RandomStates(7, 19, rng, 2),
                   Qdd = RandomStates(7, 19, rng, 5);
    MatrixXd tau(7, 19);
    InverseDynamicsBatch(model, bd, Q, Qd, Qdd, tau);
    EXPECT_LT(MaxRelToSingle(model, Q, Qd, Qdd, Loads::Of(model), tau), 1e-13) << BatchIsaName(isa);
  }
}

// Blocks of a bigger matrix (outer stride != n) are read and written in place.
TEST(InverseDynamicsBatch, ReadsAndWritesStridedBlocks) {
  std::mt19937 rng(2);
  const Model model = test::AxisTree(6, 2);
  BatchData bd(model);
  const MatrixXd big = RandomStates(9, 11, rng, 2);
  MatrixXd out = MatrixXd::Constant(8, 11, 42.0);
  InverseDynamicsBatch(model, bd, big.topRows(6), big.bottomRows(6), big.middleRows(1, 6), out.bottomRows(6));
  EXPECT_EQ(out.topRows(2), MatrixXd::Constant(2, 11, 42.0));  // untouched
  EXPECT_LT(MaxRelToSingle(model, big.topRows(6), big.bottomRows(6), big.middleRows(1, 6), Loads::Of(model),
                           out.bottomRows(6)),
            1e-13);
}

TEST(InverseDynamicsBatch, ZeroStatesIsANoOp) {
  const Model model = test::PandaLike();
  BatchData bd(model);
  MatrixXd none(7, 0), tau(7, 0);
  EXPECT_NO_THROW(InverseDynamicsBatch(model, bd, none, none, none, tau));
}

// The argument an InvalidArgument from `call` names, "(no throw)" if it throws none.
template <class F>
std::string ArgumentOf(F&& call) {
  try {
    call();
  } catch (const InvalidArgument& e) {
    return e.argument();
  }
  return std::string("(no throw)");
}

TEST(InverseDynamicsBatch, BadArgumentsNameTheField) {
  const Model model = test::PandaLike();
  BatchData bd(model);
  const MatrixXd ok = MatrixXd::Zero(7, 3);
  MatrixXd tau(7, 3);
  EXPECT_EQ(ArgumentOf([&] { InverseDynamicsBatch(model, bd, MatrixXd::Zero(6, 3), ok, ok, tau); }), "q");
  EXPECT_EQ(ArgumentOf([&] { InverseDynamicsBatch(model, bd, ok, MatrixXd::Zero(7, 2), ok, tau); }), "qd");
  MatrixXd bad = ok;
  bad(4, 2) = std::nan("");
  EXPECT_EQ(ArgumentOf([&] { InverseDynamicsBatch(model, bd, ok, ok, bad, tau); }), "qdd");
  MatrixXd small(7, 2);
  EXPECT_EQ(ArgumentOf([&] { InverseDynamicsBatch(model, bd, ok, ok, ok, small); }), "tau");
  Loads loads = Loads::Of(model);
  loads.tip_frame = 999;
  EXPECT_EQ(ArgumentOf([&] { InverseDynamicsBatch(model, bd, ok, ok, ok, loads, tau); }), "tip_frame");
  const Model other = test::AxisTree(4, 1);
  EXPECT_EQ(ArgumentOf([&] { InverseDynamicsBatch(other, bd, ok, ok, ok, tau); }), "data");
}

// ---- MassMatrixBatch and ForwardDynamicsBatch ---------------------------------------------

const std::vector<Model>& BatchModels() {
  static const std::vector<Model> models = {test::PandaLike(), test::AxisTree(12, 3), test::AxisTree(7, 4, true),
                                            test::RandomTree(9, 8), test::BookChain()};
  return models;
}

// Every ISA: column s of the batch is MassMatrix(q_s) to 1e-13 relative (to max |M|), for odd
// counts, on trees and chains with every joint kind (the batch is symmetric and zero where
// branches do not couple, as the single-state one).
TEST(MassMatrixBatch, EqualsSingleStateForEveryIsaAndCount) {
  std::mt19937 rng(15);
  for (const BatchIsa isa : SupportedIsas()) {
    const int W = BatchIsaLanes(isa);
    for (const Model& model : BatchModels()) {
      const int n = model.dof();
      BatchData bd(model, isa);
      Data data(model);
      for (const int count : {1, W - 1, W + 1, 37}) {
        if (count < 1) continue;
        const MatrixXd Q = RandomStates(n, count, rng, 3);
        MatrixXd M(n * n, count);
        MassMatrixBatch(model, bd, Q, M);
        double err = 0;
        for (int s = 0; s < count; ++s) {
          const MatrixXd& Ms = MassMatrix(model, data, Q.col(s));
          const Eigen::Map<const MatrixXd> Mb(M.col(s).data(), n, n);
          err = std::max(err, (Mb - Ms).cwiseAbs().maxCoeff() / Ms.cwiseAbs().maxCoeff());
          EXPECT_EQ((Mb - Mb.transpose()).cwiseAbs().maxCoeff(), 0.0);
        }
        EXPECT_LT(err, 1e-13) << BatchIsaName(isa) << " " << model.name << " count " << count;
      }
    }
  }
}

// Large n, every ISA: a 48-joint serial chain (every joint kind; the batch writes M from a packed
// triangle, whole columns per block of lanes, the last block of a column overlapping the one
// before) and a 40-body branched tree (entries of bodies on different branches are exactly 0,
// as the single-state CRBA leaves them), into a block of a bigger matrix (outer stride
// n * n + 3) whose other rows stay untouched.
TEST(MassMatrixBatch, LargeChainAndBranchedTreeEqualSingleStateForEveryIsa) {
  std::mt19937 rng(17);
  const std::vector<Model> models = {test::AxisTree(48, 21, true), test::AxisTree(40, 22), test::RandomTree(13, 5)};
  for (const BatchIsa isa : SupportedIsas()) {
    const int W = BatchIsaLanes(isa);
    for (const Model& model : models) {
      const int n = model.dof();
      BatchData bd(model, isa);
      Data data(model);
      // related[i][j]: j supports i, i supports j, or i = j: where the CRBA can be nonzero
      std::vector<std::vector<bool>> related(n, std::vector<bool>(n, false));
      for (int i = 0; i < n; ++i)
        for (int j = i; j >= 0; j = model.parent[j]) related[i][j] = related[j][i] = true;
      for (const int count : {1, W + 1, 2 * W + 3}) {
        const MatrixXd Q = RandomStates(n, count, rng, 3);
        MatrixXd big = MatrixXd::Constant(n * n + 3, count, 42.0);
        MassMatrixBatch(model, bd, Q, big.bottomRows(n * n));
        EXPECT_EQ(big.topRows(3), MatrixXd::Constant(3, count, 42.0)) << BatchIsaName(isa) << " " << model.name;
        double err = 0;
        for (int s = 0; s < count; ++s) {
          const MatrixXd& Ms = MassMatrix(model, data, Q.col(s));
          const MatrixXd Mb = Eigen::Map<const MatrixXd>(big.col(s).data() + 3, n, n);
          err = std::max(err, (Mb - Ms).cwiseAbs().maxCoeff() / Ms.cwiseAbs().maxCoeff());
          EXPECT_EQ((Mb - Mb.transpose()).cwiseAbs().maxCoeff(), 0.0);
          for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
              if (!related[i][j]) { ASSERT_EQ(Mb(i, j), 0.0) << model.name << " (" << i << ", " << j << ")"; }
        }
        EXPECT_LT(err, 1e-13) << BatchIsaName(isa) << " " << model.name << " n " << n << " count " << count;
      }
    }
  }
}

// Every ISA: qdd_s equals the single-state ForwardDynamics (the same ABA) to 1e-13 relative to
// max(1, |qdd_s|), with gravity and a tip wrench; and M(q_s) qdd_s + ID(q_s, qd_s, 0) = tau_s.
TEST(ForwardDynamicsBatch, EqualsSingleStateForEveryIsaAndCount) {
  std::mt19937 rng(16);
  for (const BatchIsa isa : SupportedIsas()) {
    const int W = BatchIsaLanes(isa);
    for (const Model& model : BatchModels()) {
      const int n = model.dof();
      BatchData bd(model, isa);
      Data data(model);
      Loads loads = Loads::Of(model);
      loads.gravity << 0.3, -1.2, -9.7;
      loads.f_tip << 0.4, -0.2, 0.9, 3, -5, 7;
      for (const int count : {1, W - 1, W + 1, 37}) {
        if (count < 1) continue;
        const MatrixXd Q = RandomStates(n, count, rng, 3), Qd = RandomStates(n, count, rng, 2),
                       Tau = RandomStates(n, count, rng, 10);
        MatrixXd qdd(n, count);
        ForwardDynamicsBatch(model, bd, Q, Qd, Tau, loads, qdd);
        double err = 0, resid = 0;
        for (int s = 0; s < count; ++s) {
          const VectorXd single = ForwardDynamics(model, data, Q.col(s), Qd.col(s), Tau.col(s), loads);
          err = std::max(err, (qdd.col(s) - single).cwiseAbs().maxCoeff() / std::max(1.0, single.cwiseAbs().maxCoeff()));
          const VectorXd tau = InverseDynamics(model, data, Q.col(s), Qd.col(s), qdd.col(s), loads);
          resid = std::max(resid, (tau - Tau.col(s)).cwiseAbs().maxCoeff() / std::max(1.0, Tau.col(s).cwiseAbs().maxCoeff()));
        }
        EXPECT_LT(err, 1e-13) << BatchIsaName(isa) << " " << model.name << " count " << count;
        EXPECT_LT(resid, 1e-10) << BatchIsaName(isa) << " " << model.name << " count " << count;
      }
    }
  }
}

TEST(ForwardDynamicsBatch, BadArgumentsNameTheFieldAndASingularStateIsNamed) {
  const Model model = test::PandaLike();
  BatchData bd(model);
  const MatrixXd ok = MatrixXd::Zero(7, 3);
  MatrixXd qdd(7, 3), M(49, 3);
  EXPECT_EQ(ArgumentOf([&] { ForwardDynamicsBatch(model, bd, MatrixXd::Zero(6, 3), ok, ok, qdd); }), "q");
  EXPECT_EQ(ArgumentOf([&] { ForwardDynamicsBatch(model, bd, ok, MatrixXd::Zero(7, 2), ok, qdd); }), "qd");
  MatrixXd bad = ok;
  bad(4, 2) = std::nan("");
  EXPECT_EQ(ArgumentOf([&] { ForwardDynamicsBatch(model, bd, ok, ok, bad, qdd); }), "tau");
  MatrixXd small(7, 2);
  EXPECT_EQ(ArgumentOf([&] { ForwardDynamicsBatch(model, bd, ok, ok, ok, small); }), "qdd");
  EXPECT_EQ(ArgumentOf([&] { MassMatrixBatch(model, bd, bad, M); }), "q");
  EXPECT_EQ(ArgumentOf([&] { MassMatrixBatch(model, bd, ok, qdd); }), "M");
  const Model other = test::AxisTree(4, 1);
  EXPECT_EQ(ArgumentOf([&] { MassMatrixBatch(other, bd, ok, M); }), "data");

  // a massless last link: M(q) is singular at every q; the error names the state and the joint
  ModelBuilder b("massless_tip", "base");
  for (int i = 0; i < 3; ++i) {
    JointSpec j;
    j.name = test::Numbered("j", i);
    j.parent = i - 1;
    j.origin = SE3(Matrix3d::Identity(), Vector3d(0, 0, 0.3));
    j.A = JointSpec::RevoluteAxis(Vector3d(i == 1 ? 0 : 1, i == 1 ? 1 : 0, 0));
    b.AddBody(j, i < 2 ? SpatialInertia(1.0, Vector3d(0, 0, 0.1), Matrix3d::Identity() * 0.01) : SpatialInertia(),
              test::Numbered("b", i));
  }
  const Model singular = b.Build();
  BatchData sbd(singular);
  MatrixXd z = MatrixXd::Zero(3, 5), out(3, 5);
  try {
    ForwardDynamicsBatch(singular, sbd, z, z, z, out);
    FAIL() << "no throw";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("state 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'j2'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace chaindyn
