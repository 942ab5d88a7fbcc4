#include "core/mass_matrix.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/sin_cos.hpp"
#include "core/world_frame.hpp"

namespace chaindyn {

namespace {

// The forward pass below has two callers (the fixed and the floating CRBA); forced inline so the
// fixed CRBA's code is what it was with one caller (measured: ~25% slower when not inlined).
#if defined(__GNUC__) || defined(__clang__)
#define CHAINDYN_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define CHAINDYN_ALWAYS_INLINE inline
#endif

// The forward pass for a rotation about +-e_a (JointMotionKind kRotationX/Y/Z), in scalar code
// on local copies of the fixed-size storage (column-major: R(r, c) = R[r + 3 c]): Eigen's packed
// 3-vectors cost more shuffles than arithmetic here, and the copies let the compiler keep the
// operands in registers across the stores. With s = sign sin(theta), c = cos(theta):
//   P       = R_{0,lambda(i)} M_{lambda(i),i}.R
//   R_{0,i} = P Rot_a(sign theta):  col a = P e_a,  col b = c P e_b + s P e_d,  col d = c P e_d - s P e_b
//   p_{0,i} = R_{0,lambda(i)} M.p + p_{0,lambda(i)}
//   S_i     = (w, p_{0,i} x w),  w = sign scale R_{0,i} e_a
// kRoot: the parent is the base (T_{0,lambda(i)} = 1), so P = M.R and p_{0,i} = M.p.
template <int a, bool kRoot>
CHAINDYN_ALWAYS_INLINE void AxisBodyInBase(const SE3& oMp, const SE3& M, const Joint& j, double sin_theta, double c, SE3& oMi,
                    Vector6d& S) {
  constexpr int b = (a + 1) % 3, d = (a + 2) % 3;
  const double s = j.sign * sin_theta;
  double A[9], B[9], mp[3], pp[3], R[9], p[3];
  for (int k = 0; k < 9; ++k) B[k] = M.R.data()[k];
  for (int k = 0; k < 3; ++k) mp[k] = M.p[k];
  if constexpr (!kRoot) {
    for (int k = 0; k < 9; ++k) A[k] = oMp.R.data()[k];
    for (int k = 0; k < 3; ++k) pp[k] = oMp.p[k];
  }
  for (int r = 0; r < 3; ++r) {
    double Pa, Pb, Pd;
    if constexpr (kRoot) {
      Pa = B[r + 3 * a], Pb = B[r + 3 * b], Pd = B[r + 3 * d];
      p[r] = mp[r];
    } else {
      Pa = A[r] * B[3 * a] + A[r + 3] * B[3 * a + 1] + A[r + 6] * B[3 * a + 2];
      Pb = A[r] * B[3 * b] + A[r + 3] * B[3 * b + 1] + A[r + 6] * B[3 * b + 2];
      Pd = A[r] * B[3 * d] + A[r + 3] * B[3 * d + 1] + A[r + 6] * B[3 * d + 2];
      p[r] = A[r] * mp[0] + A[r + 3] * mp[1] + A[r + 6] * mp[2] + pp[r];
    }
    R[r + 3 * a] = Pa;
    R[r + 3 * b] = c * Pb + s * Pd;
    R[r + 3 * d] = c * Pd - s * Pb;
  }
  const double k = j.sign * j.scale;
  const double w0 = k * R[3 * a], w1 = k * R[3 * a + 1], w2 = k * R[3 * a + 2];
  for (int e = 0; e < 9; ++e) oMi.R.data()[e] = R[e];
  for (int e = 0; e < 3; ++e) oMi.p[e] = p[e];
  S[0] = w0;
  S[1] = w1;
  S[2] = w2;
  S[3] = p[1] * w2 - p[2] * w1;
  S[4] = p[2] * w0 - p[0] * w2;
  S[5] = p[0] * w1 - p[1] * w0;
}

// G_i^0: the rigid-body inertia (m, h, I_o) of {i} expressed in {0}, X = T_{0,i} = (R, p), as
// core/world_frame.hpp's TransformInertia, in scalar code on local copies:
//   y = R h,  h' = y + m p,  I_o' = R I_o R^T - (p h'^T + y p^T) + (p.h' + y.p) 1
CHAINDYN_ALWAYS_INLINE void InertiaInBase(const SE3& X, const BodyInertia& Y, BodyInertia& out) {
  double R[9], I[9], p[3], h[3];
  for (int k = 0; k < 9; ++k) R[k] = X.R.data()[k], I[k] = Y.Io.data()[k];
  for (int k = 0; k < 3; ++k) p[k] = X.p[k], h[k] = Y.h[k];
  const double m = Y.m;
  double y[3], hp[3];
  for (int r = 0; r < 3; ++r) {
    y[r] = R[r] * h[0] + R[r + 3] * h[1] + R[r + 6] * h[2];
    hp[r] = y[r] + m * p[r];
  }
  // B = R I_o (column-major), then (R I_o R^T)_rc = sum_k B_rk R_ck
  double B[9];
  for (int col = 0; col < 3; ++col)
    for (int r = 0; r < 3; ++r) B[r + 3 * col] = R[r] * I[3 * col] + R[r + 3] * I[3 * col + 1] + R[r + 6] * I[3 * col + 2];
  const double diag = p[0] * hp[0] + p[1] * hp[1] + p[2] * hp[2] + y[0] * p[0] + y[1] * p[1] + y[2] * p[2];
  double O[9];
  for (int col = 0; col < 3; ++col)
    for (int r = col; r < 3; ++r)
      O[r + 3 * col] = O[col + 3 * r] = B[r] * R[col] + B[r + 3] * R[col + 3] + B[r + 6] * R[col + 6] -
                                        (p[r] * hp[col] + y[r] * p[col]) + (r == col ? diag : 0.0);
  out.m = m;
  for (int k = 0; k < 3; ++k) out.h[k] = hp[k];
  for (int k = 0; k < 9; ++k) out.Io.data()[k] = O[k];
}

// Forward pass for body i: data.oMi[i] = T_{0,i}, data.S0[i] = S_i, data.Yc[i] = G_i^0;
// sin_theta, cos_theta of theta_i = scale q_i (used by the coordinate-axis rotations only).
CHAINDYN_ALWAYS_INLINE void BodyInBase(const Model& model, Data& data, int i, double qi, double sin_theta, double cos_theta) {
  static const SE3 kIdentity;
  const Joint& joint = model.joints[i];
  const int p = model.parent[i];
  const SE3& oMp = p < 0 ? kIdentity : data.oMi[p];
  SE3& oMi = data.oMi[i];
  const SE3& M = model.M[i];
  Vector6d& S = data.S0[i];
  switch (joint.kind) {
    case JointMotionKind::kRotationX:
      if (p < 0) AxisBodyInBase<0, true>(oMp, M, joint, sin_theta, cos_theta, oMi, S);
      else AxisBodyInBase<0, false>(oMp, M, joint, sin_theta, cos_theta, oMi, S);
      break;
    case JointMotionKind::kRotationY:
      if (p < 0) AxisBodyInBase<1, true>(oMp, M, joint, sin_theta, cos_theta, oMi, S);
      else AxisBodyInBase<1, false>(oMp, M, joint, sin_theta, cos_theta, oMi, S);
      break;
    case JointMotionKind::kRotationZ:
      if (p < 0) AxisBodyInBase<2, true>(oMp, M, joint, sin_theta, cos_theta, oMi, S);
      else AxisBodyInBase<2, false>(oMp, M, joint, sin_theta, cos_theta, oMi, S);
      break;
    default:
      data.Yc[i] = detail::BaseFrameBody(model, data, i, qi);
      return;
  }
  InertiaInBase(oMi, model.G[i], data.Yc[i]);
}


// The CRBA on the joints of a floating model (kFloating: M is nv x nv with the joints at offset
// 6, and the root's rows get F_i = Yc_i S_i: the root is a 6-dof joint with motion subspace I_6);
// detail::Crba is the fixed one, written out.
template <bool kFloating>
void CrbaImpl(const Model& model, Data& data, VecIn q) {
  const int n = model.dof();
  constexpr int o = kFloating ? 6 : 0;  // the joints' offset in M
  const int ld = n + o;                 // M's leading dimension

  // ---- forward pass, base to tip: T_{0,i} = T_{0,lambda(i)} M_{lambda(i),i} exp([A_i] q_i),
  //      S_i = [Ad_{T_{0,i}}] A_i, Yc_i = G_i^{0} (completed by the backward pass) -------------
  //      (sin and cos of eight joint angles at a time, core/sin_cos.hpp)
  for (int i0 = 0; i0 < n; i0 += 8) {
    double theta[8] = {}, s[8], c[8];
    const int end = i0 + 8 < n ? i0 + 8 : n;
    for (int i = i0; i < end; ++i) theta[i - i0] = model.joints[i].scale * q[i];
    detail::SinCos8(theta, s, c);
    for (int i = i0; i < end; ++i) BodyInBase(model, data, i, q[i], s[i - i0], c[i - i0]);
  }

  // ---- backward pass, tip to base: when body i is reached its children have added theirs, so
  //      Yc_i is complete;  F_i = Yc_i S_i = (I_o w + h x v, m v - h x w) for S_i = (w, v);
  //      M_ji = M_ij = S_j^T F_i for j = i and its ancestors;
  //      Yc_lambda(i) += Yc_i (all in {0}: a plain sum of the ten parameters) ----------------
  double* M = data.Mq.data();
  // Bodies that are neither ancestors nor descendants couple through nothing; in a serial chain
  // every pair is one or the other, and every entry is written below.
  bool chain = true;
  for (int i = 0; i < n && chain; ++i) chain = model.parent[i] == i - 1;
  if (!chain || kFloating) data.Mq.setZero();
  for (int i = n - 1; i >= 0; --i) {
    const BodyInertia& Yi = data.Yc[i];
    const double* S = data.S0[i].data();
    const double* I = Yi.Io.data();
    const double* h = Yi.h.data();
    const double m = Yi.m;
    double F[6];
    F[0] = I[0] * S[0] + I[3] * S[1] + I[6] * S[2] + (h[1] * S[5] - h[2] * S[4]);
    F[1] = I[1] * S[0] + I[4] * S[1] + I[7] * S[2] + (h[2] * S[3] - h[0] * S[5]);
    F[2] = I[2] * S[0] + I[5] * S[1] + I[8] * S[2] + (h[0] * S[4] - h[1] * S[3]);
    F[3] = m * S[3] - (h[1] * S[2] - h[2] * S[1]);
    F[4] = m * S[4] - (h[2] * S[0] - h[0] * S[2]);
    F[5] = m * S[5] - (h[0] * S[1] - h[1] * S[0]);
    M[(o + i) + ld * (o + i)] = S[0] * F[0] + S[1] * F[1] + S[2] * F[2] + S[3] * F[3] + S[4] * F[4] + S[5] * F[5];
    const int p = model.parent[i];
    for (int j = p; j >= 0; j = model.parent[j]) {
      const double* Sj = data.S0[j].data();
      M[(o + i) + ld * (o + j)] = M[(o + j) + ld * (o + i)] =
          Sj[0] * F[0] + Sj[1] * F[1] + Sj[2] * F[2] + Sj[3] * F[3] + Sj[4] * F[4] + Sj[5] * F[5];
    }
    if constexpr (kFloating) {
      // root rows: I_6^T F_i = F_i
      for (int r = 0; r < 6; ++r) M[r + ld * (o + i)] = M[(o + i) + ld * r] = F[r];
    }
    if (p < 0) continue;
    BodyInertia& Yp = data.Yc[p];
    Yp.m += m;
    double* hp = Yp.h.data();
    double* Ip = Yp.Io.data();
    for (int k = 0; k < 3; ++k) hp[k] += h[k];
    for (int k = 0; k < 9; ++k) Ip[k] += I[k];
  }
  if constexpr (kFloating) {
    // Yc_root = G_root + sum over the root's children of Yc_c (in {b}); the root block I_6^T Yc I_6
    BodyInertia& Y = data.Yc_root = model.base_G;
    for (int c : model.children_of_base) {
      Y.m += data.Yc[c].m;
      Y.h += data.Yc[c].h;
      Y.Io += data.Yc[c].Io;
    }
    data.Mq.topLeftCorner<6, 6>() = Y.matrix();
  }
}

}  // namespace

namespace detail {

// The fixed CRBA keeps its own code: the fixed path does no new work.
void Crba(const Model& model, Data& data, VecIn q) {
  const int n = model.dof();

  // ---- forward pass, base to tip: T_{0,i} = T_{0,lambda(i)} M_{lambda(i),i} exp([A_i] q_i),
  //      S_i = [Ad_{T_{0,i}}] A_i, Yc_i = G_i^{0} (completed by the backward pass) -------------
  //      (sin and cos of eight joint angles at a time, core/sin_cos.hpp)
  for (int i0 = 0; i0 < n; i0 += 8) {
    double theta[8] = {}, s[8], c[8];
    const int end = i0 + 8 < n ? i0 + 8 : n;
    for (int i = i0; i < end; ++i) theta[i - i0] = model.joints[i].scale * q[i];
    SinCos8(theta, s, c);
    for (int i = i0; i < end; ++i) BodyInBase(model, data, i, q[i], s[i - i0], c[i - i0]);
  }

  // ---- backward pass, tip to base: when body i is reached its children have added theirs, so
  //      Yc_i is complete;  F_i = Yc_i S_i = (I_o w + h x v, m v - h x w) for S_i = (w, v);
  //      M_ji = M_ij = S_j^T F_i for j = i and its ancestors;
  //      Yc_lambda(i) += Yc_i (all in {0}: a plain sum of the ten parameters) ----------------
  double* M = data.Mq.data();
  // Bodies that are neither ancestors nor descendants couple through nothing; in a serial chain
  // every pair is one or the other, and every entry is written below.
  bool chain = true;
  for (int i = 0; i < n && chain; ++i) chain = model.parent[i] == i - 1;
  if (!chain) data.Mq.setZero();
  for (int i = n - 1; i >= 0; --i) {
    const BodyInertia& Yi = data.Yc[i];
    const double* S = data.S0[i].data();
    const double* I = Yi.Io.data();
    const double* h = Yi.h.data();
    const double m = Yi.m;
    double F[6];
    F[0] = I[0] * S[0] + I[3] * S[1] + I[6] * S[2] + (h[1] * S[5] - h[2] * S[4]);
    F[1] = I[1] * S[0] + I[4] * S[1] + I[7] * S[2] + (h[2] * S[3] - h[0] * S[5]);
    F[2] = I[2] * S[0] + I[5] * S[1] + I[8] * S[2] + (h[0] * S[4] - h[1] * S[3]);
    F[3] = m * S[3] - (h[1] * S[2] - h[2] * S[1]);
    F[4] = m * S[4] - (h[2] * S[0] - h[0] * S[2]);
    F[5] = m * S[5] - (h[0] * S[1] - h[1] * S[0]);
    M[i + n * i] = S[0] * F[0] + S[1] * F[1] + S[2] * F[2] + S[3] * F[3] + S[4] * F[4] + S[5] * F[5];
    const int p = model.parent[i];
    for (int j = p; j >= 0; j = model.parent[j]) {
      const double* Sj = data.S0[j].data();
      M[i + n * j] = M[j + n * i] =
          Sj[0] * F[0] + Sj[1] * F[1] + Sj[2] * F[2] + Sj[3] * F[3] + Sj[4] * F[4] + Sj[5] * F[5];
    }
    if (p < 0) continue;
    BodyInertia& Yp = data.Yc[p];
    Yp.m += m;
    double* hp = Yp.h.data();
    double* Ip = Yp.Io.data();
    for (int k = 0; k < 3; ++k) hp[k] += h[k];
    for (int k = 0; k < 9; ++k) Ip[k] += I[k];
  }
}

void CrbaFloating(const Model& model, Data& data, VecIn qj) { CrbaImpl<true>(model, data, qj); }

}  // namespace detail

const MatrixXd& MassMatrixNaive(const Model& model, Data& data, VecIn q) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    // column i: ID(q, qd = 0, qdd = e_i) with g = 0, F_tip = 0, nv calls
    data.zeros.setZero();
    for (int i = 0; i < model.nv(); ++i) {
      data.ei.setZero();
      data.ei[i] = 1;
      detail::RneaFloating(model, data, q, data.zeros, data.ei, Vector3d::Zero(), Vector6d::Zero(),
                           ResolveTipFrame(model, -1), nullptr);
      data.Mq.col(i) = data.tau;
    }
    return data.Mq;
  }
  const int n = model.dof();
  CheckJointVector("q", q, n);
  // column i: M(q) e_i = InverseDynamics(q, qd = 0, qdd = e_i, g = 0, F_tip = 0)   (book 8.3.3)
  const Vector3d g0 = Vector3d::Zero();
  const Vector6d f0 = Vector6d::Zero();
  data.zeros.setZero();
  for (int i = 0; i < n; ++i) {
    data.ei.setZero();
    data.ei[i] = 1;
    detail::Rnea(model, data, q, data.zeros, data.ei, g0, f0, ResolveTipFrame(model, -1), nullptr);
    data.Mq.col(i) = data.tau;
  }
  return data.Mq;
}

const MatrixXd& MassMatrix(const Model& model, Data& data, VecIn q) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    data.oMb = BasePose(q);
    detail::CrbaFloating(model, data, q.tail(model.dof()));
    return data.Mq;
  }
  CheckJointVector("q", q, model.dof());
  detail::Crba(model, data, q);
  return data.Mq;
}

}  // namespace chaindyn
