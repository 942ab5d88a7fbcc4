// chaindyn/core/batch.hpp — inverse dynamics, the mass matrix and forward dynamics for many
// states of one robot at once (Modern Robotics 8.3.2, 8.2 and 8.5: the recursions of
// core/inverse_dynamics.hpp, core/mass_matrix.hpp, core/forward_dynamics.hpp), vectorised across
// states.
//
//   tau_s = M(q_s) qdd_s + c(q_s, qd_s) + g(q_s) + J^T(q_s) F_tip          for s = 0 .. count-1
//
// The states are processed in groups of W (the SIMD width: 8 with AVX-512F, 4 with AVX2 + FMA,
// 2 with the build's baseline instructions), one state per vector lane, the workspace laid out
// as a structure of arrays (per body: each quantity as W consecutive doubles). The instruction
// set is chosen at run time from what the CPU has (BestBatchIsa), so a portable build
// (x86-64-v2) still uses AVX2 / AVX-512 on a CPU that has them. Every ISA gives the single-state
// InverseDynamics's torques to ~1e-15 relative (the vector sin/cos differ by a few ulp).
//
// Sizes: q, qd, qdd (n x count), column s = state s; tau (n x count) receives column s = tau_s.
// Units as in core/inverse_dynamics.hpp. Gravity, F_tip and the tip frame are shared by all
// states (Loads). No heap allocation per call: BatchData holds the workspace of one group.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/loads.hpp"
#include "core/model.hpp"

namespace chaindyn {

enum class BatchIsa : std::uint8_t { kBaseline, kAvx2, kAvx512 };

const char* BatchIsaName(BatchIsa isa);  // "baseline", "avx2", "avx512"
int BatchIsaLanes(BatchIsa isa);         // states per group: 2, 4, 8
// True if the kernel for `isa` is compiled in and this CPU can run it.
bool BatchIsaSupported(BatchIsa isa);
// The widest supported ISA.
BatchIsa BestBatchIsa();

namespace detail::batch {
struct FlatJoint;
}

// The per-thread workspace of the batched algorithms for one Model (like Data).
class BatchData {
 public:
  // Throws InvalidArgument("isa") if `isa` is not supported on this CPU.
  explicit BatchData(const Model& model, BatchIsa isa = BestBatchIsa());
  ~BatchData();
  BatchData(BatchData&&) noexcept;
  BatchData& operator=(BatchData&&) noexcept;

  BatchIsa isa() const { return isa_; }
  int n() const { return n_; }

  // internal: the model in plain doubles and the workspace of one lane group
  const detail::batch::FlatJoint* joints() const { return joints_.get(); }
  double* work() { return work_; }

 private:
  BatchIsa isa_;
  int n_;
  std::unique_ptr<detail::batch::FlatJoint[]> joints_;
  std::vector<double> storage_;
  double* work_ = nullptr;  // 64-byte aligned inside storage_
};

// tau_s for every state s, under the model's gravity and no tip wrench.
void InverseDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn qdd,
                          Eigen::Ref<MatrixXd> tau);
// tau_s for every state s under `loads`. Throws InvalidArgument naming "q", "qd", "qdd" or "tau"
// (wrong row count, column counts that differ, a non-finite entry, with the column: "q column 3
// has a non-finite entry") or a field of `loads`.
void InverseDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn qdd, const Loads& loads,
                          Eigen::Ref<MatrixXd> tau);

// M(q_s) for every state s (core/mass_matrix.hpp's CRBA in {0}, lane-wise): column s of M
// ((n * n) x count) is M(q_s) column-major, i.e. Eigen::Map<MatrixXd>(M.col(s).data(), n, n).
// Equal to MassMatrix to ~1e-15 relative. Throws InvalidArgument naming "q" or "M".
void MassMatrixBatch(const Model& model, BatchData& data, MatIn q, Eigen::Ref<MatrixXd> M);

// qdd_s = FD(q_s, qd_s, tau_s) for every state s (core/forward_dynamics.hpp's articulated body
// algorithm in {0}, lane-wise), under the model's gravity or `loads` (shared by all states).
// Sizes: q, qd, tau, qdd (n x count). Equal to ForwardDynamics to ~1e-14 relative (the ABA's own
// rounding, amplified by the conditioning of M, as between ForwardDynamics and
// ForwardDynamicsNaive). Throws InvalidArgument naming "q", "qd", "tau", "qdd" or a field of
// `loads`, and NumericalError naming the first state and joint where M(q) is singular.
void ForwardDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn tau, Eigen::Ref<MatrixXd> qdd);
void ForwardDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn tau, const Loads& loads,
                          Eigen::Ref<MatrixXd> qdd);

}  // namespace chaindyn
