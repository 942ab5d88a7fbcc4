// chaindyn/core/batch_kernel.hpp — the Newton-Euler recursion (book 8.3.2, as in
// core/inverse_dynamics.hpp) on a group of states at once: one state per SIMD lane.
//
// Internal to core/batch.cpp. This header includes no Eigen and nothing with inline functions of
// external linkage: it is compiled once per instruction set (core/batch_baseline.cpp,
// batch_avx2.cpp, batch_avx512.cpp, each with its own -m flags), and a function shared between
// those translation units could be linked from the AVX-512 one into code that runs on a CPU
// without AVX-512. Everything below the plain structs lives in an anonymous namespace.
//
// A translation unit that includes it defines, before the include:
//   CHAINDYN_BATCH_LANES   W, the states per lane group (2, 4 or 8)
// and, after it, LaneSinCos(theta, s, c) for its vector width.
#pragma once

#include <cstddef>

namespace chaindyn::detail::batch {

// How exp([A] q) is evaluated (the values of chaindyn::JointMotionKind).
enum FlatMotion : int { kRotX = 0, kRotY = 1, kRotZ = 2, kRot = 3, kScrew = 4, kTrans = 5 };

// One joint and its child body, in plain doubles (filled from the Model by core/batch.cpp).
struct FlatJoint {
  int parent = -1;   // lambda(i), -1 = base
  int depth = 0;     // number of ancestors of body i (i itself when they are bodies 0 .. i-1)
  int kind = kRot;   // FlatMotion
  double scale = 1;  // theta = scale q
  double a = 1;      // kRotX/Y/Z: A = (a e_k, 0), a = sign * scale
  double unit[6] = {};  // A / scale, (omega, v)
  double A[6] = {};     // A_i, (omega, v)
  double MR[9] = {};    // M_{lambda(i),i}: rotation, row-major
  double Mp[3] = {};    //                  translation
  double m = 0;         // G_i: mass
  double h[3] = {};     //      m c
  double Io[9] = {};    //      I_o, row-major
};

// One batch: `count` states, state s in column s of q, qd, qdd (leading dimension ld*), its
// torques into column s of tau.
struct IdBatch {
  int n = 0;
  const FlatJoint* joints = nullptr;
  const double* q = nullptr;
  const double* qd = nullptr;
  const double* qdd = nullptr;
  double* tau = nullptr;
  std::ptrdiff_t ldq = 0, ldqd = 0, ldqdd = 0, ldtau = 0;
  int count = 0;
  double gravity[3] = {};
  int tip_body = -1;    // body that holds the tip frame (-1: the base, F_tip does not enter)
  double f_tip[6] = {}; // [Ad_{T_{n+1,b}}]^T F_tip: the tip wrench in the frame of tip_body
  double* work = nullptr;  // BatchWorkDoubles(n) doubles, 64-byte aligned
  // mass matrix and forward dynamics (MassMatrixLanes, ForwardDynamicsLanes):
  double* out = nullptr;        // column s: M(q_s) column-major (n * n), or qdd_s (n)
  std::ptrdiff_t ldout = 0;
  int singular_state = -1;      // forward dynamics: first state with D_i <= 1e-12 tr(IA_i), else -1
  int singular_joint = -1;      //   its joint
  double singular_D = 0;        //   and D_i
};

// Lanes (doubles) of workspace per body: R(9) p(3) V(6) Vd(6) F(6) q qd qdd tau.
inline constexpr int kIdLaneVectorsPerBody = 34;
inline constexpr int kMaxLanes = 8;
inline constexpr std::size_t IdWorkDoubles(int n) {
  return static_cast<std::size_t>(n) * kIdLaneVectorsPerBody * kMaxLanes;
}
// Lanes per body of the base-frame algorithms (CRBA, ABA): R0(9) p0(3) S(6) Y(13) IA(36)
// pA c oV oA U (30) D u (2); then the CRBA's upper triangle of M, packed: n (n + 1) / 2 lanes.
inline constexpr int kBaseLaneVectorsPerBody = 99;
inline constexpr std::size_t BatchWorkDoubles(int n) {
  const std::size_t un = static_cast<std::size_t>(n);
  return IdWorkDoubles(n) + (un * kBaseLaneVectorsPerBody + un * (un + 1) / 2) * kMaxLanes;
}

void InverseDynamicsBaseline(const IdBatch& b);  // 2 lanes, the build's baseline instructions
void InverseDynamicsAvx2(const IdBatch& b);      // 4 lanes, AVX2 + FMA
void InverseDynamicsAvx512(const IdBatch& b);    // 8 lanes, AVX-512F
// M(q_s) into column s of b.out (CRBA in {0}, as core/mass_matrix.cpp)
void MassMatrixBaseline(const IdBatch& b);
void MassMatrixAvx2(const IdBatch& b);
void MassMatrixAvx512(const IdBatch& b);
// qdd_s into column s of b.out (ABA in {0}, as core/forward_dynamics.cpp); b.qdd holds tau_s;
// sets b.singular_* for the first singular state
void ForwardDynamicsBaseline(IdBatch& b);
void ForwardDynamicsAvx2(IdBatch& b);
void ForwardDynamicsAvx512(IdBatch& b);

// s_k = sin(theta_k), c_k = cos(theta_k) for k = 0 .. 7 (core/sin_cos.hpp), by libmvec
void SinCos8Avx2(const double* theta, double* s, double* c);    // two 4-lane calls
void SinCos8Avx512(const double* theta, double* s, double* c);  // one 8-lane call

}  // namespace chaindyn::detail::batch

