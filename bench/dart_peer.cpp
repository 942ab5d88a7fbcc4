// chaindyn/bench/dart_peer.cpp — DART 6.12 behind the plain interface of dart_peer.hpp.
// Compiled with DART's Eigen ABI (bench/CMakeLists.txt), never with chaindyn's headers.
#include "bench/dart_peer.hpp"

#include <Eigen/Cholesky>
#include <dart/dynamics/BodyNode.hpp>
#include <dart/dynamics/PrismaticJoint.hpp>
#include <dart/dynamics/RevoluteJoint.hpp>
#include <dart/dynamics/Skeleton.hpp>

#include <stdexcept>
#include <string>

namespace chaindyn::bench {

using dart::dynamics::BodyNode;
using dart::dynamics::PrismaticJoint;
using dart::dynamics::RevoluteJoint;
using dart::dynamics::Skeleton;

struct DartPeer::Impl {
  dart::dynamics::SkeletonPtr skel;
  int n = 0;
  Eigen::Vector3d gravity;
  // Preallocated buffers so the peer's own wrapping does not allocate in the timed loops.
  Eigen::VectorXd q, qd, qdd, tau, zeros, bias, rhs;
  Eigen::MatrixXd M;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
  // RK4 / Euler scratch
  Eigen::VectorXd k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v, qs, vs;

  void SetState(const Eigen::VectorXd& q_, const Eigen::VectorXd& qd_) {
    skel->setPositions(q_);
    skel->setVelocities(qd_);
  }
  // qdd = FD(q_, qd_, tau) into out
  void Fd(const Eigen::VectorXd& q_, const Eigen::VectorXd& qd_, Eigen::VectorXd& out) {
    SetState(q_, qd_);
    skel->setForces(tau);
    skel->computeForwardDynamics();
    for (int i = 0; i < n; ++i) out[i] = skel->getAcceleration(static_cast<std::size_t>(i));
  }
};

namespace {
Eigen::Isometry3d ToIsometry(const double* M) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = M[4 * r + c];
    X.translation()[r] = M[4 * r + 3];
  }
  return X;
}
// A rotation whose z column is the unit vector z.
Eigen::Matrix3d RotationTakingZTo(const Eigen::Vector3d& z) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
}
}  // namespace

DartPeer::DartPeer(const PeerModel& model) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.skel = Skeleton::create("peer");
  d.n = static_cast<int>(model.bodies.size());
  std::vector<BodyNode*> nodes;
  for (const PeerBody& b : model.bodies) {
    const std::string id = std::to_string(nodes.size() + 1);  // unique names keep DART quiet
    if (b.parent >= static_cast<int>(nodes.size())) throw std::invalid_argument("DartPeer: parent after child");
    BodyNode* parent = b.parent < 0 ? nullptr : nodes[static_cast<std::size_t>(b.parent)];
    const Eigen::Vector3d w(b.A[0], b.A[1], b.A[2]), v(b.A[3], b.A[4], b.A[5]);
    // X_i = (R_i, q_i): z onto the joint axis, through the point q_i = omega x v on it.
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = RotationTakingZTo(b.prismatic ? v : w);
    if (!b.prismatic) X.translation() = w.cross(v);
    const Eigen::Isometry3d Xp = ToIsometry(b.M) * X;
    BodyNode* node = nullptr;
    if (b.prismatic) {
      PrismaticJoint::Properties props;
      props.mAxis = Eigen::Vector3d::UnitZ();
      props.mT_ParentBodyToJoint = Xp;
      props.mT_ChildBodyToJoint = X;
      props.mName = "joint" + id;
      node = d.skel->createJointAndBodyNodePair<PrismaticJoint>(parent, props).second;
    } else {
      RevoluteJoint::Properties props;
      props.mAxis = Eigen::Vector3d::UnitZ();
      props.mT_ParentBodyToJoint = Xp;
      props.mT_ChildBodyToJoint = X;
      props.mName = "joint" + id;
      node = d.skel->createJointAndBodyNodePair<RevoluteJoint>(parent, props).second;
    }
    Eigen::Matrix3d Ic;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Ic(r, c) = b.Ic[3 * r + c];
    node->setInertia(dart::dynamics::Inertia(b.mass, Eigen::Vector3d(b.com[0], b.com[1], b.com[2]), Ic));
    node->setName("body" + id);
    nodes.push_back(node);
  }
  if (static_cast<int>(d.skel->getNumDofs()) != d.n) throw std::logic_error("DartPeer: dof mismatch");
  d.gravity = Eigen::Vector3d(model.gravity[0], model.gravity[1], model.gravity[2]);
  d.skel->setGravity(d.gravity);
  for (Eigen::VectorXd* x : {&d.q, &d.qd, &d.qdd, &d.tau, &d.zeros, &d.bias, &d.rhs, &d.k1q, &d.k1v, &d.k2q,
                             &d.k2v, &d.k3q, &d.k3v, &d.k4q, &d.k4v, &d.qs, &d.vs})
    *x = Eigen::VectorXd::Zero(d.n);
  d.M = Eigen::MatrixXd::Zero(d.n, d.n);
  d.ldlt = Eigen::LDLT<Eigen::MatrixXd>(d.n);
}

