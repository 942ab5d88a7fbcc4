// chaindyn/bench/mujoco_peer.cpp — MuJoCo 2.2.2 behind the plain interface of mujoco_peer.hpp.
#include "bench/mujoco_peer.hpp"

#include <mujoco/mujoco.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace chaindyn::bench {

namespace {

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}
std::string Nums(const double* x, int k) {
  std::string s;
  for (int i = 0; i < k; ++i) s += (i ? " " : "") + Num(x[i]);
  return s;
}
// MuJoCo's quaternion order: (w, x, y, z)
std::string Quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond Q(R);
  const double wxyz[4] = {Q.w(), Q.x(), Q.y(), Q.z()};
  return Nums(wxyz, 4);
}

// <body> of body i and, nested, its subtree.
void WriteBody(const PeerModel& m, int i, std::ostringstream& x) {
  const PeerBody& b = m.bodies[static_cast<size_t>(i)];
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = b.M[4 * r + c];
  const double pos[3] = {b.M[3], b.M[7], b.M[11]};
  x << "<body name=\"b" << i << "\" pos=\"" << Nums(pos, 3) << "\" quat=\"" << Quat(R) << "\">\n";
  // I_c = Q diag(d) Q^T, Q a proper rotation (the principal axes)
  Eigen::Matrix3d Ic;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Ic(r, c) = b.Ic[3 * r + c];
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (Ic + Ic.transpose()));
  Eigen::Matrix3d Q = eig.eigenvectors();
  if (Q.determinant() < 0) Q.col(2) = -Q.col(2);
  x << "<inertial pos=\"" << Nums(b.com, 3) << "\" quat=\"" << Quat(Q) << "\" mass=\"" << Num(b.mass)
    << "\" diaginertia=\"" << Nums(eig.eigenvalues().data(), 3) << "\"/>\n";
  const Eigen::Vector3d w(b.A[0], b.A[1], b.A[2]), v(b.A[3], b.A[4], b.A[5]);
  if (b.prismatic) {
    x << "<joint name=\"j" << i << "\" type=\"slide\" axis=\"" << Nums(v.data(), 3) << "\"/>\n";
  } else {
    const Eigen::Vector3d point = w.cross(v);  // A = (w, -w x r) => r = w x v for |w| = 1
    x << "<joint name=\"j" << i << "\" type=\"hinge\" pos=\"" << Nums(point.data(), 3) << "\" axis=\""
      << Nums(w.data(), 3) << "\"/>\n";
  }
  for (size_t k = 0; k < m.bodies.size(); ++k)
    if (m.bodies[k].parent == i) WriteBody(m, static_cast<int>(k), x);
  x << "</body>\n";
}

std::string Mjcf(const PeerModel& m) {
  std::ostringstream x;
  x << "<mujoco model=\"chaindyn_peer\">\n"
    << "<compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "<option gravity=\"" << Nums(m.gravity, 3) << "\" integrator=\"Euler\">\n"
    << "<flag contact=\"disable\" constraint=\"disable\" passive=\"disable\" actuation=\"disable\"/>\n"
    << "</option>\n<worldbody>\n";
  for (size_t k = 0; k < m.bodies.size(); ++k)
    if (m.bodies[k].parent < 0) WriteBody(m, static_cast<int>(k), x);
  x << "</worldbody>\n</mujoco>\n";
  return x.str();
}

}  // namespace

struct MujocoPeer::Impl {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int n = 0;
  std::vector<double> rhs, k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v, qs, vs;

  void SetState(const double* q, const double* qd) {
    for (int i = 0; i < n; ++i) {
      d->qpos[i] = q[i];
      d->qvel[i] = qd[i];
    }
  }
  // qdd = M^-1 (tau - c - g)
  void Fd(const double* q, const double* qd, const double* tau, double* qdd) {
    SetState(q, qd);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_crb(m, d);
    mj_factorM(m, d);
    mj_comVel(m, d);
    mj_rne(m, d, 0, d->qfrc_bias);
    for (int i = 0; i < n; ++i) rhs[static_cast<size_t>(i)] = tau[i] - d->qfrc_bias[i];
    mj_solveM(m, d, qdd, rhs.data(), 1);
  }
};

