#include "core/time_optimal.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/batch.hpp"

namespace chaindyn {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// sdot^2 is capped here (sdot = 1e6 / s): a stage where nothing bounds the speed (the path stands
// still in every joint there) keeps finite numbers.
constexpr double kXCap = 1e12;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// One interval of x = sdot^2, possibly empty (lo > hi).
struct Interval {
  double lo = 0, hi = kXCap;
  bool Empty() const { return lo > hi; }
};

// Stage i's constraints, as bounds on u that are affine in x: u <= p + q x (upper) and
// u >= p + q x (lower), plus bounds on x alone.
struct StageBounds {
  std::vector<double> up_p, up_q, lo_p, lo_q;  // affine bounds on u
  std::vector<int> up_label;                   // joint * 2 + (0: tau_max, 1: tau_min) of an upper bound
  Interval x;                                  // bounds on x alone (velocity limit, joints with m_j = 0)
};

// The constant part of stage i (torque limits and the velocity limit), built once per stage.
void BuildStage(const double* m, const double* c, const double* g, const VectorXd& tau_min, const VectorXd& tau_max,
                double x_velocity, double m_zero, StageBounds& b) {
  const int n = static_cast<int>(tau_max.size());
  b.up_p.clear();
  b.up_q.clear();
  b.lo_p.clear();
  b.lo_q.clear();
  b.up_label.clear();
  b.x = Interval{0.0, std::min(kXCap, x_velocity)};
  for (int j = 0; j < n; ++j) {
    // tau_min_j - g_j <= m_j u + c_j x <= tau_max_j - g_j
    const double hi = tau_max[j] - g[j], lo = tau_min[j] - g[j];
    if (std::abs(m[j]) <= m_zero) {
      // u has no effect on joint j: lo <= c_j x <= hi bounds x alone
      if (c[j] > 0) {
        if (std::isfinite(hi)) b.x.hi = std::min(b.x.hi, hi / c[j]);
        if (std::isfinite(lo)) b.x.lo = std::max(b.x.lo, lo / c[j]);
      } else if (c[j] < 0) {
        if (std::isfinite(lo)) b.x.hi = std::min(b.x.hi, lo / c[j]);
        if (std::isfinite(hi)) b.x.lo = std::max(b.x.lo, hi / c[j]);
      } else if (lo > 0 || hi < 0) {
        b.x = Interval{1, 0};  // gravity alone beyond the limit and nothing to counter it
      }
      continue;
    }
    // u <= (hi - c x) / m and u >= (lo - c x) / m for m > 0; swapped for m < 0
    const double inv = 1 / m[j];
    const double top = m[j] > 0 ? hi : lo, bottom = m[j] > 0 ? lo : hi;
    if (std::isfinite(top)) {
      b.up_p.push_back(top * inv);
      b.up_q.push_back(-c[j] * inv);
      b.up_label.push_back(2 * j + (m[j] > 0 ? 0 : 1));
    }
    if (std::isfinite(bottom)) {
      b.lo_p.push_back(bottom * inv);
      b.lo_q.push_back(-c[j] * inv);
    }
  }
}

// Shrinks `x` to the x for which max over the lower bounds <= min over the upper bounds: every
// pair (upper k, lower l) gives (p_k - p_l) + (q_k - q_l) x >= 0 (Fourier-Motzkin elimination of u).
// The next stage adds u <= (nhi - x) / (2 Delta) and u >= (nlo - x) / (2 Delta).
Interval Controllable(const StageBounds& b, double nlo, double nhi, double two_delta) {
  Interval x = b.x;
  if (x.Empty()) return x;
  const double inv = 1 / two_delta;
  auto pair = [&](double pu, double qu, double pl, double ql) {
    const double c0 = pu - pl, c1 = qu - ql;
    if (c1 > 0) {
      x.lo = std::max(x.lo, -c0 / c1);
    } else if (c1 < 0) {
      x.hi = std::min(x.hi, c0 / -c1);
    } else if (c0 < -1e-12 * (std::abs(pu) + std::abs(pl))) {
      x = Interval{1, 0};
    }
  };
  const size_t nu = b.up_p.size(), nl = b.lo_p.size();
  for (size_t k = 0; k < nu; ++k) {
    for (size_t l = 0; l < nl; ++l) pair(b.up_p[k], b.up_q[k], b.lo_p[l], b.lo_q[l]);
    pair(b.up_p[k], b.up_q[k], nlo * inv, -inv);  // joint upper bound against reaching nlo
  }
  for (size_t l = 0; l < nl; ++l) pair(nhi * inv, -inv, b.lo_p[l], b.lo_q[l]);  // reaching at most nhi
  pair(nhi * inv, -inv, nlo * inv, -inv);                                       // nhi >= nlo
  // rounding: an interval empty by a relative 1e-9 is the single point
  if (x.Empty() && x.lo - x.hi <= 1e-9 * std::max(1.0, std::abs(x.hi))) x.lo = x.hi;
  return x;
}

// The largest u at x with x + 2 Delta u <= nhi; `label` gets the binding bound (-1: the next set).
double MaxAcceleration(const StageBounds& b, double x, double nhi, double two_delta, int& label) {
  double u = (nhi - x) / two_delta;
  label = -1;
  for (size_t k = 0; k < b.up_p.size(); ++k) {
    const double v = b.up_p[k] + b.up_q[k] * x;
    if (v < u) {
      u = v;
      label = b.up_label[k];
    }
  }
  return u;
}

// The joint most loaded by gravity at stage i (g_j / limit), for the messages.
int MostLoaded(const double* g, const VectorXd& tau_min, const VectorXd& tau_max) {
  int best = 0;
  double ratio = -kInf;
  for (int j = 0; j < tau_max.size(); ++j) {
    const double r = g[j] >= 0 ? g[j] / tau_max[j] : g[j] / tau_min[j];
    if (r > ratio) {
      ratio = r;
      best = j;
    }
  }
  return best;
}

void CheckLimitVector(const VectorXd& v, int n, const char* name, bool positive, bool allow_empty) {
  if (allow_empty && v.size() == 0) return;
  if (v.size() != n)
    throw InvalidArgument(name, std::string(name) + " has " + std::to_string(v.size()) + " entries, the robot has " +
                                    std::to_string(n) + " joints");
  for (int j = 0; j < n; ++j) {
    const bool ok = positive ? v[j] > 0 : v[j] < 0;  // false for NaN
    if (!ok)
      throw InvalidArgument(name, std::string(name) + "[" + std::to_string(j) + "] = " + Num(v[j]) + " must be " +
                                      (positive ? "> 0" : "< 0"));
  }
}

}  // namespace

