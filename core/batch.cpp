#include "core/batch.hpp"

#include <cstring>
#include <string>

#include "core/batch_kernel.hpp"
#include "core/checks.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/types.hpp"

namespace chaindyn {

using detail::batch::FlatJoint;

const char* BatchIsaName(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::kAvx2: return "avx2";
    case BatchIsa::kAvx512: return "avx512";
    case BatchIsa::kBaseline:
    default: return "baseline";
  }
}

int BatchIsaLanes(BatchIsa isa) { return isa == BatchIsa::kAvx512 ? 8 : isa == BatchIsa::kAvx2 ? 4 : 2; }

bool BatchIsaSupported(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::kBaseline: return true;
#if CHAINDYN_BATCH_X86
    case BatchIsa::kAvx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case BatchIsa::kAvx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
#endif
    default: return false;
  }
}

BatchIsa BestBatchIsa() {
  for (const BatchIsa isa : {BatchIsa::kAvx512, BatchIsa::kAvx2})
    if (BatchIsaSupported(isa)) return isa;
  return BatchIsa::kBaseline;
}

namespace {

// Joint i and body i of the model in plain doubles (rotations row-major).
FlatJoint Flatten(const Model& model, int i) {
  const Joint& j = model.joints[i];
  FlatJoint f;
  f.parent = model.parent[i];
  f.kind = static_cast<int>(j.kind);
  f.scale = j.scale;
  f.a = j.sign * j.scale;
  for (int k = 0; k < 6; ++k) {
    f.unit[k] = j.unit[k];
    f.A[k] = j.A[k];
  }
  const BodyInertia& G = model.G[i];
  f.m = G.m;
  for (int r = 0; r < 3; ++r) {
    f.Mp[r] = model.M[i].p[r];
    f.h[r] = G.h[r];
    for (int c = 0; c < 3; ++c) {
      f.MR[3 * r + c] = model.M[i].R(r, c);
      f.Io[3 * r + c] = G.Io(r, c);
    }
  }
  return f;
}

void CheckStates(const char* argument, MatIn x, int n, Eigen::Index count) {
  if (x.rows() != n)
    throw InvalidArgument(argument, std::string(argument) + " has " + std::to_string(x.rows()) +
                                        " rows, the robot has " + std::to_string(n) + " joints");
  if (x.cols() != count)
    throw InvalidArgument(argument, std::string(argument) + " has " + std::to_string(x.cols()) +
                                        " states (columns), q has " + std::to_string(count));
  for (Eigen::Index s = 0; s < count; ++s)
    if (!x.col(s).allFinite())
      throw InvalidArgument(argument, std::string(argument) + " column " + std::to_string(s) +
                                          " has a non-finite entry");
}

}  // namespace

BatchData::BatchData(const Model& model, BatchIsa isa) : isa_(isa), n_(model.dof()) {
  if (!BatchIsaSupported(isa))
    throw InvalidArgument("isa", std::string("the batch kernel '") + BatchIsaName(isa) +
                                     "' is not available on this CPU");
  joints_ = std::make_unique<FlatJoint[]>(static_cast<size_t>(n_));
  for (int i = 0; i < n_; ++i) {
    joints_[i] = Flatten(model, i);
    const int p = joints_[i].parent;
    joints_[i].depth = p < 0 ? 0 : joints_[p].depth + 1;  // parents come first (Model's order)
  }
  constexpr size_t kAlign = 64 / sizeof(double);
  storage_.assign(detail::batch::BatchWorkDoubles(n_) + kAlign, 0.0);
  const auto addr = reinterpret_cast<std::uintptr_t>(storage_.data());
  work_ = storage_.data() + (kAlign - (addr / sizeof(double)) % kAlign) % kAlign;
}

BatchData::~BatchData() = default;
BatchData::BatchData(BatchData&&) noexcept = default;
BatchData& BatchData::operator=(BatchData&&) noexcept = default;

void InverseDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn qdd,
                          Eigen::Ref<MatrixXd> tau) {
  InverseDynamicsBatch(model, data, q, qd, qdd, Loads::Of(model), tau);
}

namespace {

void CheckOutput(const char* argument, Eigen::Ref<MatrixXd>& out, Eigen::Index rows, Eigen::Index count) {
  if (out.rows() != rows || out.cols() != count)
    throw InvalidArgument(argument, std::string(argument) + " must be " + std::to_string(rows) + " x " +
                                        std::to_string(count));
}

// The batch of `count` states: the model's joints, the workspace, gravity and F_tip carried to
// the body that holds the tip frame ([Ad_{T_{n+1,b}}]^T F_tip).
detail::batch::IdBatch MakeBatch(const Model& model, BatchData& data, Eigen::Index count, const Loads& loads, int tip) {
  detail::batch::IdBatch b;
  b.n = model.dof();
  b.joints = data.joints();
  b.count = static_cast<int>(count);
  for (int k = 0; k < 3; ++k) b.gravity[k] = loads.gravity[k];
  const Frame& frame = model.frames[tip];
  b.tip_body = frame.body;
  if (frame.body >= 0) {
    const Vector6d Fb = frame.placement.AdInvT(loads.f_tip);
    for (int k = 0; k < 6; ++k) b.f_tip[k] = Fb[k];
  }
  b.work = data.work();
  return b;
}

void CheckData(const Model& model, const BatchData& data) {
  if (data.n() != model.dof()) throw InvalidArgument("data", "the BatchData was made for another model");
}

}  // namespace

void InverseDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn qdd, const Loads& loads,
                          Eigen::Ref<MatrixXd> tau) {
  const int n = model.dof();
  CheckData(model, data);
  const Eigen::Index count = q.cols();
  CheckStates("q", q, n, count);
  CheckStates("qd", qd, n, count);
  CheckStates("qdd", qdd, n, count);
  CheckOutput("tau", tau, n, count);
  const int tip = detail::CheckLoads(model, loads);
  if (count == 0 || n == 0) return;

  detail::batch::IdBatch b = MakeBatch(model, data, count, loads, tip);
  b.q = q.data();
  b.qd = qd.data();
  b.qdd = qdd.data();
  b.tau = tau.data();
  b.ldq = q.outerStride();
  b.ldqd = qd.outerStride();
  b.ldqdd = qdd.outerStride();
  b.ldtau = tau.outerStride();
  switch (data.isa()) {
#if CHAINDYN_BATCH_X86
    case BatchIsa::kAvx512: detail::batch::InverseDynamicsAvx512(b); return;
    case BatchIsa::kAvx2: detail::batch::InverseDynamicsAvx2(b); return;
#endif
    default: detail::batch::InverseDynamicsBaseline(b); return;
  }
}

void MassMatrixBatch(const Model& model, BatchData& data, MatIn q, Eigen::Ref<MatrixXd> M) {
  const int n = model.dof();
  CheckData(model, data);
  const Eigen::Index count = q.cols();
  CheckStates("q", q, n, count);
  CheckOutput("M", M, static_cast<Eigen::Index>(n) * n, count);
  if (count == 0 || n == 0) return;
  detail::batch::IdBatch b = MakeBatch(model, data, count, Loads::Of(model), detail::CheckLoads(model, Loads::Of(model)));
  b.q = q.data();  // the CRBA reads only q
  b.ldq = q.outerStride();
  b.out = M.data();
  b.ldout = M.outerStride();
  switch (data.isa()) {
#if CHAINDYN_BATCH_X86
    case BatchIsa::kAvx512: detail::batch::MassMatrixAvx512(b); return;
    case BatchIsa::kAvx2: detail::batch::MassMatrixAvx2(b); return;
#endif
    default: detail::batch::MassMatrixBaseline(b); return;
  }
}

void ForwardDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn tau, Eigen::Ref<MatrixXd> qdd) {
  ForwardDynamicsBatch(model, data, q, qd, tau, Loads::Of(model), qdd);
}

void ForwardDynamicsBatch(const Model& model, BatchData& data, MatIn q, MatIn qd, MatIn tau, const Loads& loads,
                          Eigen::Ref<MatrixXd> qdd) {
  const int n = model.dof();
  CheckData(model, data);
  const Eigen::Index count = q.cols();
  CheckStates("q", q, n, count);
  CheckStates("qd", qd, n, count);
  CheckStates("tau", tau, n, count);
  CheckOutput("qdd", qdd, n, count);
  const int tip = detail::CheckLoads(model, loads);
  if (count == 0 || n == 0) return;
  detail::batch::IdBatch b = MakeBatch(model, data, count, loads, tip);
  b.q = q.data();
  b.qd = qd.data();
  b.qdd = tau.data();  // the kernel reads tau_i from the qdd lanes
  b.ldq = q.outerStride();
  b.ldqd = qd.outerStride();
  b.ldqdd = tau.outerStride();
  b.out = qdd.data();
  b.ldout = qdd.outerStride();
  switch (data.isa()) {
#if CHAINDYN_BATCH_X86
    case BatchIsa::kAvx512: detail::batch::ForwardDynamicsAvx512(b); break;
    case BatchIsa::kAvx2: detail::batch::ForwardDynamicsAvx2(b); break;
#endif
    default: detail::batch::ForwardDynamicsBaseline(b); break;
  }
  if (b.singular_state >= 0)
    throw NumericalError("forward dynamics: state " + std::to_string(b.singular_state) +
                         ": the mass matrix is singular at joint '" + model.joints[b.singular_joint].name +
                         "' (articulated inertia about its axis D = " + std::to_string(b.singular_D) +
                         "): the subtree it moves has no mass or inertia along the joint");
}

}  // namespace chaindyn