MujocoPeer::MujocoPeer(const PeerModel& model) : impl_(std::make_unique<Impl>()) {
  Impl& p = *impl_;
  // mj_loadXML reads a file: a private temporary one
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("chaindyn_mujoco_peer_" + std::to_string(::getpid()) + ".xml");
  { std::ofstream(file) << Mjcf(model); }
  char error[1000] = "";
  p.m = mj_loadXML(file.c_str(), nullptr, error, sizeof error);
  std::filesystem::remove(file);
  if (!p.m) throw std::runtime_error(std::string("MuJoCo rejected the MJCF: ") + error);
  p.d = mj_makeData(p.m);
  p.n = p.m->nv;
  for (auto* v : {&p.rhs, &p.k1q, &p.k1v, &p.k2q, &p.k2v, &p.k3q, &p.k3v, &p.k4q, &p.k4v, &p.qs, &p.vs})
    v->assign(static_cast<size_t>(p.n), 0.0);
}

MujocoPeer::~MujocoPeer() {
  mj_deleteData(impl_->d);
  mj_deleteModel(impl_->m);
}

std::string MujocoPeer::Version() { return mj_versionString(); }

int MujocoPeer::dof() const { return impl_->n; }

void MujocoPeer::InverseDynamics(const double* q, const double* qd, const double* qdd, double* tau) {
  Impl& p = *impl_;
  p.SetState(q, qd);
  for (int i = 0; i < p.n; ++i) p.d->qacc[i] = qdd[i];
  mj_kinematics(p.m, p.d);
  mj_comPos(p.m, p.d);
  mj_comVel(p.m, p.d);
  mj_rne(p.m, p.d, 1, tau);  // M qdd + c + g
}

void MujocoPeer::MassMatrix(const double* q, double* M) {
  Impl& p = *impl_;
  for (int i = 0; i < p.n; ++i) p.d->qpos[i] = q[i];
  mj_kinematics(p.m, p.d);
  mj_comPos(p.m, p.d);
  mj_crb(p.m, p.d);
  mj_fullM(p.m, M, p.d->qM);  // symmetric: row-major = column-major
}

void MujocoPeer::ForwardDynamics(const double* q, const double* qd, const double* tau, double* qdd) {
  impl_->Fd(q, qd, tau, qdd);
}

void MujocoPeer::SimulateRk4(double* q, double* qd, const double* tau, int steps, double dt) {
  Impl& p = *impl_;
  const size_t n = static_cast<size_t>(p.n);
  for (int s = 0; s < steps; ++s) {
    // classic RK4 on x = (q, qd), xdot = (qd, FD(q, qd))
    for (size_t i = 0; i < n; ++i) p.k1q[i] = qd[i];
    p.Fd(q, qd, tau, p.k1v.data());
    for (size_t i = 0; i < n; ++i) p.qs[i] = q[i] + 0.5 * dt * p.k1q[i], p.vs[i] = qd[i] + 0.5 * dt * p.k1v[i];
    p.k2q = p.vs;
    p.Fd(p.qs.data(), p.vs.data(), tau, p.k2v.data());
    for (size_t i = 0; i < n; ++i) p.qs[i] = q[i] + 0.5 * dt * p.k2q[i], p.vs[i] = qd[i] + 0.5 * dt * p.k2v[i];
    p.k3q = p.vs;
    p.Fd(p.qs.data(), p.vs.data(), tau, p.k3v.data());
    for (size_t i = 0; i < n; ++i) p.qs[i] = q[i] + dt * p.k3q[i], p.vs[i] = qd[i] + dt * p.k3v[i];
    p.k4q = p.vs;
    p.Fd(p.qs.data(), p.vs.data(), tau, p.k4v.data());
    for (size_t i = 0; i < n; ++i) {
      q[i] += (dt / 6) * (p.k1q[i] + 2 * p.k2q[i] + 2 * p.k3q[i] + p.k4q[i]);
      qd[i] += (dt / 6) * (p.k1v[i] + 2 * p.k2v[i] + 2 * p.k3v[i] + p.k4v[i]);
    }
  }
}

}  // namespace chaindyn::bench