const char* TimeOptimalMethod() { return "reachability analysis (TOPP-RA)"; }

StraightJointPath::StraightJointPath(VecIn start, VecIn end) : start_(start), end_(end) {
  if (start.size() != end.size())
    throw InvalidArgument(
        "end", "end has " + std::to_string(end.size()) + " entries, start has " + std::to_string(start.size()));
  if (!start.allFinite()) throw InvalidArgument("start", "start is not finite");
  if (!end.allFinite()) throw InvalidArgument("end", "end is not finite");
}

void StraightJointPath::Evaluate(double s, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> dq,
                                 Eigen::Ref<VectorXd> ddq) const {
  s = std::clamp(s, 0.0, 1.0);
  // theta = start + s (end - start), theta' = end - start, theta'' = 0
  dq = end_ - start_;
  q = start_ + s * dq;
  ddq.setZero();
}

CubicSplinePath::CubicSplinePath(MatIn waypoints)
    : CubicSplinePath(waypoints, VectorXd::LinSpaced(std::max<Eigen::Index>(waypoints.rows(), 2), 0.0, 1.0)) {}

CubicSplinePath::CubicSplinePath(MatIn waypoints, VecIn knots) : knots_(knots), y_(waypoints) {
  const Eigen::Index K = waypoints.rows(), n = waypoints.cols();
  if (K < 2) throw InvalidArgument("waypoints", "a path needs at least 2 waypoints, got " + std::to_string(K));
  if (n < 1) throw InvalidArgument("waypoints", "the waypoints have no joints");
  for (Eigen::Index k = 0; k < K; ++k)
    if (!waypoints.row(k).allFinite())
      throw InvalidArgument("waypoints", "waypoint " + std::to_string(k) + " is not finite");
  if (knots.size() != K)
    throw InvalidArgument("knots", "knots has " + std::to_string(knots.size()) + " entries, there are " +
                                       std::to_string(K) + " waypoints");
  if (!(knots[0] == 0) || !(knots[K - 1] == 1)) throw InvalidArgument("knots", "knots must run from 0 to 1");
  for (Eigen::Index k = 1; k < K; ++k)
    if (!(knots[k] > knots[k - 1])) throw InvalidArgument("knots", "knots must be strictly increasing");
  // Natural spline: M_0 = M_{K-1} = 0 and for k = 1..K-2 (h_k = s_{k+1} - s_k)
  //   h_{k-1} M_{k-1} + 2 (h_{k-1} + h_k) M_k + h_k M_{k+1} = 6 ((y_{k+1} - y_k) / h_k - (y_k - y_{k-1}) / h_{k-1})
  // solved by the Thomas algorithm (diagonally dominant), all joints at once.
  ydd_ = MatrixXd::Zero(K, n);
  if (K > 2) {
    const Eigen::Index m = K - 2;
    VectorXd diag(m), upper(m);
    MatrixXd rhs(m, n);
    for (Eigen::Index r = 0; r < m; ++r) {
      const Eigen::Index k = r + 1;
      const double h0 = knots[k] - knots[k - 1], h1 = knots[k + 1] - knots[k];
      diag[r] = 2 * (h0 + h1);
      upper[r] = h1;
      rhs.row(r) = 6 * ((y_.row(k + 1) - y_.row(k)) / h1 - (y_.row(k) - y_.row(k - 1)) / h0);
    }
    // forward elimination: the sub-diagonal entry of row r is h_{r} (= knots[r+1] - knots[r])
    for (Eigen::Index r = 1; r < m; ++r) {
      const double lower = knots[r + 1] - knots[r];
      const double w = lower / diag[r - 1];
      diag[r] -= w * upper[r - 1];
      rhs.row(r) -= w * rhs.row(r - 1);
    }
    // back substitution
    ydd_.row(m) = rhs.row(m - 1) / diag[m - 1];
    for (Eigen::Index r = m - 2; r >= 0; --r) ydd_.row(r + 1) = (rhs.row(r) - upper[r] * ydd_.row(r + 2)) / diag[r];
  }
}