DartPeer::~DartPeer() = default;

int DartPeer::dof() const { return impl_->n; }

void DartPeer::InverseDynamics(const double* q, const double* qd, const double* qdd, double* tau) {
  Impl& d = *impl_;
  d.q = Eigen::Map<const Eigen::VectorXd>(q, d.n);
  d.qd = Eigen::Map<const Eigen::VectorXd>(qd, d.n);
  d.qdd = Eigen::Map<const Eigen::VectorXd>(qdd, d.n);
  d.SetState(d.q, d.qd);
  d.skel->setAccelerations(d.qdd);
  d.skel->computeInverseDynamics(false, false, false);
  for (int i = 0; i < d.n; ++i) tau[i] = d.skel->getForce(static_cast<std::size_t>(i));
}

void DartPeer::MassMatrix(const double* q, double* M) {
  Impl& d = *impl_;
  d.q = Eigen::Map<const Eigen::VectorXd>(q, d.n);
  d.skel->setPositions(d.q);
  Eigen::Map<Eigen::MatrixXd>(M, d.n, d.n) = d.skel->getMassMatrix();
}

void DartPeer::MassMatrixNaive(const double* q, double* M) {
  Impl& d = *impl_;
  d.q = Eigen::Map<const Eigen::VectorXd>(q, d.n);
  d.SetState(d.q, d.zeros);
  d.skel->setGravity(Eigen::Vector3d::Zero());
  for (int i = 0; i < d.n; ++i) {
    // column i = ID(q, 0, e_i) with g = 0
    d.qdd.setZero();
    d.qdd[i] = 1;
    d.skel->setAccelerations(d.qdd);
    d.skel->computeInverseDynamics(false, false, false);
    for (int r = 0; r < d.n; ++r) M[i * d.n + r] = d.skel->getForce(static_cast<std::size_t>(r));
  }
  d.skel->setGravity(d.gravity);
}

void DartPeer::ForwardDynamics(const double* q, const double* qd, const double* tau, double* qdd) {
  Impl& d = *impl_;
  d.q = Eigen::Map<const Eigen::VectorXd>(q, d.n);
  d.qd = Eigen::Map<const Eigen::VectorXd>(qd, d.n);
  d.tau = Eigen::Map<const Eigen::VectorXd>(tau, d.n);
  d.Fd(d.q, d.qd, d.qdd);
  Eigen::Map<Eigen::VectorXd>(qdd, d.n) = d.qdd;
}

void DartPeer::ForwardDynamicsNaive(const double* q, const double* qd, const double* tau, double* qdd) {
  Impl& d = *impl_;
  MassMatrixNaive(q, d.M.data());
  // bias b = c + g = ID(q, qd, 0)
  d.qd = Eigen::Map<const Eigen::VectorXd>(qd, d.n);
  d.SetState(d.q, d.qd);
  d.skel->setAccelerations(d.zeros);
  d.skel->computeInverseDynamics(false, false, false);
  for (int i = 0; i < d.n; ++i) d.rhs[i] = tau[i] - d.skel->getForce(static_cast<std::size_t>(i));
  // M qdd = tau - b
  d.ldlt.compute(d.M);
  Eigen::Map<Eigen::VectorXd> out(qdd, d.n);
  out = d.rhs;
  d.ldlt.solveInPlace(out);
}

void DartPeer::Simulate(double* q, double* qd, const double* tau, int steps, double dt, bool rk4) {
  Impl& d = *impl_;
  Eigen::Map<Eigen::VectorXd> Q(q, d.n), V(qd, d.n);
  d.tau = Eigen::Map<const Eigen::VectorXd>(tau, d.n);
  d.q = Q;
  d.qd = V;
  for (int k = 0; k < steps; ++k) {
    if (!rk4) {
      // q += qd dt + 1/2 qdd dt^2,  qd += qdd dt
      d.Fd(d.q, d.qd, d.qdd);
      d.q += d.qd * dt + (0.5 * dt * dt) * d.qdd;
      d.qd += d.qdd * dt;
      continue;
    }
    // classic RK4 on x = (q, qd), xdot = (qd, FD(q, qd))
    d.k1q = d.qd;
    d.Fd(d.q, d.qd, d.k1v);
    d.qs = d.q + (0.5 * dt) * d.k1q;
    d.vs = d.qd + (0.5 * dt) * d.k1v;
    d.k2q = d.vs;
    d.Fd(d.qs, d.vs, d.k2v);
    d.qs = d.q + (0.5 * dt) * d.k2q;
    d.vs = d.qd + (0.5 * dt) * d.k2v;
    d.k3q = d.vs;
    d.Fd(d.qs, d.vs, d.k3v);
    d.qs = d.q + dt * d.k3q;
    d.vs = d.qd + dt * d.k3v;
    d.k4q = d.vs;
    d.Fd(d.qs, d.vs, d.k4v);
    d.q += (dt / 6) * (d.k1q + 2 * d.k2q + 2 * d.k3q + d.k4q);
    d.qd += (dt / 6) * (d.k1v + 2 * d.k2v + 2 * d.k3v + d.k4v);
  }
  Q = d.q;
  V = d.qd;
}

}  // namespace chaindyn::bench
