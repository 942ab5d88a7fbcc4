#include "core/contact.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace chaindyn {

void CheckContactSettings(const ContactSettings& s) {
  auto bad = [](const std::string& what) { throw InvalidArgument("contact", what); };
  if (!(s.friction >= 0 && std::isfinite(s.friction))) bad("contact friction must be a finite number >= 0");
  if (!(s.restitution >= 0 && s.restitution <= 1)) bad("contact restitution must be in [0, 1]");
  if (!(s.margin >= 0 && std::isfinite(s.margin))) bad("contact margin must be >= 0");
  if (!(s.slop >= 0 && std::isfinite(s.slop))) bad("contact slop must be >= 0");
  if (!(s.baumgarte >= 0 && s.baumgarte <= 1)) bad("contact baumgarte must be in [0, 1]");
  if (s.max_iterations < 1) bad("contact max_iterations must be >= 1");
  if (!(s.tolerance > 0)) bad("contact tolerance must be > 0");
  if (!(s.fail_penetration > 0)) bad("contact fail_penetration must be > 0");
}

namespace {

// A contact point closer than this (m) touches (ContactStep::forces).
constexpr double kTouching = 1e-5;

// Two unit tangents completing the normal n to a right-handed frame (n, t1, t2).
void Tangents(const Vector3d& n, Vector3d& t1, Vector3d& t2) {
  const Vector3d a = std::abs(n.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  t1 = n.cross(a).normalized();
  t2 = n.cross(t1);
}

// Adds s * (the 3 x n Jacobian of body b's velocity at the point p in {s}, in the frame rows E)
// to the rows J: for every joint j from b down to the root, with S_j = (w_j, v_j) =
// [Ad_{T_{0,j}}] A_j, the point moves at  w_j x p + v_j  per unit qd_j.
void AddPointJacobian(const Model& model, const Data& data, int b, const Vector3d& p, const Eigen::Matrix3d& E,
                      double s, Eigen::Ref<MatrixXd> J) {
  for (int j = b; j >= 0; j = model.parent[j]) {
    const Vector6d S = data.oMi[j].Ad(model.joints[j].A);
    const Vector3d vp = S.head<3>().cross(p) + S.tail<3>();
    J.col(j) += s * (E * vp);
  }
}

// argmin over |x| <= cap of 1/2 x^T A x + b^T x (A: 2 x 2 symmetric positive semi-definite):
// the unconstrained minimiser if it lies inside; else x(nu) = -(A + nu I)^-1 b on the circle,
// |x(nu)| = cap solved for nu >= 0 by Newton on 1/|x(nu)| - 1/cap (nearly linear in nu).
// This is the maximal-dissipation friction of the block: it opposes the slip in W's metric,
// which a Euclidean projection of the unconstrained minimiser does not.
Eigen::Vector2d DiscMinimiser(const Eigen::Matrix2d& A, const Eigen::Vector2d& b, double cap) {
  if (!(cap > 0)) return Eigen::Vector2d::Zero();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(A);
  const Eigen::Vector2d a = es.eigenvalues().cwiseMax(0.0), bp = es.eigenvectors().transpose() * b;
  auto x_of = [&](double nu) {
    Eigen::Vector2d x;
    for (int i = 0; i < 2; ++i) x[i] = (a[i] + nu) > 0 ? -bp[i] / (a[i] + nu) : 0.0;
    return x;
  };
  if (a.minCoeff() > 1e-14 * std::max(a.maxCoeff(), 1e-300)) {
    const Eigen::Vector2d x0 = x_of(0);
    if (x0.norm() <= cap) return es.eigenvectors() * x0;
  }
  // |x(nu)| decreases from |x(0+)| (possibly infinite) to 0: Newton on g(nu) = 1/|x| - 1/cap
  double nu = std::max(0.0, bp.norm() / cap - a.minCoeff());  // |x(nu)| <= cap here
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d x = x_of(nu);
    const double n = x.norm();
    if (!(n > 0)) break;
    // d|x|/dnu = -sum x_i^2 / (a_i + nu) / |x|
    double dn = 0;
    for (int i = 0; i < 2; ++i) dn -= x[i] * x[i] / (a[i] + nu);
    dn /= n;
    const double g = 1 / n - 1 / cap, dg = -dn / (n * n);
    const double step = g / dg;
    nu = std::max(0.0, nu - step);
    if (std::abs(step) <= 1e-14 * (1 + nu)) break;
  }
  Eigen::Vector2d x = x_of(nu);
  const double n = x.norm();
  if (n > cap) x *= cap / n;
  return es.eigenvectors() * x;
}

// Projected Gauss-Seidel on  lambda in the cones,  u = u_free + W lambda,  u_n >= target.
// Returns the number of sweeps; `converged` says whether the last one changed lambda by less
// than tolerance * max |lambda|.
int Pgs(const MatrixXd& W, const VectorXd& u_free, const VectorXd& target, double mu, const ContactSettings& s,
        VectorXd& lambda, bool& converged) {
  const int m = static_cast<int>(target.size());
  VectorXd u = u_free + W * lambda;
  converged = false;
  int it = 0;
  for (; it < s.max_iterations; ++it) {
    double change = 0, size = 0;
    for (int c = 0; c < m; ++c) {
      const int r = 3 * c;
      const double Wnn = W(r, r);
      if (!(Wnn > 0)) continue;
      // normal: lambda_n <- max(0, lambda_n + (target - u_n) / W_nn)
      const double ln = std::max(0.0, lambda[r] + (target[c] - u[r]) / Wnn);
      double d = ln - lambda[r];
      if (d != 0) {
        u.noalias() += W.col(r) * d;
        lambda[r] = ln;
      }
      change = std::max(change, std::abs(d));
      // friction: the 2 x 2 block's minimiser over the disc |lambda_t| <= mu lambda_n
      const Eigen::Vector2d lt =
          DiscMinimiser(W.block<2, 2>(r + 1, r + 1),
                        u.segment<2>(r + 1) - W.block<2, 2>(r + 1, r + 1) * lambda.segment<2>(r + 1), mu * ln);
      const Eigen::Vector2d dl = lt - lambda.segment<2>(r + 1);
      if (dl.squaredNorm() > 0) {
        u.noalias() += W.middleCols<2>(r + 1) * dl;
        lambda.segment<2>(r + 1) = lt;
      }
      change = std::max(change, dl.cwiseAbs().maxCoeff());
      size = std::max(size, std::max(ln, lt.norm()));
    }
    if (change <= s.tolerance * size || size == 0) {
      converged = true;
      ++it;
      break;
    }
  }
  return it;
}

// The impulses' change of kinetic energy at fixed q: K(v+) - K(v_free) = lambda . u_free + 1/2 lambda . W lambda.
double KineticChange(const MatrixXd& W, const VectorXd& u_free, const VectorXd& lambda) {
  return lambda.dot(u_free) + 0.5 * lambda.dot(W * lambda);
}

}  // namespace