void CubicSplinePath::Evaluate(double s, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> dq,
                               Eigen::Ref<VectorXd> ddq) const {
  s = std::clamp(s, 0.0, 1.0);
  const Eigen::Index K = y_.rows();
  // the interval [s_k, s_{k+1}] holding s (the last one for s = 1)
  const double* begin = knots_.data();
  Eigen::Index k = std::upper_bound(begin, begin + K, s) - begin - 1;
  k = std::clamp<Eigen::Index>(k, 0, K - 2);
  const double h = knots_[k + 1] - knots_[k];
  const double B = (s - knots_[k]) / h, A = 1 - B;
  for (Eigen::Index j = 0; j < y_.cols(); ++j) {
    const double y0 = y_(k, j), y1 = y_(k + 1, j), M0 = ydd_(k, j), M1 = ydd_(k + 1, j);
    // theta  = A y0 + B y1 + ((A^3 - A) M0 + (B^3 - B) M1) h^2 / 6
    // theta' = (y1 - y0) / h - (3 A^2 - 1) h M0 / 6 + (3 B^2 - 1) h M1 / 6
    // theta'' = A M0 + B M1
    q[j] = A * y0 + B * y1 + ((A * A * A - A) * M0 + (B * B * B - B) * M1) * h * h / 6;
    dq[j] = (y1 - y0) / h - (3 * A * A - 1) * h * M0 / 6 + (3 * B * B - 1) * h * M1 / 6;
    ddq[j] = A * M0 + B * M1;
  }
}

