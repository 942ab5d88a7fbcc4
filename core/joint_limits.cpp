#include "core/joint_limits.hpp"

#include <cmath>
#include <cstdio>

namespace chaindyn {

JointLimitMode ParseJointLimitMode(const std::string& name) {
  if (name == "enforce") return JointLimitMode::kEnforce;
  if (name == "ignore") return JointLimitMode::kIgnore;
  throw InvalidArgument("joint_limits", "joint_limits must be \"enforce\" or \"ignore\", got \"" + name + "\"");
}

const char* JointLimitModeName(JointLimitMode mode) {
  return mode == JointLimitMode::kEnforce ? "enforce" : "ignore";
}

std::vector<LimitViolation> JointsOutsideLimits(const Model& model, VecIn q) {
  std::vector<LimitViolation> out;
  for (int i = 0; i < model.dof() && i < q.size(); ++i) {
    const JointLimits& l = model.joints[i].limits;
    if ((HasLowerLimit(l) && q[i] < l.lower) || (HasUpperLimit(l) && q[i] > l.upper))
      out.push_back({i, q[i], l.lower, l.upper});
  }
  return out;
}

std::string DescribeViolation(const Model& model, const LimitViolation& v) {
  const bool prismatic = model.joints[v.joint].type == JointType::kPrismatic;
  char text[160];
  std::snprintf(text, sizeof text, " is at q = %.9g %s, outside its limits [%.9g, %.9g]", v.value,
                prismatic ? "m" : "rad", v.lower, v.upper);
  return "joint '" + model.joints[v.joint].name + "' (index " + std::to_string(v.joint) + ")" + text;
}

JointStopWorkspace::JointStopWorkspace(int n)
    : joint(n, -1), s(n), Minv(n, n), A(n, n), b(n), lambda(n), w(n), e(n), x(n), L(n, n), basis(n, 0), rows(n, 0), llt(n) {}

int ClampToLimits(const Model& model, Eigen::Ref<VectorXd> q, JointStopWorkspace& ws) {
  ws.m = 0;
  for (int i = 0; i < model.dof(); ++i) {
    const JointLimits& l = model.joints[i].limits;
    double sign = 0;
    if (HasLowerLimit(l) && q[i] < l.lower) {
      q[i] = l.lower;  // constraint q_i - lower >= 0: s = +1
      sign = 1;
    } else if (HasUpperLimit(l) && q[i] > l.upper) {
      q[i] = l.upper;  // constraint upper - q_i >= 0: s = -1
      sign = -1;
    }
    if (sign != 0) {
      ws.joint[ws.m] = i;
      ws.s[ws.m] = sign;
      ++ws.m;
    }
  }
  return ws.m;
}

namespace {

// Solves A_BB x_B = -b_B for the basic rows B (basis[r] = 1) by a Cholesky factorisation of
// the principal block; x = 0 off B. Returns false if the block is not positive definite.
bool SolvePrincipal(JointStopWorkspace& ws) {
  const int m = ws.m;
  std::vector<int>& rows = ws.rows;  // the block's rows, in order
  int k = 0;
  for (int r = 0; r < m; ++r)
    if (ws.basis[r]) rows[k++] = r;
  // L L^T = A_BB
  for (int j = 0; j < k; ++j) {
    double d = ws.A(rows[j], rows[j]);
    for (int p = 0; p < j; ++p) d -= ws.L(j, p) * ws.L(j, p);
    if (!(d > 0)) return false;
    ws.L(j, j) = std::sqrt(d);
    for (int i = j + 1; i < k; ++i) {
      double v = ws.A(rows[i], rows[j]);
      for (int p = 0; p < j; ++p) v -= ws.L(i, p) * ws.L(j, p);
      ws.L(i, j) = v / ws.L(j, j);
    }
  }
  // L y = -b_B, then L^T x_B = y
  for (int i = 0; i < k; ++i) {
    double v = -ws.b[rows[i]];
    for (int p = 0; p < i; ++p) v -= ws.L(i, p) * ws.x[p];
    ws.x[i] = v / ws.L(i, i);
  }
  for (int i = k - 1; i >= 0; --i) {
    double v = ws.x[i];
    for (int p = i + 1; p < k; ++p) v -= ws.L(p, i) * ws.x[p];
    ws.x[i] = v / ws.L(i, i);
  }
  for (int r = 0; r < m; ++r) ws.lambda[r] = 0;
  for (int i = 0; i < k; ++i) ws.lambda[rows[i]] = ws.x[i];
  return true;
}

}  // namespace

bool SolveLcp(JointStopWorkspace& ws) {
  const int m = ws.m;
  double scale = 0;
  for (int r = 0; r < m; ++r) {
    ws.basis[r] = 0;
    scale = std::max(scale, std::abs(ws.b[r]));
  }
  const double tol = 1e-13 * scale;
  for (int pivot = 0; pivot < 1000; ++pivot) {
    // lambda_B = -A_BB^-1 b_B, lambda = 0 elsewhere;  w = A lambda + b
    if (!SolvePrincipal(ws)) break;
    int enter = -1;
    for (int r = 0; r < m && enter < 0; ++r) {
      double w = ws.b[r];
      for (int c = 0; c < m; ++c) w += ws.A(r, c) * ws.lambda[c];
      ws.w[r] = w;
      // least index whose complementary variable is infeasible: lambda_r < 0 (basic) or w_r < 0
      if ((ws.basis[r] && ws.lambda[r] < -tol) || (!ws.basis[r] && w < -tol)) enter = r;
    }
    if (enter < 0) {
      for (int r = 0; r < m; ++r) ws.lambda[r] = std::max(0.0, ws.lambda[r]);
      return true;
    }
    ws.basis[enter] = !ws.basis[enter];
  }
  for (int r = 0; r < m; ++r) ws.lambda[r] = std::max(0.0, ws.lambda[r]);
  return false;
}

void StopImpulse(MatIn M, Eigen::Ref<VectorXd> qd, double restitution, JointStopWorkspace& ws) {
  const int m = ws.m;
  if (m == 0) return;
  ws.llt.compute(M);
  if (ws.llt.info() != Eigen::Success)
    throw NumericalError("joint stop: the mass matrix is not positive definite");
  // column r of M^-1 J_c^T (without s_r): M^-1 e_{joint[r]}
  for (int r = 0; r < m; ++r) {
    ws.e.setZero();
    ws.e[ws.joint[r]] = 1;
    ws.x = ws.llt.solve(ws.e);
    ws.Minv.col(r) = ws.x;
  }
  // A_rc = s_r s_c (M^-1)_{joint[r], joint[c]},  b_r = s_r qd_{joint[r]}
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c) ws.A(r, c) = ws.s[r] * ws.s[c] * ws.Minv(ws.joint[r], c);
    ws.b[r] = ws.s[r] * qd[ws.joint[r]];
  }
  SolveLcp(ws);
  // qd+ = qd- + (1 + e) M^-1 J_c^T lambda
  for (int r = 0; r < m; ++r) qd += ((1 + restitution) * ws.s[r] * ws.lambda[r]) * ws.Minv.col(r);
}

}  // namespace chaindyn