bool SolveContactStep(const Model& model, Data& data, const MatrixXd& Mq, VecIn qd_k, VecIn v_free, double dt,
                      const Vector3d& gravity, const ContactSettings& s, ContactStep& step) {
  const int n = model.dof();
  step.points.clear();
  step.forces.clear();
  step.iterations = 0;
  step.converged = true;
  step.max_depth = 0;
  step.loss = 0;
  step.v = v_free;
  s.detector->Detect(model, data, s.margin, step.points);
  const int m = static_cast<int>(step.points.size());
  if (m == 0) return true;
  for (const ContactPoint& c : step.points) step.max_depth = std::max(step.max_depth, c.depth);

  // J (3m x n): rows (n, t1, t2) of the relative point velocity v_body(p) - v_other(p)
  step.J.setZero(3 * m, n);
  std::vector<Eigen::Matrix3d> frames(m);
  for (int c = 0; c < m; ++c) {
    const ContactPoint& cp = step.points[c];
    Vector3d t1, t2;
    Tangents(cp.normal, t1, t2);
    frames[c].row(0) = cp.normal.transpose();
    frames[c].row(1) = t1.transpose();
    frames[c].row(2) = t2.transpose();
    auto rows = step.J.middleRows(3 * c, 3);
    AddPointJacobian(model, data, cp.body, cp.point, frames[c], 1.0, rows);
    if (cp.other_body >= 0) AddPointJacobian(model, data, cp.other_body, cp.point, frames[c], -1.0, rows);
  }
  // W = J M^-1 J^T from M's LDL^T factorisation
  data.ldlt.compute(Mq);
  if (data.ldlt.info() != Eigen::Success) return false;
  step.MiJT = data.ldlt.solve(step.J.transpose());
  step.W.noalias() = step.J * step.MiJT;
  step.u_free.noalias() = step.J * v_free;

  // the normal targets (contact.hpp): speculative gap, impact restitution, bounded bias
  const double settle = 2 * dt * gravity.norm();
  const VectorXd u_k = step.J * qd_k;
  VectorXd target_full(m), target_plain(m);
  for (int c = 0; c < m; ++c) {
    const ContactPoint& cp = step.points[c];
    const double approach = -step.u_free[3 * c];
    const double plain = cp.depth <= 0 ? cp.depth / dt : 0.0;  // -gap / dt  (<= 0)
    double full = plain;
    const bool closes = cp.depth + dt * approach > 0;  // penetrated, or the gap closes this step
    if (closes && approach > settle && s.restitution > 0)
      full = std::max(full, s.restitution * std::max(0.0, -u_k[3 * c] - dt * gravity.norm()));
    if (cp.depth > s.slop)
      full = std::max(full, std::min(s.baumgarte * (cp.depth - s.slop) / dt, std::max(0.0, approach)));
    target_plain[c] = plain;
    target_full[c] = full;
  }
  step.lambda.setZero(3 * m);
  bool converged = true;
  step.iterations = Pgs(step.W, step.u_free, target_full, s.friction, s, step.lambda, converged);
  // never add kinetic energy (contact.hpp): without restitution and bias, then scaled
  const double K_free = 0.5 * v_free.dot(Mq * v_free);
  const double slack = 1e-12 * (K_free + 1e-30);
  if (KineticChange(step.W, step.u_free, step.lambda) > slack) {
    step.lambda.setZero();
    step.iterations += Pgs(step.W, step.u_free, target_plain, s.friction, s, step.lambda, converged);
    const double a = step.lambda.dot(step.u_free), b = step.lambda.dot(step.W * step.lambda);
    if (a + 0.5 * b > slack) step.lambda *= (a < 0 && b > 0) ? std::min(1.0, -2 * a / b) : 0.0;
  }
  step.converged = converged;
  if (!step.lambda.allFinite()) return false;
  step.v = v_free + step.MiJT * step.lambda;
  if (!step.v.allFinite()) return false;
  // the impulses' work at the step's mean velocity: -lambda . J (qd_k + v+) / 2
  step.loss = -0.5 * step.lambda.dot(step.J * (qd_k + step.v));
  for (int c = 0; c < m; ++c) {
    const double ln = step.lambda[3 * c];
    // active: it carries load, or it touches (a resting point whose share the solver gave to
    // its neighbours: rigid contact leaves the split of a load between coplanar points open)
    if (!(ln > 0) && !(step.points[c].depth > -kTouching)) continue;
    const ContactPoint& cp = step.points[c];
    ContactForce f;
    f.body = cp.body;
    f.other_body = cp.other_body;
    f.other = cp.other;
    f.point = cp.point;
    f.normal = cp.normal;
    f.depth = cp.depth;
    f.normal_force = ln / dt;
    f.friction_force = (frames[c].row(1).transpose() * step.lambda[3 * c + 1] +
                        frames[c].row(2).transpose() * step.lambda[3 * c + 2]) /
                       dt;
    step.forces.push_back(f);
  }
  return true;
}

}  // namespace chaindyn