TimeOptimalResult TimeOptimalScaling(const Model& model, const JointPath& path, const TimeOptimalOptions& options) {
  const int n = model.dof();
  if (path.dof() != n)
    throw InvalidArgument("path",
                          "the path has " + std::to_string(path.dof()) + " joints, the robot has " + std::to_string(n));
  if (options.grid < 3 || options.grid > 1000000)
    throw InvalidArgument("grid", "grid must be between 3 and 1000000, got " + std::to_string(options.grid));
  if (!options.gravity.allFinite()) throw InvalidArgument("gravity", "gravity is not finite");
  CheckLimitVector(options.tau_max, n, "tau_max", true, false);
  CheckLimitVector(options.tau_min, n, "tau_min", false, true);
  CheckLimitVector(options.qd_max, n, "qd_max", true, true);
  const VectorXd tau_max = options.tau_max;
  const VectorXd tau_min = options.tau_min.size() ? options.tau_min : VectorXd(-options.tau_max);

  const int G = options.grid, N = G - 1;  // grid points 0..N, stages 0..N-1
  const double delta = 1.0 / N, two_delta = 2 * delta;
  TimeOptimalResult r;
  r.s.resize(G);
  for (int i = 0; i < G; ++i) r.s[i] = i == N ? 1.0 : i * delta;

  // theta, theta', theta'' at the grid points (columns)
  MatrixXd th(n, G), d1(n, G), d2(n, G);
  for (int i = 0; i < G; ++i) path.Evaluate(r.s[i], th.col(i), d1.col(i), d2.col(i));
  if (!th.allFinite() || !d1.allFinite() || !d2.allFinite()) throw InvalidArgument("path", "the path is not finite");
  const double dmax = d1.cwiseAbs().maxCoeff();
  if (!(dmax > 0)) throw InvalidArgument("path", "the path does not move (theta'(s) = 0 everywhere)");
  if (options.joint_limits) {
    for (int i = 0; i < G; ++i) {
      for (int j = 0; j < n; ++j) {
        const JointLimits& lim = model.joints[j].limits;
        const double v = th(j, i), tol = 1e-9 * std::max(1.0, std::abs(v));
        if (v < lim.lower - tol || v > lim.upper + tol)
          throw PathInfeasible(r.s[i], j, true,
                               "the path leaves the position limits of joint '" + model.joints[j].name + "' (index " +
                                   std::to_string(j) + ") at s = " + Num(r.s[i]) + ": q = " + Num(v) + ", limits [" +
                                   Num(lim.lower) + ", " + Num(lim.upper) + "]");
      }
    }
  }

  // m(s) = ID(theta, 0, theta') and c(s) = ID(theta, theta', theta'') without gravity;
  // g(s) = ID(theta, 0, 0) with it (the velocity term of ID is quadratic in qd).
  MatrixXd m(n, G), c(n, G), g(n, G);
  {
    BatchData bd(model);
    const MatrixXd zero = MatrixXd::Zero(n, G);
    Loads none = Loads::NoGravity();
    Loads grav;
    grav.gravity = options.gravity;
    InverseDynamicsBatch(model, bd, th, zero, d1, none, m);
    InverseDynamicsBatch(model, bd, th, d1, d2, none, c);
    InverseDynamicsBatch(model, bd, th, zero, zero, grav, g);
  }
  const double m_zero = 1e-12 * std::max(m.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());

  // x at the velocity limit: min_j (qd_max_j / |theta'_j|)^2
  std::vector<double> x_velocity(G, kInf);
  if (options.qd_max.size()) {
    for (int i = 0; i < G; ++i)
      for (int j = 0; j < n; ++j)
        if (d1(j, i) != 0) x_velocity[i] = std::min(x_velocity[i], std::pow(options.qd_max[j] / d1(j, i), 2));
  }

  auto infeasible = [&](int stage, const std::string& why) -> PathInfeasible {
    // the first s where gravity alone (at rest, u = 0) is beyond a limit, else the stage that failed
    for (int i = 0; i < G; ++i) {
      for (int j = 0; j < n; ++j) {
        if (g(j, i) > tau_max[j] || g(j, i) < tau_min[j])
          return PathInfeasible(r.s[i], j, false,
                                "no time scaling keeps the torques inside their limits: at s = " + Num(r.s[i]) +
                                    " gravity alone needs " + Num(g(j, i)) + " at joint '" + model.joints[j].name +
                                    "' (index " + std::to_string(j) + "), its limits are [" + Num(tau_min[j]) + ", " +
                                    Num(tau_max[j]) + "]");
      }
    }
    const int j = MostLoaded(g.col(stage).data(), tau_min, tau_max);
    return PathInfeasible(r.s[stage], j, false,
                          "no time scaling keeps the torques inside their limits: " + why +
                              " at s = " + Num(r.s[stage]) + " (the joint most loaded by gravity there: '" +
                              model.joints[j].name + "', index " + std::to_string(j) + ")");
  };

  // Stage i's bounds. The last stage's u is also the acceleration of the last sample (x_N = 0):
  // it must keep tau_min - g_N <= m_N u <= tau_max - g_N as well.
  StageBounds b, end;
  BuildStage(m.col(N).data(), c.col(N).data(), g.col(N).data(), tau_min, tau_max, kInf, m_zero, end);
  auto stage = [&](int i) {
    BuildStage(m.col(i).data(), c.col(i).data(), g.col(i).data(), tau_min, tau_max, x_velocity[i], m_zero, b);
    if (i != N - 1) return;
    if (end.x.lo > 0) b.x = Interval{1, 0};  // at rest at the end, u cannot help a joint with m_j = 0
    for (size_t k = 0; k < end.up_p.size(); ++k) {
      b.up_p.push_back(end.up_p[k]);  // at x_N = 0 the bound is the constant p
      b.up_q.push_back(0);
      b.up_label.push_back(end.up_label[k]);
    }
    for (size_t k = 0; k < end.lo_p.size(); ++k) {
      b.lo_p.push_back(end.lo_p[k]);
      b.lo_q.push_back(0);
    }
  };

  // backward pass: K_N = {0}, K_i from K_{i+1}
  std::vector<Interval> K(G);
  K[N] = Interval{0, 0};
  for (int i = N - 1; i >= 0; --i) {
    stage(i);
    K[i] = Controllable(b, K[i + 1].lo, K[i + 1].hi, two_delta);
    if (K[i].Empty()) throw infeasible(i, "the path cannot be brought to rest at its end from here");
  }
  if (K[0].lo > 0) throw infeasible(0, "the path cannot start from rest");

  // forward pass: x_0 = 0, the largest u_i keeping x_{i+1} in K_{i+1}
  std::vector<double> x(G), u(G);
  std::vector<int> label(N);
  x[0] = 0;
  for (int i = 0; i < N; ++i) {
    stage(i);
    u[i] = MaxAcceleration(b, x[i], K[i + 1].hi, two_delta, label[i]);
    // x_{i+1} = x_i + 2 Delta u_i, kept inside K_{i+1} against rounding
    x[i + 1] = std::clamp(x[i] + two_delta * u[i], K[i + 1].lo, K[i + 1].hi);
    if (i + 1 == N) x[i + 1] = 0;
    u[i] = (x[i + 1] - x[i]) / two_delta;
  }
  u[N] = u[N - 1];

  // t_{i+1} - t_i = 2 Delta / (sdot_i + sdot_{i+1})
  r.t.resize(G);
  r.sdot.resize(G);
  r.sddot.resize(G);
  for (int i = 0; i < G; ++i) {
    r.sdot[i] = std::sqrt(std::max(0.0, x[i]));
    r.sddot[i] = u[i];
  }
  r.t[0] = 0;
  for (int i = 0; i < N; ++i) {
    const double v = r.sdot[i] + r.sdot[i + 1];
    if (!(v > 0))
      throw infeasible(i,
                       "the speed along the path must be zero on a whole grid interval (the path cannot be "
                       "traversed)");
    r.t[i + 1] = r.t[i] + two_delta / v;
  }
  r.duration = r.t[N];

  // samples: qd = theta' sdot, qdd = theta' sddot + theta'' sdot^2, tau = m sddot + c sdot^2 + g
  r.q = th.transpose();
  r.qd.resize(G, n);
  r.qdd.resize(G, n);
  r.tau.resize(G, n);
  for (int i = 0; i < G; ++i) {
    r.qd.row(i) = (d1.col(i) * r.sdot[i]).transpose();
    r.qdd.row(i) = (d1.col(i) * u[i] + d2.col(i) * x[i]).transpose();
    r.tau.row(i) = (m.col(i) * u[i] + c.col(i) * x[i] + g.col(i)).transpose();
  }
  for (int i = 1; i < N; ++i)
    if (label[i] != label[i - 1]) r.switches.push_back(r.s[i]);
  return r;
}

}  // namespace chaindyn