#ifdef CHAINDYN_BATCH_LANES
namespace chaindyn::detail::batch {
namespace {

constexpr int W = CHAINDYN_BATCH_LANES;
// One value per state of the group: W doubles in one vector register.
typedef double Lane __attribute__((vector_size(W * sizeof(double))));

void LaneSinCos(Lane theta, Lane& s, Lane& c);  // defined by the including translation unit

inline Lane Splat(double x) { return Lane{} + x; }

struct L3 {
  Lane x, y, z;
};
inline L3 operator+(const L3& a, const L3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline L3 operator-(const L3& a, const L3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline L3 operator*(Lane s, const L3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline L3 operator*(double s, const L3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline L3 Cross(const L3& a, const L3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// h x a for a constant h
inline L3 Cross(const double* h, const L3& a) {
  return {h[1] * a.z - h[2] * a.y, h[2] * a.x - h[0] * a.z, h[0] * a.y - h[1] * a.x};
}
inline L3 Splat3(const double* v) { return {Splat(v[0]), Splat(v[1]), Splat(v[2])}; }
inline Lane& At(L3& a, int k) { return k == 0 ? a.x : k == 1 ? a.y : a.z; }
inline Lane At(const L3& a, int k) { return k == 0 ? a.x : k == 1 ? a.y : a.z; }

// A rotation per lane, row-major: r[3 * row + col].
struct LR {
  Lane r[9];
};
inline L3 Mul(const LR& R, const L3& a) {
  return {R.r[0] * a.x + R.r[1] * a.y + R.r[2] * a.z, R.r[3] * a.x + R.r[4] * a.y + R.r[5] * a.z,
          R.r[6] * a.x + R.r[7] * a.y + R.r[8] * a.z};
}
inline L3 MulT(const LR& R, const L3& a) {
  return {R.r[0] * a.x + R.r[3] * a.y + R.r[6] * a.z, R.r[1] * a.x + R.r[4] * a.y + R.r[7] * a.z,
          R.r[2] * a.x + R.r[5] * a.y + R.r[8] * a.z};
}
// A constant 3x3 (row-major) times a
inline L3 Mul(const double* M, const L3& a) {
  return {M[0] * a.x + M[1] * a.y + M[2] * a.z, M[3] * a.x + M[4] * a.y + M[5] * a.z,
          M[6] * a.x + M[7] * a.y + M[8] * a.z};
}

// Twists and wrenches per lane, angular part first.
struct L6 {
  L3 w, v;
};

// Per-body workspace of one lane group (kIdLaneVectorsPerBody lanes).
struct BodyLanes {
  LR R;  // T_{lambda(i),i} = (R, p)
  L3 p;
  L6 V, Vd, F;
  Lane q, qd, qdd, tau;
};
static_assert(sizeof(BodyLanes) == kIdLaneVectorsPerBody * sizeof(Lane));

// T_{lambda(i),i} = M_{lambda(i),i} exp([A_i] q_i), the joint's structure used (core/joint.hpp).
inline void Placement(const FlatJoint& j, Lane q, LR& R, L3& p) {
  const Lane theta = j.scale * q;
  Lane s, c;
  LaneSinCos(theta, s, c);
  const double* M = j.MR;
  if (j.kind <= kRotZ) {
    // R = M.R Rot_a(sign theta): col a = M.R e_a, col b = c M.R e_b + s' M.R e_d, col d = c M.R e_d - s' M.R e_b
    const int a = j.kind, b = (a + 1) % 3, d = (a + 2) % 3;
    const Lane ss = (j.a < 0 ? -1.0 : 1.0) * s;
    for (int r = 0; r < 3; ++r) {
      R.r[3 * r + a] = Splat(M[3 * r + a]);
      R.r[3 * r + b] = c * M[3 * r + b] + ss * M[3 * r + d];
      R.r[3 * r + d] = c * M[3 * r + d] - ss * M[3 * r + b];
    }
    p = Splat3(j.Mp);
    return;
  }
  if (j.kind == kTrans) {
    // exp([A] q) = (1, v theta):  T = (M.R, M.p + M.R v theta)
    for (int k = 0; k < 9; ++k) R.r[k] = Splat(M[k]);
    const double* v = j.unit + 3;
    p = L3{Splat(j.Mp[0]), Splat(j.Mp[1]), Splat(j.Mp[2])} +
        theta * L3{Splat(M[0] * v[0] + M[1] * v[1] + M[2] * v[2]), Splat(M[3] * v[0] + M[4] * v[1] + M[5] * v[2]),
                   Splat(M[6] * v[0] + M[7] * v[1] + M[8] * v[2])};
    return;
  }
  // Rodrigues (book 3.51): X.R = c I + s [w] + (1 - c) w w^T
  const double* w = j.unit;
  LR X;
  const Lane omc = 1.0 - c;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) X.r[3 * r + k] = omc * (w[r] * w[k]) + (r == k ? c : Lane{});
  X.r[1] -= s * w[2];
  X.r[2] += s * w[1];
  X.r[3] += s * w[2];
  X.r[5] -= s * w[0];
  X.r[6] -= s * w[1];
  X.r[7] += s * w[0];
  L3 Xp{Lane{}, Lane{}, Lane{}};
  if (j.kind == kScrew) {
    // book 3.88: X.p = (I - X.R)(w x v) + w (w . v) theta
    const double* v = j.unit + 3;
    const double wxv[3] = {w[1] * v[2] - w[2] * v[1], w[2] * v[0] - w[0] * v[2], w[0] * v[1] - w[1] * v[0]};
    const L3 W = Splat3(wxv);
    const double wv = w[0] * v[0] + w[1] * v[1] + w[2] * v[2];
    Xp = W - Mul(X, W) + (wv * theta) * Splat3(w);
  }
  // T = M X:  R = M.R X.R,  p = M.R X.p + M.p
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) R.r[3 * r + k] = M[3 * r] * X.r[k] + M[3 * r + 1] * X.r[3 + k] + M[3 * r + 2] * X.r[6 + k];
  p = Mul(M, Xp) + Splat3(j.Mp);
}

// out += A x
inline void AddAxis(const FlatJoint& j, Lane x, L6& out) {
  if (j.kind <= kRotZ) {
    At(out.w, j.kind) += j.a * x;
    return;
  }
  out.w = out.w + x * Splat3(j.A);
  out.v = out.v + x * Splat3(j.A + 3);
}

// A^T F
inline Lane AxisDot(const FlatJoint& j, const L6& F) {
  if (j.kind <= kRotZ) return j.a * At(F.w, j.kind);
  const double* A = j.A;
  return A[0] * F.w.x + A[1] * F.w.y + A[2] * F.w.z + A[3] * F.v.x + A[4] * F.v.y + A[5] * F.v.z;
}

// [ad_V] (A x) = (w x w', w x v' + v x w') with (w', v') = A x
inline L6 AdAxis(const L6& V, const FlatJoint& j, Lane x) {
  if (j.kind <= kRotZ) {
    // u x (a x e_k) for u = w and u = v: the two components of u other than k, permuted
    const int k = j.kind, b = (k + 1) % 3, d = (k + 2) % 3;
    const Lane ax = j.a * x;
    L6 out{{Lane{}, Lane{}, Lane{}}, {Lane{}, Lane{}, Lane{}}};
    At(out.w, b) = ax * At(V.w, d);
    At(out.w, d) = -ax * At(V.w, b);
    At(out.v, b) = ax * At(V.v, d);
    At(out.v, d) = -ax * At(V.v, b);
    return out;
  }
  const L3 wa = x * Splat3(j.A), va = x * Splat3(j.A + 3);
  return {Cross(V.w, wa), Cross(V.w, va) + Cross(V.v, wa)};
}

// [Ad_{T^-1}] V = (R^T w, R^T (v - p x w))
inline L6 AdInv(const LR& R, const L3& p, const L6& V) { return {MulT(R, V.w), MulT(R, V.v - Cross(p, V.w))}; }
// [Ad_{T^-1}]^T F = (R m + p x (R f), R f)
inline L6 AdInvT(const LR& R, const L3& p, const L6& F) {
  const L3 Rf = Mul(R, F.v);
  return {Mul(R, F.w) + Cross(p, Rf), Rf};
}
// G V = (I_o w + h x v, m v - h x w)
inline L6 Inertia(const FlatJoint& j, const L6& V) {
  return {Mul(j.Io, V.w) + Cross(j.h, V.v), j.m * V.v - Cross(j.h, V.w)};
}
// [ad_V]^T F = (-(w x m) - v x f, -(w x f))
inline L6 AdT(const L6& V, const L6& F) {
  return {-1.0 * (Cross(V.w, F.w) + Cross(V.v, F.v)), -1.0 * Cross(V.w, F.v)};
}

// Loads the group's states (columns s0 .. s0 + W - 1; lanes past `count` repeat the last state).
inline void LoadGroup(const IdBatch& b, int s0, BodyLanes* body) {
  for (int l = 0; l < W; ++l) {
    const std::ptrdiff_t s = s0 + l < b.count ? s0 + l : b.count - 1;
    for (int i = 0; i < b.n; ++i) {
      body[i].q[l] = b.q[s * b.ldq + i];
      body[i].qd[l] = b.qd[s * b.ldqd + i];
      body[i].qdd[l] = b.qdd[s * b.ldqdd + i];
    }
  }
}

// Newton-Euler on W states: the recursion of core/inverse_dynamics.cpp, lane-wise.
inline void RneaGroup(const IdBatch& b, BodyLanes* body) {
  const int n = b.n;
  // Vdot_0 = (0, -g)
  const L6 Vd0{{Lane{}, Lane{}, Lane{}}, {Splat(-b.gravity[0]), Splat(-b.gravity[1]), Splat(-b.gravity[2])}};
  const L6 zero{{Lane{}, Lane{}, Lane{}}, {Lane{}, Lane{}, Lane{}}};
  // ---- forward iterations, base to tip --------------------------------------------------
  for (int i = 0; i < n; ++i) {
    const FlatJoint& j = b.joints[i];
    BodyLanes& B = body[i];
    // T_{i-1,i} = M_{i-1,i} exp([A_i] q_i)
    Placement(j, B.q, B.R, B.p);
    // V_i = [Ad_{T_{i,i-1}}] V_{i-1} + A_i qd_i
    L6 V = j.parent < 0 ? zero : AdInv(B.R, B.p, body[j.parent].V);
    AddAxis(j, B.qd, V);
    // Vdot_i = [Ad_{T_{i,i-1}}] Vdot_{i-1} + [ad_{V_i}] A_i qd_i + A_i qdd_i
    L6 Vd = AdInv(B.R, B.p, j.parent < 0 ? Vd0 : body[j.parent].Vd);
    const L6 adVAqd = AdAxis(V, j, B.qd);
    Vd = {Vd.w + adVAqd.w, Vd.v + adVAqd.v};
    AddAxis(j, B.qdd, Vd);
    // rigid-body part of F_i: G_i Vdot_i - [ad_{V_i}]^T G_i V_i
    const L6 GVd = Inertia(j, Vd), adTGV = AdT(V, Inertia(j, V));
    B.F = {GVd.w - adTGV.w, GVd.v - adTGV.v};
    B.V = V;
    B.Vd = Vd;
  }
  // F_{n+1} = F_tip, already carried to the body that holds the tip frame
  if (b.tip_body >= 0) {
    L6& F = body[b.tip_body].F;
    F = {F.w + Splat3(b.f_tip), F.v + Splat3(b.f_tip + 3)};
  }
  // ---- backward iterations, tip to base -------------------------------------------------
  for (int i = n - 1; i >= 0; --i) {
    const FlatJoint& j = b.joints[i];
    BodyLanes& B = body[i];
    // tau_i = F_i^T A_i
    B.tau = AxisDot(j, B.F);
    // F_{i-1} += [Ad_{T_{i,i-1}}]^T F_i
    if (j.parent >= 0) {
      const L6 AdTF = AdInvT(B.R, B.p, B.F);
      L6& Fp = body[j.parent].F;
      Fp = {Fp.w + AdTF.w, Fp.v + AdTF.v};
    }
  }
}

inline void InverseDynamicsLanes(const IdBatch& b) {
  BodyLanes* body = reinterpret_cast<BodyLanes*>(b.work);
  for (int s0 = 0; s0 < b.count; s0 += W) {
    LoadGroup(b, s0, body);
    RneaGroup(b, body);
    const int valid = b.count - s0 < W ? b.count - s0 : W;
    for (int l = 0; l < valid; ++l)
      for (int i = 0; i < b.n; ++i) b.tau[(s0 + l) * b.ldtau + i] = body[i].tau[l];
  }
}

// ---- the base-frame algorithms (CRBA, ABA) on W states: every quantity in {0}, as
//      core/world_frame.hpp, core/mass_matrix.cpp and core/forward_dynamics.cpp ---------------

// A rigid-body inertia per lane: m, h = m c, I_o (full symmetric 3x3, row-major)
struct LInertia {
  Lane m;
  L3 h;
  LR I;
};

// Per-body lanes of the base-frame pass (kBaseLaneVectorsPerBody lanes).
struct BaseLanes {
  LR R0;        // T_{0,i} = (R0, p0)
  L3 p0;
  L6 S;         // S_i = [Ad_{T_{0,i}}] A_i
  LInertia Y;   // G_i^0; the CRBA adds the subtree into it (Yc_i)
  Lane IA[36];  // ABA: articulated inertia, row-major 6 x 6
  L6 pA, c, oV, oA, U;
  Lane D, u;
};
static_assert(sizeof(BaseLanes) == kBaseLaneVectorsPerBody * sizeof(Lane));

inline BaseLanes* BaseOf(const IdBatch& b) {
  return reinterpret_cast<BaseLanes*>(b.work + IdWorkDoubles(b.n));
}

// G V = (I_o w + h x v, m v - h x w) for a lane inertia
inline L6 Apply(const LInertia& Y, const L6& V) {
  return {Mul(Y.I, V.w) + Cross(Y.h, V.v), Y.m * V.v - Cross(Y.h, V.w)};
}
inline Lane Dot(const L6& a, const L6& b) {
  return a.w.x * b.w.x + a.w.y * b.w.y + a.w.z * b.w.z + a.v.x * b.v.x + a.v.y * b.v.y + a.v.z * b.v.z;
}

// Pass shared by both, base to tip, for body i (core/world_frame.hpp):
//   T_{lambda(i),i} = M_{lambda(i),i} exp([A_i] q_i),  T_{0,i} = T_{0,lambda(i)} T_{lambda(i),i}
//   S_i = [Ad_{T_{0,i}}] A_i = (R0 w, p0 x R0 w + R0 v)
//   G_i^0:  y = R0 h,  h' = y + m p0,  I_o' = R0 I_o R0^T - (p0 h'^T + y p0^T) + (p0.h' + y.p0) 1
inline void BaseFrameBody(const IdBatch& b, BodyLanes* body, BaseLanes* base, int i) {
  const FlatJoint& j = b.joints[i];
  BodyLanes& B = body[i];
  BaseLanes& O = base[i];
  Placement(j, B.q, B.R, B.p);
  if (j.parent < 0) {
    O.R0 = B.R;
    O.p0 = B.p;
  } else {
    const LR& P = base[j.parent].R0;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k)
        O.R0.r[3 * r + k] = P.r[3 * r] * B.R.r[k] + P.r[3 * r + 1] * B.R.r[3 + k] + P.r[3 * r + 2] * B.R.r[6 + k];
    O.p0 = Mul(P, B.p) + base[j.parent].p0;
  }
  const LR& R = O.R0;
  const L3& p = O.p0;
  if (j.kind <= kRotZ) {
    const int k = j.kind;
    const L3 w{j.a * R.r[k], j.a * R.r[3 + k], j.a * R.r[6 + k]};
    O.S = {w, Cross(p, w)};
  } else {
    const L3 w = Mul(R, Splat3(j.A)), v = Mul(R, Splat3(j.A + 3));
    O.S = {w, Cross(p, w) + v};
  }
  const L3 y = Mul(R, Splat3(j.h));
  const L3 h = y + j.m * p;
  LR BI;  // R0 I_o
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      BI.r[3 * r + k] = R.r[3 * r] * j.Io[k] + R.r[3 * r + 1] * j.Io[3 + k] + R.r[3 * r + 2] * j.Io[6 + k];
  const Lane diag = p.x * h.x + p.y * h.y + p.z * h.z + y.x * p.x + y.y * p.y + y.z * p.z;
  for (int r = 0; r < 3; ++r)
    for (int k = r; k < 3; ++k) {
      const Lane v = BI.r[3 * r] * R.r[3 * k] + BI.r[3 * r + 1] * R.r[3 * k + 1] + BI.r[3 * r + 2] * R.r[3 * k + 2] -
                     (At(p, r) * At(h, k) + At(y, r) * At(p, k)) + (r == k ? diag : Lane{});
      O.Y.I.r[3 * r + k] = O.Y.I.r[3 * k + r] = v;
    }
  O.Y.m = Splat(j.m);
  O.Y.h = h;
}

// Loads only q (the CRBA reads nothing else).
inline void LoadGroupQ(const IdBatch& b, int s0, BodyLanes* body) {
  for (int l = 0; l < W; ++l) {
    const std::ptrdiff_t s = s0 + l < b.count ? s0 + l : b.count - 1;
    for (int i = 0; i < b.n; ++i) body[i].q[l] = b.q[s * b.ldq + i];
  }
}

// a[r][e] <- a[e][r]: W lanes of W values, transposed (row r = lane vector r) by log2(W) stages
// that each swap the off-diagonal b x b blocks of every 2b x 2b block (b = W/2, ..., 1):
// row x (x / b even) takes its first b of each 2b from itself and the next b from row x + b.
inline void TransposeLanes(Lane* a) {
  typedef long long Index __attribute__((vector_size(W * sizeof(long long))));
  // Lane e of the result: lane m[e] of (X, Y) read as one 2W vector. GCC's __builtin_shuffle
  // takes the mask as a vector; clang (the fuzz build) has no such builtin, so it selects lane
  // by lane, which only the fuzz build's speed sees.
  auto shuffle = [](const Lane& X, const Lane& Y, const Index& m) {
#if defined(__clang__)
    Lane out;
    for (int e = 0; e < W; ++e) out[e] = m[e] < W ? X[m[e]] : Y[m[e] - W];
    return out;
#else
    return __builtin_shuffle(X, Y, m);
#endif
  };
  auto stage = [a, shuffle](int b, Index lo, Index hi) {
    for (int x = 0; x < W; ++x)
      if ((x / b) % 2 == 0) {
        const Lane X = a[x], Y = a[x + b];
        a[x] = shuffle(X, Y, lo);
        a[x + b] = shuffle(X, Y, hi);
      }
  };
#if CHAINDYN_BATCH_LANES == 8
  stage(4, Index{0, 1, 2, 3, 8, 9, 10, 11}, Index{4, 5, 6, 7, 12, 13, 14, 15});
  stage(2, Index{0, 1, 8, 9, 4, 5, 12, 13}, Index{2, 3, 10, 11, 6, 7, 14, 15});
  stage(1, Index{0, 8, 2, 10, 4, 12, 6, 14}, Index{1, 9, 3, 11, 5, 13, 7, 15});
#elif CHAINDYN_BATCH_LANES == 4
  stage(2, Index{0, 1, 4, 5}, Index{2, 3, 6, 7});
  stage(1, Index{0, 4, 2, 6}, Index{1, 5, 3, 7});
#else
  stage(1, Index{0, 2}, Index{1, 3});
#endif
}

// Index of M_ji (j <= i) in the packed upper triangle U: i (i + 1) / 2 + j.
inline std::ptrdiff_t Packed(int j, int i) { return static_cast<std::ptrdiff_t>(i) * (i + 1) / 2 + j; }

// CRBA, tip to base:  F_i = Yc_i S_i,  M_ji = M_ij = S_j^T F_i for j = i and its ancestors,
// Yc_lambda(i) += Yc_i.  Only the upper triangle is kept, packed (U, n (n + 1) / 2 lanes): column
// i is written once, rows 0 .. i contiguous; rows that are not ancestors of i (a branched tree:
// bodies that do not support each other) are zeroed, a serial chain writes every entry.
inline void CrbaGroup(const IdBatch& b, BodyLanes* body, BaseLanes* base, Lane* U) {
  const int n = b.n;
  for (int i = 0; i < n; ++i) BaseFrameBody(b, body, base, i);
  for (int i = n - 1; i >= 0; --i) {
    const BaseLanes& O = base[i];
    const FlatJoint& ji = b.joints[i];
    const L6 F = Apply(O.Y, O.S);
    Lane* col = U + Packed(0, i);
    if (ji.depth != i)
      for (int j = 0; j < i; ++j) col[j] = Lane{};
    col[i] = Dot(O.S, F);
    const int p = ji.parent;
    for (int j = p; j >= 0; j = b.joints[j].parent) col[j] = Dot(base[j].S, F);
    if (p < 0) continue;
    LInertia& Yp = base[p].Y;
    Yp.m += O.Y.m;
    Yp.h = Yp.h + O.Y.h;
    for (int k = 0; k < 9; ++k) Yp.I.r[k] += O.Y.I.r[k];
  }
}

// Copy-out of the group: for each column c of M and each block of W rows r0 .. r0 + W - 1, the
// W lanes M_rc (from U: M_rc for r <= c, the mirror M_cr below the diagonal) are transposed into
// W per-state vectors, each stored whole into column c of its state's M (column-major). The
// last block of a column starts at n - W (it overlaps the one before: the same values again);
// with n < W each state takes the first n values.
inline void CopyOutGroup(const IdBatch& b, const Lane* U, int s0) {
  const int n = b.n;
  const int valid = b.count - s0 < W ? b.count - s0 : W;
  Lane a[W];
  for (int c = 0; c < n; ++c) {
    for (int r0 = 0; r0 < n; r0 += W) {
      const int r1 = n < W ? 0 : r0 + W <= n ? r0 : n - W;
      for (int k = 0; k < W; ++k) {
        const int r = r1 + k < n ? r1 + k : n - 1;
        a[k] = r <= c ? U[Packed(r, c)] : U[Packed(c, r)];
      }
      TransposeLanes(a);
      for (int l = 0; l < valid; ++l) {
        double* dst = b.out + (s0 + l) * b.ldout + static_cast<std::ptrdiff_t>(n) * c + r1;
        if (n >= W) {
          __builtin_memcpy(dst, &a[l], sizeof(Lane));
        } else {
          for (int k = 0; k < n; ++k) dst[k] = a[l][k];
        }
      }
    }
  }
}

inline void MassMatrixLanes(const IdBatch& b) {
  BodyLanes* body = reinterpret_cast<BodyLanes*>(b.work);
  BaseLanes* base = BaseOf(b);
  Lane* U = reinterpret_cast<Lane*>(base + b.n);
  for (int s0 = 0; s0 < b.count; s0 += W) {
    LoadGroupQ(b, s0, body);
    CrbaGroup(b, body, base, U);
    CopyOutGroup(b, U, s0);
  }
}

// 6 x 6 (row-major lanes) times a 6-vector
inline L6 Mul6(const Lane* A, const L6& x) {
  Lane r[6];
  for (int k = 0; k < 6; ++k)
    r[k] = A[6 * k] * x.w.x + A[6 * k + 1] * x.w.y + A[6 * k + 2] * x.w.z + A[6 * k + 3] * x.v.x +
           A[6 * k + 4] * x.v.y + A[6 * k + 5] * x.v.z;
  return {{r[0], r[1], r[2]}, {r[3], r[4], r[5]}};
}
inline Lane Comp(const L6& x, int k) { return k < 3 ? At(x.w, k) : At(x.v, k - 3); }

// ABA pass 1 for body i (after BaseFrameBody): V_i = V_lambda(i) + S_i qd_i,
// c_i = [ad_{V_i}] S_i qd_i, IA_i = G_i^0 (6 x 6: [I_o [h]; [h]^T m 1]), pA_i = -[ad_{V_i}]^T G_i^0 V_i
inline void AbaOutward(const IdBatch& b, BodyLanes* body, BaseLanes* base, int i) {
  BaseLanes& O = base[i];
  const int p = b.joints[i].parent;
  const L6 vJ{body[i].qd * O.S.w, body[i].qd * O.S.v};
  if (p < 0) {
    O.oV = vJ;
    O.c = {{Lane{}, Lane{}, Lane{}}, {Lane{}, Lane{}, Lane{}}};
  } else {
    O.oV = {base[p].oV.w + vJ.w, base[p].oV.v + vJ.v};
    O.c = {Cross(O.oV.w, vJ.w), Cross(O.oV.w, vJ.v) + Cross(O.oV.v, vJ.w)};
  }
  const LInertia& Y = O.Y;
  const Lane z{};
  const Lane H[9] = {z, -Y.h.z, Y.h.y, Y.h.z, z, -Y.h.x, -Y.h.y, Y.h.x, z};  // [h]
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) {
      O.IA[6 * r + k] = Y.I.r[3 * r + k];
      O.IA[6 * r + 3 + k] = H[3 * r + k];
      O.IA[6 * (3 + r) + k] = H[3 * k + r];
      O.IA[6 * (3 + r) + 3 + k] = r == k ? Y.m : z;
    }
  const L6 adT = AdT(O.oV, Apply(Y, O.oV));
  O.pA = {-1.0 * adT.w, -1.0 * adT.v};
}

// ABA pass 2 for body i: U_i = IA_i S_i, D_i = S_i^T U_i, u_i = tau_i - S_i^T pA_i,
// IA_lambda(i) += IA_i - U_i U_i^T / D_i,  pA_lambda(i) += pA_i + (IA_i - U_i U_i^T / D_i) c_i + U_i u_i / D_i
inline void AbaInward(IdBatch& b, BodyLanes* body, BaseLanes* base, int i, int s0) {
  BaseLanes& O = base[i];
  O.U = Mul6(O.IA, O.S);
  O.D = Dot(O.S, O.U);
  const Lane trace = O.IA[0] + O.IA[7] + O.IA[14] + O.IA[21] + O.IA[28] + O.IA[35];
  for (int l = 0; l < W && s0 + l < b.count; ++l)
    if (!(O.D[l] > 1e-12 * trace[l]) && (b.singular_state < 0 || s0 + l < b.singular_state)) {
      b.singular_state = s0 + l;
      b.singular_joint = i;
      b.singular_D = O.D[l];
    }
  O.u = body[i].qdd - Dot(O.S, O.pA);  // body[i].qdd holds tau_i
  const int p = b.joints[i].parent;
  if (p < 0) return;
  Lane* IAp = base[p].IA;
  for (int r = 0; r < 6; ++r) {
    const Lane UrD = Comp(O.U, r) / O.D;
    for (int k = 0; k < 6; ++k) {
      O.IA[6 * r + k] -= UrD * Comp(O.U, k);
      IAp[6 * r + k] += O.IA[6 * r + k];
    }
  }
  const L6 Iac = Mul6(O.IA, O.c);
  const Lane uD = O.u / O.D;
  L6& pAp = base[p].pA;
  pAp.w = pAp.w + (O.pA.w + uD * O.U.w) + Iac.w;
  pAp.v = pAp.v + (O.pA.v + uD * O.U.v) + Iac.v;
}

inline void AbaGroup(IdBatch& b, BodyLanes* body, BaseLanes* base, int s0) {
  const int n = b.n;
  for (int i = 0; i < n; ++i) {
    BaseFrameBody(b, body, base, i);
    AbaOutward(b, body, base, i);
  }
  // F_tip on the tip body: pA_b += [Ad_{T_{0,b}^-1}]^T [Ad_{T_{b,n+1}^-1}]^T F_tip (the second
  // factor is b.f_tip)
  if (b.tip_body >= 0) {
    const BaseLanes& T = base[b.tip_body];
    const L6 F = AdInvT(T.R0, T.p0, L6{Splat3(b.f_tip), Splat3(b.f_tip + 3)});
    L6& pA = base[b.tip_body].pA;
    pA = {pA.w + F.w, pA.v + F.v};
  }
  for (int i = n - 1; i >= 0; --i) AbaInward(b, body, base, i, s0);
  // pass 3: a'_i = Vdot_lambda(i) + c_i (Vdot_base = (0, -g)), qdd_i = (u_i - U_i^T a'_i) / D_i,
  // Vdot_i = a'_i + S_i qdd_i
  const L6 a0{{Lane{}, Lane{}, Lane{}}, {Splat(-b.gravity[0]), Splat(-b.gravity[1]), Splat(-b.gravity[2])}};
  for (int i = 0; i < n; ++i) {
    BaseLanes& O = base[i];
    const int p = b.joints[i].parent;
    const L6& ap = p < 0 ? a0 : base[p].oA;
    const L6 a{ap.w + O.c.w, ap.v + O.c.v};
    const Lane qdd = (O.u - Dot(O.U, a)) / O.D;
    body[i].tau = qdd;
    O.oA = {a.w + qdd * O.S.w, a.v + qdd * O.S.v};
  }
}

// b.qdd holds the torques (loaded as "qdd" lanes); qdd_s goes to b.out (body lanes' tau slot).
inline void ForwardDynamicsLanes(IdBatch& b) {
  BodyLanes* body = reinterpret_cast<BodyLanes*>(b.work);
  BaseLanes* base = BaseOf(b);
  for (int s0 = 0; s0 < b.count; s0 += W) {
    LoadGroup(b, s0, body);
    AbaGroup(b, body, base, s0);
    const int valid = b.count - s0 < W ? b.count - s0 : W;
    for (int l = 0; l < valid; ++l)
      for (int i = 0; i < b.n; ++i) b.out[(s0 + l) * b.ldout + i] = body[i].tau[l];
  }
}

}  // namespace
}  // namespace chaindyn::detail::batch
#endif  // CHAINDYN_BATCH_LANES
