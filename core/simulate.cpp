#include "core/simulate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/centroidal.hpp"
#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/coupled_dynamics.hpp"
#include "core/energy.hpp"
#include "core/forward_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"

namespace chaindyn {

DynamicsMethod ParseDynamicsMethod(const std::string& name) {
  if (name == "aba") return DynamicsMethod::kAba;
  if (name == "newton_euler") return DynamicsMethod::kNewtonEuler;
  throw InvalidArgument("dynamics", "dynamics must be \"aba\" or \"newton_euler\", got \"" + name + "\"");
}

const char* DynamicsMethodName(DynamicsMethod method) {
  return method == DynamicsMethod::kAba ? "aba" : "newton_euler";
}

const char* LimitEventKindName(LimitEventKind kind) {
  switch (kind) {
    case LimitEventKind::kPosition: return "position_limit";
    case LimitEventKind::kEffort: return "effort_limit";
    case LimitEventKind::kVelocity: return "velocity_limit";
  }
  return "unknown";
}

const char* SimulationStatusName(SimulationStatus status) {
  switch (status) {
    case SimulationStatus::kDone: return "done";
    case SimulationStatus::kDiverged: return "diverged";
    case SimulationStatus::kSingular: return "singular_mass_matrix";
    case SimulationStatus::kNonFiniteTorque: return "non_finite_torque";
    case SimulationStatus::kCancelled: return "cancelled";
    case SimulationStatus::kContactFailed: return "contact_failed";
  }
  return "unknown";
}

bool MassMatrixRegular(MatrixXd M) {
  const VectorXd own = M.diagonal();
  for (Eigen::Index k = M.rows() - 1; k >= 0; --k) {
    const double d = M(k, k);
    if (!(d > 1e-12 * std::abs(own[k])) || !std::isfinite(d)) return false;
    for (Eigen::Index i = 0; i < k; ++i) {
      const double l = M(k, i) / d;
      for (Eigen::Index j = 0; j <= i; ++j) M(i, j) -= l * M(k, j);
    }
  }
  return true;
}

namespace {

// The joint-space dynamics a run integrates: the one place where qdd, M(q) and E(q, qd) are
// computed. Without a coupling, on the model's joints:
//   Acceleration:  qdd = FD(q, qd, tau) under the run's loads, by ABA or by the book's
//                  Newton-Euler way (M by n ID calls, b by one, qdd = M^-1 (tau - b))
//   Energy:        E = K + P (core/energy.hpp);  TipPower: F_tip . V_tip;  MassMatrix: CRBA
// With a joint coupling (mimic joints, core/coupled_dynamics.hpp) on the independent
// coordinates q, the full tree at q_full = G q + o, qd_full = G qd:
//   Acceleration:  qdd = (G^T M_full G)^-1 (tau - G^T b_full)   (Cholesky, whichever method)
//   Energy:        K = 1/2 qd_full^T M_full qd_full, P = P_full(q_full);  MassMatrix: G^T M_full G
class Plant {
 public:
  Plant(const Model& model, Data& data, const JointCoupling* coupling, CoupledData* coupled,
        const SimulationOptions& opt, int tip)
      : model_(model), data_(coupled ? coupled->full : data), coupling_(coupling), cd_(coupled), loads_(opt.loads),
        method_(opt.dynamics), tip_(tip) {
    loads_.tip_frame = tip;
  }

  // Throws NumericalError if M(q) is singular (at the precision of the method).
  void Acceleration(const VectorXd& q, const VectorXd& qd, const VectorXd& tau, VectorXd& qdd) {
    if (cd_) {
      // a non-finite stage state diverges (qdd NaN) instead of failing the coupled entry's checks
      if (!q.allFinite() || !qd.allFinite()) {
        qdd.setConstant(std::numeric_limits<double>::quiet_NaN());
        return;
      }
      qdd = CoupledForwardDynamics(model_, *coupling_, *cd_, q, qd, tau, loads_);
    } else if (method_ == DynamicsMethod::kAba) {
      detail::Aba(model_, data_, q, qd, tau, loads_.gravity, loads_.f_tip, tip_);
      qdd = data_.qdd;
    } else {
      qdd = ForwardDynamicsNaive(model_, data_, q, qd, tau, loads_);
    }
  }
  // K and P at the state (q, qd) of the last Acceleration() (ABA: from its twists and inertias).
  void EnergyTermsAtLast(const VectorXd& q, const VectorXd& qd, double& K, double& P) {
    if (!cd_ && method_ == DynamicsMethod::kAba)
      return detail::EnergyTermsAfterAba(model_, data_, loads_.gravity, K, P);
    K = Kinetic(q, qd);
    P = Potential(q);
  }
  // Coupled: the full tree's twists data_.V are left at (q_full, qd_full) (TipPower reads them).
  double Kinetic(const VectorXd& q, const VectorXd& qd) {
    return cd_ ? CoupledKineticEnergy(model_, *coupling_, *cd_, q, qd) : KineticEnergy(model_, data_, q, qd);
  }
  double Potential(const VectorXd& q) {
    if (!cd_) return PotentialEnergy(model_, data_, q, loads_.gravity);
    coupling_->ToFull(q, cd_->q_full);
    return PotentialEnergy(model_, data_, cd_->q_full, loads_.gravity);
  }
  // F_tip . V_tip: the power the tip delivers to the environment (V_tip, F_tip in the tip frame,
  // here both carried to the body b that holds it: F_b = [Ad_{T_{tip,b}}]^T F_tip).
  double TipPower(const VectorXd& q, const VectorXd& qd) {
    const Frame& tip = model_.frames[tip_];
    if (tip.body < 0 || loads_.f_tip.isZero(0)) return 0;
    Kinetic(q, qd);  // fills the body twists data.V (in {i})
    return tip.placement.AdInvT(loads_.f_tip).dot(data_.V[tip.body]);
  }
  const Model& model() const { return model_; }
  Data& data() { return data_; }
  const Vector3d& gravity() const { return loads_.gravity; }
  const MatrixXd& MassMatrix(const VectorXd& q) {
    return cd_ ? CoupledMassMatrix(model_, *coupling_, *cd_, q) : chaindyn::MassMatrix(model_, data_, q);
  }
  // M(q) singular, scale-aware: M = L^T D L eliminated from the last coordinate to the first
  // (for a tree numbered parents first, the ABA's order), so that D_i is the articulated
  // inertia about joint i's axis, S_i^T IA_i S_i, and M_ii = S_i^T Ic_i S_i the inertia of the
  // subtree joint i moves about its own axis. Singular when some D_i <= 1e-12 M_ii: the motion
  // of joint i is (numerically) free of inertia once its descendants are accounted for. Each
  // joint is measured against its own subtree, never against the largest entry of M, so a
  // light finger far from the base (large M of the arm) is not taken for a massless body.
  bool Singular(const VectorXd& q) {
    if (!q.allFinite()) return false;
    return !MassMatrixRegular(MassMatrix(q));
  }

 private:
  const Model& model_;
  Data& data_;                       // the model's workspace (coupled: the full tree's, cd_->full)
  const JointCoupling* coupling_;    // nullptr: no coupling
  CoupledData* cd_;                  // nullptr: no coupling
  Loads loads_;
  DynamicsMethod method_;
  int tip_;
};

// qdd(t, q, qd) of the simulated system (the StateDerivative the integrators call):
//   tau = torque(t, q, qd), saturated under enforce;  tau_applied = tau - damping qd - friction sign(qd);
//   qdd = plant.Acceleration(q, qd, tau_applied).
// On failure it returns false with `status` and `why` set.
class Evaluator : public StateDerivative {
 public:
  Evaluator(const std::vector<Joint>& joints, Plant& plant, const SimulationOptions& opt, const TorqueFunction& torque)
      : joints_(joints), plant_(plant), opt_(opt), torque_(torque), tau(static_cast<int>(joints.size())),
        tau_applied(static_cast<int>(joints.size())), effort_hit(joints.size(), 0) {}

  bool Acceleration(double t, const VectorXd& q, const VectorXd& qd, VectorXd& qdd) override {
    const int n = static_cast<int>(joints_.size());
    tau.setZero();
    if (torque_) torque_(t, q, qd, tau);
    if (tau.size() != n)
      throw InvalidArgument("tau", "the torque function returned " + std::to_string(tau.size()) +
                                       " entries, the robot has " + std::to_string(n) + " joints");
    if (!tau.allFinite()) return Fail(SimulationStatus::kNonFiniteTorque, "tau is not finite at t = " + Seconds(t));
    if (opt_.joint_limits == JointLimitMode::kEnforce)
      for (int i = 0; i < n; ++i)
        if (SaturateEffort(joints_[i].limits, tau[i])) effort_hit[i] = 1;
    // tau_applied = tau - damping qd - friction sign(qd)   (sign(0) = 0)
    tau_applied = tau;
    if (opt_.joint_friction) {
      for (int i = 0; i < n; ++i) {
        const Joint& j = joints_[i];
        const double s = qd[i] > 0 ? 1.0 : (qd[i] < 0 ? -1.0 : 0.0);
        tau_applied[i] -= j.damping * qd[i] + j.friction * s;
      }
    }
    try {
      plant_.Acceleration(q, qd, tau_applied, qdd);
    } catch (const NumericalError& e) {
      // a singular M at a finite state is the model's; anything else is the run blowing up
      if (plant_.Singular(q)) return Fail(SimulationStatus::kSingular, e.what());
      return Fail(SimulationStatus::kDiverged, std::string("the dynamics failed at t = ") + Seconds(t) + " (" +
                                                   e.what() + ", but M(q) is regular there)");
    }
    if (!qdd.allFinite()) return Fail(SimulationStatus::kDiverged, "qdd is not finite at t = " + Seconds(t));
    return true;
  }

  bool Fail(SimulationStatus s, std::string text) {
    status = s;
    why = std::move(text);
    return false;
  }
  static std::string Seconds(double t) { return std::to_string(t) + " s"; }

  const std::vector<Joint>& joints_;  // the coordinates (CoordinateJoints): limits, damping, friction
  Plant& plant_;
  const SimulationOptions& opt_;
  const TorqueFunction& torque_;
  VectorXd tau, tau_applied;      // the last evaluation's torque (saturated) and applied torque
  std::vector<char> effort_hit;   // joints saturated since the last reset
  SimulationStatus status = SimulationStatus::kDone;
  std::string why;
};

void CheckSimulationOptions(const SimulationOptions& opt) {
  CheckTimeStep(opt.dt);
  if (opt.steps < 0) throw InvalidArgument("steps", "steps must be >= 0 (got " + std::to_string(opt.steps) + ")");
  if (opt.record_every < 1)
    throw InvalidArgument("record_every", "record_every must be >= 1 (got " + std::to_string(opt.record_every) + ")");
  if (!(opt.restitution >= 0 && opt.restitution <= 1))
    throw InvalidArgument("restitution", "restitution must be in [0, 1]");
  if (opt.max_events < 0) throw InvalidArgument("max_events", "max_events must be >= 0");
  if (opt.progress_every < 1) throw InvalidArgument("progress_every", "progress_every must be >= 1");
  if (opt.contact && opt.contact->detector) {
    CheckContactSettings(*opt.contact);
    if (opt.integrator != Integrator::kSemiImplicitEuler)
      throw InvalidArgument("integrator",
                            std::string("with contact the integrator must be \"semi_implicit_euler\" (got \"") +
                                IntegratorName(opt.integrator) +
                                "\"): the contact step is first order, its velocity jumps by the "
                                "impulses within the step, which Euler's q += qd dt + 1/2 qdd dt^2 and "
                                "RK4's stages cannot see");
  }
}

// One run: the step loop, the records, the stops, the events and the energy account.
class Run {
 public:
  // joints: the run's coordinates (the model's joints, or CoordinateJoints of a coupling).
  Run(const Model& model, Data& data, const JointCoupling* coupling, CoupledData* coupled, std::vector<Joint> joints,
      const SimulationOptions& opt, const TorqueFunction& torque, int tip)
      : joints_(std::move(joints)),
        opt_(opt),
        n_(static_cast<int>(joints_.size())),
        plant_(model, data, coupling, coupled, opt, tip),
        eval_(joints_, plant_, opt, torque),
        rk4_(n_),
        stops_(n_),
        q_(n_),
        qd_(n_),
        qdd_(n_),
        active_(3 * static_cast<std::size_t>(n_), 0),
        now_(3 * static_cast<std::size_t>(n_), 0),
        contact_(opt.contact && opt.contact->detector ? opt.contact : nullptr) {}

  SimulationResult Execute(VecIn q0, VecIn qd0);

 private:
  void Allocate();
  void Account(int k);
  void Record(double t);
  bool Advance(int k, double t);
  bool ApplyStops();
  void NoteEvents(int step, LimitEventKind kind);
  void Stop(int k, SimulationStatus status, const std::string& why);
  std::string BlownUp() const;
  std::string Advice() const;
  void Finish();
  bool SolveContacts(int k);
  void NoteContactEvents(int step);
  void Warn(const char* kind, int step, const std::string& detail);

  const std::vector<Joint> joints_;
  const SimulationOptions& opt_;
  const int n_;
  Plant plant_;
  Evaluator eval_;
  Rk4Workspace rk4_;
  JointStopWorkspace stops_;
  VectorXd q_, qd_, qdd_;
  VectorXd q_last_, qd_last_;  // the last state whose dynamics were evaluated (finite)
  std::vector<char> active_, now_;  // per kind and joint: the condition at the previous / this step
  SimulationResult res_;
  const ContactSettings* contact_ = nullptr;  // null: no contact
  ContactStep cstep_;
  std::vector<std::array<int, 3>> pairs_now_, pairs_active_;  // (body, other_body, other), sorted
  int rec_ = 0;
  double E_k_ = 0, power_prev_[3] = {0, 0, 0}, K_max_ = 0, P_min_ = 0, P_max_ = 0;
};

void Run::Allocate() {
  const int records = opt_.steps / opt_.record_every + 1;
  res_.t.reserve(records);
  res_.energy.reserve(records);
  res_.q.resize(records, n_);
  res_.qd.resize(records, n_);
  res_.qdd.resize(records, n_);
  res_.tau.resize(records, n_);
  res_.events.reserve(static_cast<std::size_t>(std::min(opt_.max_events, 4096)));
  if (contact_) {
    res_.contacts_active.reserve(records);
    if (contact_->record_contacts) res_.contacts.reserve(records);
  }
}

SimulationResult Run::Execute(VecIn q0, VecIn qd0) {
  if (opt_.joint_limits == JointLimitMode::kEnforce) {
    const std::vector<LimitViolation> outside = JointsOutsideLimits(joints_, q0);
    if (!outside.empty()) throw InvalidArgument("q", "q0: " + DescribeViolation(joints_, outside.front()));
  } else {
    res_.initial_violations = JointsOutsideLimits(joints_, q0);
  }
  Allocate();
  q_ = q0;
  qd_ = qd0;
  for (int k = 0;; ++k) {
    const double t = k * opt_.dt;
    std::fill(eval_.effort_hit.begin(), eval_.effort_hit.end(), 0);
    // derivative at the start of step k: qdd_k = FD(q_k, qd_k, tau(t_k, q_k, qd_k))
    if (!eval_.Acceleration(t, q_, qd_, qdd_)) {
      Stop(k, eval_.status, eval_.why);
      break;
    }
    Account(k);
    for (int i = 0; i < n_; ++i)
      now_[2 * n_ + i] = HasVelocityLimit(joints_[i].limits) && std::abs(qd_[i]) > joints_[i].limits.velocity;
    NoteEvents(k, LimitEventKind::kVelocity);
    if (contact_ && !SolveContacts(k)) {
      if (k % opt_.record_every == 0) Record(t);
      break;
    }
    if (k % opt_.record_every == 0) Record(t);
    if (k == opt_.steps) {
      for (int i = 0; i < n_; ++i) now_[n_ + i] = eval_.effort_hit[i];
      NoteEvents(k, LimitEventKind::kEffort);
      break;
    }
    if (opt_.progress && k > 0 && k % opt_.progress_every == 0 && !opt_.progress(k)) {
      Stop(k, SimulationStatus::kCancelled, "cancelled after " + std::to_string(k) + " steps");
      break;
    }
    if (!Advance(k, t)) {
      Stop(k, eval_.status, eval_.why);
      break;
    }
  }
  Finish();
  return std::move(res_);
}

// The energy terms and powers at state k (after its Acceleration), trapezoid-integrated.
void Run::Account(int k) {
  double K, P;
  plant_.EnergyTermsAtLast(q_, qd_, K, P);
  E_k_ = K + P;
  // P_applied = tau . qd;  P_tip = F_tip . V_tip;  P_loss = sum damping qd^2 + friction |qd|
  double power[3] = {eval_.tau.dot(qd_), plant_.TipPower(q_, qd_), 0};
  if (opt_.joint_friction)
    for (int i = 0; i < n_; ++i)
      power[2] += joints_[i].damping * qd_[i] * qd_[i] + joints_[i].friction * std::abs(qd_[i]);
  EnergyBalance& b = res_.energy_balance;
  if (k == 0) {
    b.start = E_k_;
    K_max_ = K;
    P_min_ = P_max_ = P;
  } else {
    // W += dt/2 (P_{k-1} + P_k)
    const double h = 0.5 * opt_.dt;
    b.work_applied += h * (power_prev_[0] + power[0]);
    b.work_tip += h * (power_prev_[1] + power[1]);
    b.loss_friction += h * (power_prev_[2] + power[2]);
    K_max_ = std::max(K_max_, K);
    P_min_ = std::min(P_min_, P);
    P_max_ = std::max(P_max_, P);
  }
  for (int j = 0; j < 3; ++j) power_prev_[j] = power[j];
  b.end = E_k_;
  res_.energy_before_failure = E_k_;
  q_last_ = q_;
  qd_last_ = qd_;
}

void Run::Record(double t) {
  res_.t.push_back(t);
  res_.q.row(rec_) = q_.transpose();
  res_.qd.row(rec_) = qd_.transpose();
  res_.qdd.row(rec_) = qdd_.transpose();
  res_.tau.row(rec_) = eval_.tau.transpose();
  res_.energy.push_back(E_k_);  // E = K + P at (q_k, qd_k)
  if (contact_) {
    res_.contacts_active.push_back(static_cast<int>(cstep_.forces.size()));
    if (contact_->record_contacts) res_.contacts.push_back(cstep_.forces);
  }
  ++rec_;
}

// Step k: the integrator, the finiteness of the new state, then the stops (or, under ignore,
// the report of joints past their limits).
bool Run::Advance(int k, double t) {
  if (contact_) {
    // the contact time step (contact.hpp): q <- q + dt v+, qd <- v+
    qd_ = cstep_.v;
    q_.noalias() += opt_.dt * qd_;
    res_.energy_balance.loss_contact += cstep_.loss;
  } else if (!Step(opt_.integrator, q_, qd_, qdd_, t, opt_.dt, eval_, rk4_)) {
    return false;
  }
  for (int i = 0; i < n_; ++i) now_[n_ + i] = eval_.effort_hit[i];
  NoteEvents(k, LimitEventKind::kEffort);
  if (!(q_.allFinite() && qd_.allFinite()))
    return eval_.Fail(SimulationStatus::kDiverged, "the state is not finite after the step");
  if (opt_.joint_limits == JointLimitMode::kEnforce) {
    if (!ApplyStops()) return false;
  } else {
    for (int i = 0; i < n_; ++i) {
      const JointLimits& l = joints_[i].limits;
      now_[i] = (HasLowerLimit(l) && q_[i] < l.lower) || (HasUpperLimit(l) && q_[i] > l.upper);
    }
  }
  NoteEvents(k + 1, LimitEventKind::kPosition);
  return true;
}

// The hard stops (core/joint_limits.hpp): clamp, the LCP impulse through M^-1 at the clamped q,
// and the energy guard  E_after <= E_before  (velocity scaled by alpha, alpha^2 = (E_before - P) / K).
bool Run::ApplyStops() {
  bool outside = false;
  for (int i = 0; i < n_; ++i) {
    const JointLimits& l = joints_[i].limits;
    const bool below = HasLowerLimit(l) && q_[i] < l.lower, above = HasUpperLimit(l) && q_[i] > l.upper;
    outside = outside || below || above;
    // on the stop: clamped now, or resting on it (within 1e-9 of the limit)
    now_[i] = below || above || (HasLowerLimit(l) && q_[i] - l.lower <= 1e-9) ||
              (HasUpperLimit(l) && l.upper - q_[i] <= 1e-9);
  }
  if (!outside) return true;
  const double E_before = plant_.Kinetic(q_, qd_) + plant_.Potential(q_);
  const int m = ClampToLimits(joints_, q_, stops_);
  // An impact slower than what the acceleration adds in two steps is inelastic: its bounce would
  // not leave the stop for a step (the discrete bouncing ball comes to rest instead of chattering).
  double approach = 0, settle = 0;
  for (int r = 0; r < m; ++r) {
    const int i = stops_.joint[r];
    approach = std::max(approach, std::abs(qd_[i]));
    settle = std::max(settle, 2 * opt_.dt * std::abs(qdd_[i]));
  }
  const double e = approach > settle ? opt_.restitution : 0.0;
  try {
    StopImpulse(plant_.MassMatrix(q_), qd_, e, stops_);
  } catch (const NumericalError& e) {
    if (plant_.Singular(q_)) return eval_.Fail(SimulationStatus::kSingular, e.what());
    return eval_.Fail(SimulationStatus::kDiverged, std::string("the stop impulse failed (") + e.what() +
                                                       ", but M(q) is regular there)");
  }
  const double P = plant_.Potential(q_);
  double K = plant_.Kinetic(q_, qd_);
  if (K + P > E_before && K > 0) {
    const double alpha2 = std::max(0.0, E_before - P) / K;
    qd_ *= std::sqrt(alpha2);
    K *= alpha2;
  }
  res_.energy_balance.loss_impacts += E_before - (K + P);
  return true;
}

// Emits an event for each joint whose condition `kind` holds now and did not at the step before.
void Run::NoteEvents(int step, LimitEventKind kind) {
  const std::size_t base = static_cast<std::size_t>(kind) * static_cast<std::size_t>(n_);
  for (int i = 0; i < n_; ++i) {
    const std::size_t j = base + static_cast<std::size_t>(i);
    if (now_[j] && !active_[j]) {
      if (static_cast<int>(res_.events.size()) < opt_.max_events)
        res_.events.push_back({step, step * opt_.dt, i, kind});
      else
        ++res_.events_dropped;
    }
    active_[j] = now_[j];
  }
}

void Run::Stop(int k, SimulationStatus status, const std::string& why) {
  std::string text = why;
  if (status == SimulationStatus::kSingular && k > 0) {
    // A mass matrix that went singular during a run whose energy account no longer holds (the
    // integrator made more than a tenth of the energy that moved: the energy_drift warning is
    // at a hundredth) is the run blowing up, a state so far out that M is ill-conditioned, not
    // a robot without mass: a divergence.
    const EnergyBalance& b = res_.energy_balance;
    const double mismatch = (b.end - b.start) - (b.work_applied - b.work_tip - b.loss_friction - b.loss_impacts);
    const double scale = K_max_ + (P_max_ - P_min_) + std::abs(b.work_applied) + std::abs(b.work_tip) +
                         b.loss_friction + std::abs(b.loss_impacts);
    if (!(std::abs(mismatch) <= 0.1 * scale)) {
      status = SimulationStatus::kDiverged;
      char e[96];
      std::snprintf(e, sizeof e, "the energy account was off by %.3g J of %.3g J that moved", mismatch, scale);
      text = std::string("M(q) became ill-conditioned at a state the integration blew up to (") + e + ")";
    }
  }
  res_.ok = false;
  res_.status = status;
  res_.failed_step = k;
  if (status == SimulationStatus::kDiverged) {
    char energy[96];
    std::snprintf(energy, sizeof energy, "the energy was %.6g J before (%.6g J at the start)",
                  res_.energy_before_failure, res_.energy_balance.start);
    res_.failed_quantity = BlownUp();
    res_.advice = Advice();
    res_.message = "the simulation diverged at step " + std::to_string(k) + " (t = " + std::to_string(k * opt_.dt) +
                   " s): " + text + "; " + res_.failed_quantity + "; " + energy + "; " + res_.advice;
  } else {
    res_.message = "step " + std::to_string(k) + ": " + text;
  }
}

// What grew without bound: the joint with the largest speed at the last evaluated state.
std::string Run::BlownUp() const {
  if (qd_last_.size() != n_ || n_ == 0) return "qdd at the initial state";
  Eigen::Index i = 0;
  const double v = qd_last_.cwiseAbs().maxCoeff(&i);
  const bool prismatic = joints_[i].type == JointType::kPrismatic;
  char text[320];
  std::snprintf(text, sizeof text, "the fastest joint was '%s', qd = %.3g %s at q = %.3g %s", joints_[i].name.c_str(),
                v, prismatic ? "m/s" : "rad/s", q_last_[i], prismatic ? "m" : "rad");
  return text;
}

// What would help this run: a smaller dt always; an integrator of higher order than the one in
// use; the joint stops when they were off.
std::string Run::Advice() const {
  char dt[64];
  std::snprintf(dt, sizeof dt, "a smaller dt (e.g. %.3g s)", opt_.dt / 10);
  std::string a = std::string("try ") + dt;
  if (opt_.integrator == Integrator::kEuler) a += ", integrator \"semi_implicit_euler\" or \"rk4\"";
  else if (opt_.integrator == Integrator::kSemiImplicitEuler) a += ", integrator \"rk4\"";
  if (opt_.joint_limits == JointLimitMode::kIgnore) a += ", joint_limits \"enforce\"";
  return a;
}

void Run::Finish() {
  if (rec_ < res_.q.rows()) {  // stopped early: keep the records computed so far
    res_.q.conservativeResize(rec_, n_);
    res_.qd.conservativeResize(rec_, n_);
    res_.qdd.conservativeResize(rec_, n_);
    res_.tau.conservativeResize(rec_, n_);
  }
  // E_end - E_start = W_applied - W_tip - losses + mismatch
  EnergyBalance& b = res_.energy_balance;
  b.mismatch = (b.end - b.start) - (b.work_applied - b.work_tip - b.loss_friction - b.loss_impacts - b.loss_contact);
  b.scale = K_max_ + (P_max_ - P_min_) + std::abs(b.work_applied) + std::abs(b.work_tip) + b.loss_friction +
            std::abs(b.loss_impacts) + std::abs(b.loss_contact);
}

// The contact step at state k (core/contact.hpp): the poses and M at q_k, v_free = qd_k + dt qdd_k,
// the impulses, the events, warnings and the blow-up check. cstep_.v is then v+.
bool Run::SolveContacts(int k) {
  const Model& model = plant_.model();
  Data& data = plant_.data();
  ForwardKinematics(model, data, q_);
  const MatrixXd& M = plant_.MassMatrix(q_);
  const VectorXd v_free = qd_ + opt_.dt * qdd_;
  const bool ok = SolveContactStep(model, data, M, qd_, v_free, opt_.dt, plant_.gravity(), *contact_, cstep_);
  NoteContactEvents(k);
  char text[160];
  if (!ok) {
    Stop(k, SimulationStatus::kContactFailed,
         "the contact solver failed (its impulses are not finite) at t = " + std::to_string(k * opt_.dt) + " s");
    return false;
  }
  if (cstep_.max_depth > contact_->fail_penetration) {
    std::snprintf(text, sizeof text, "a penetration of %.4g m (past %.4g m) at t = %.6g s: the contacts blew up",
                  cstep_.max_depth, contact_->fail_penetration, k * opt_.dt);
    Stop(k, SimulationStatus::kContactFailed, text);
    return false;
  }
  if (cstep_.max_depth > contact_->warn_penetration) {
    std::snprintf(text, sizeof text, "penetration %.4g m (deeper than %.4g m) first at t = %.6g s", cstep_.max_depth,
                  contact_->warn_penetration, k * opt_.dt);
    Warn("penetration", k, text);
  }
  if (!cstep_.converged) {
    std::snprintf(text, sizeof text, "the contact solver did not converge in %d sweeps, first at t = %.6g s",
                  contact_->max_iterations, k * opt_.dt);
    Warn("contact_not_converged", k, text);
  }
  return true;
}

// contact_begin / contact_end: the pairs with an active contact now against those of the step before.
void Run::NoteContactEvents(int step) {
  pairs_now_.clear();
  for (const ContactForce& f : cstep_.forces) pairs_now_.push_back({f.body, f.other_body, f.other});
  std::sort(pairs_now_.begin(), pairs_now_.end());
  pairs_now_.erase(std::unique(pairs_now_.begin(), pairs_now_.end()), pairs_now_.end());
  auto emit = [&](const std::array<int, 3>& p, bool begin) {
    if (static_cast<int>(res_.contact_events.size() + res_.events.size()) < opt_.max_events)
      res_.contact_events.push_back({step, step * opt_.dt, begin, p[0], p[1], p[2]});
    else ++res_.events_dropped;
  };
  for (const auto& p : pairs_now_)
    if (!std::binary_search(pairs_active_.begin(), pairs_active_.end(), p)) emit(p, true);
  for (const auto& p : pairs_active_)
    if (!std::binary_search(pairs_now_.begin(), pairs_now_.end(), p)) emit(p, false);
  pairs_active_.swap(pairs_now_);
}

void Run::Warn(const char* kind, int step, const std::string& detail) {
  for (SimulationWarning& w : res_.warnings)
    if (w.kind == kind) {
      ++w.count;
      return;
    }
  res_.warnings.push_back({kind, step, 1, detail});
}

// ---- floating models -------------------------------------------------------------------------
// The run's coordinates over the velocities: six free ones for the root (no limits, no damping
// or friction), then the joints; the hard stops run on the positions [0 (6), joints].
std::vector<Joint> FloatingCoordinates(const Model& model) {
  std::vector<Joint> c(kBaseNv);
  for (Joint& j : c) {
    j.limits.lower = -std::numeric_limits<double>::infinity();
    j.limits.upper = std::numeric_limits<double>::infinity();
    j.limits.effort = std::numeric_limits<double>::infinity();
    j.limits.velocity = std::numeric_limits<double>::infinity();
    j.damping = j.friction = 0;
  }
  c.insert(c.end(), model.joints.begin(), model.joints.end());
  return c;
}

// qdd(t, q, qd) of a floating robot: tau (n: joints, zero root wrench; or nv), saturated over
// the joints under enforce, minus the joints' damping and friction; qdd = FD(q, qd, tau_applied).
class FloatingEvaluator : public StateDerivative {
 public:
  FloatingEvaluator(const Model& model, Data& data, const std::vector<Joint>& coords, const SimulationOptions& opt,
                    const TorqueFunction& torque)
      : model_(model), data_(data), coords_(coords), opt_(opt), torque_(torque), tau(model.nv()),
        tau_applied(model.nv()), fn_tau(model.nv()), effort_hit(coords.size(), 0) {}

  bool Acceleration(double t, const VectorXd& q, const VectorXd& qd, VectorXd& qdd) override {
    const int n = model_.dof(), nv = model_.nv();
    // a diverged stage state ends the run here, before the torque function sees it
    if (!q.allFinite() || !qd.allFinite() || !(q.segment<4>(3).norm() > 0))
      return Fail(SimulationStatus::kDiverged, "the state is not finite at t = " + std::to_string(t) + " s");
    fn_tau.resize(nv);
    fn_tau.setZero();
    if (torque_) torque_(t, q, qd, fn_tau);
    if (fn_tau.size() == nv) {
      tau = fn_tau;
    } else if (fn_tau.size() == n) {
      tau.head<6>().setZero();
      tau.tail(n) = fn_tau;
    } else {
      throw InvalidArgument("tau", "the torque function returned " + std::to_string(fn_tau.size()) +
                                       " entries; a floating " + model_.name + " takes " + std::to_string(n) +
                                       " (joints) or " + std::to_string(nv) + " (the root's wrench in {b} first)");
    }
    if (!tau.allFinite()) return Fail(SimulationStatus::kNonFiniteTorque, "tau is not finite at t = " + std::to_string(t) + " s");
    if (opt_.joint_limits == JointLimitMode::kEnforce)
      for (int i = kBaseNv; i < nv; ++i)
        if (SaturateEffort(coords_[i].limits, tau[i])) effort_hit[i] = 1;
    tau_applied = tau;
    if (opt_.joint_friction)
      for (int i = kBaseNv; i < nv; ++i) {
        const double s = qd[i] > 0 ? 1.0 : (qd[i] < 0 ? -1.0 : 0.0);
        tau_applied[i] -= coords_[i].damping * qd[i] + coords_[i].friction * s;
      }
    try {
      qdd = opt_.dynamics == DynamicsMethod::kAba ? ForwardDynamics(model_, data_, q, qd, tau_applied, opt_.loads)
                                                  : ForwardDynamicsNaive(model_, data_, q, qd, tau_applied, opt_.loads);
    } catch (const NumericalError& e) {
      return Fail(SimulationStatus::kSingular, e.what());
    }
    if (!qdd.allFinite()) return Fail(SimulationStatus::kDiverged, "qdd is not finite at t = " + std::to_string(t) + " s");
    return true;
  }
  bool Fail(SimulationStatus s, std::string text) {
    status = s;
    why = std::move(text);
    return false;
  }

  const Model& model_;
  Data& data_;
  const std::vector<Joint>& coords_;
  const SimulationOptions& opt_;
  const TorqueFunction& torque_;
  VectorXd tau, tau_applied, fn_tau;
  std::vector<char> effort_hit;
  SimulationStatus status = SimulationStatus::kDone;
  std::string why;
};

SimulationResult SimulateFloating(const Model& model, Data& data, VecIn q0_in, VecIn qd0, const SimulationOptions& opt,
                                  const TorqueFunction& torque) {
  const int n = model.dof(), nq = model.nq(), nv = model.nv();
  CheckConfiguration(model, q0_in, "q");
  CheckVelocity(model, qd0, "qd");
  CheckSimulationOptions(opt);
  detail::CheckLoads(model, opt.loads);
  VectorXd q = q0_in, qd = qd0, qdd(nv), pos(nv);
  NormaliseBaseQuaternion(model, q);
  const std::vector<Joint> coords = FloatingCoordinates(model);
  SimulationResult res;
  if (opt.joint_limits == JointLimitMode::kEnforce) {
    const std::vector<LimitViolation> outside = JointsOutsideLimits(model.joints, q.tail(n));
    if (!outside.empty()) throw InvalidArgument("q", "q0: " + DescribeViolation(model.joints, outside.front()));
  } else {
    res.initial_violations = JointsOutsideLimits(model.joints, q.tail(n));
  }
  FloatingEvaluator eval(model, data, coords, opt, torque);
  Rk4Workspace rk4(nq, nv);
  JointStopWorkspace stops(nv);
  const int records = opt.steps / opt.record_every + 1;
  res.q.resize(records, nq);
  res.qd.resize(records, nv);
  res.qdd.resize(records, nv);
  res.tau.resize(records, nv);
  res.momentum.resize(records, 6);
  res.t.reserve(records);
  res.energy.reserve(records);
  std::vector<char> active(3 * static_cast<std::size_t>(nv), 0), now(3 * static_cast<std::size_t>(nv), 0);
  const auto note = [&](int step, LimitEventKind kind) {
    const std::size_t base = static_cast<std::size_t>(kind) * static_cast<std::size_t>(nv);
    for (int i = kBaseNv; i < nv; ++i) {
      const std::size_t j = base + static_cast<std::size_t>(i);
      if (now[j] && !active[j]) {
        if (static_cast<int>(res.events.size()) < opt.max_events)
          res.events.push_back({step, step * opt.dt, i - kBaseNv, kind});
        else
          ++res.events_dropped;
      }
      active[j] = now[j];
    }
  };
  const auto energy = [&](const VectorXd& qq, const VectorXd& vv, double& K, double& P) {
    K = KineticEnergy(model, data, qq, vv);
    P = PotentialEnergy(model, data, qq, opt.loads.gravity);
  };
  EnergyBalance& b = res.energy_balance;
  double power_prev[3] = {0, 0, 0}, K_max = 0, P_min = 0, P_max = 0;
  int rec = 0;
  const auto stop = [&](int k, SimulationStatus status, const std::string& why) {
    res.ok = false;
    res.status = status;
    res.failed_step = k;
    res.message = (status == SimulationStatus::kDiverged ? "the simulation diverged at step " : "step ") +
                  std::to_string(k) + ": " + why;
  };
  for (int k = 0;; ++k) {
    const double t = k * opt.dt;
    std::fill(eval.effort_hit.begin(), eval.effort_hit.end(), 0);
    if (!eval.Acceleration(t, q, qd, qdd)) {
      stop(k, eval.status, eval.why);
      break;
    }
    // the energy account (as Run::Account), the root wrench's power V_b . F_b included in tau . qd
    double K, P;
    energy(q, qd, K, P);
    const double E = K + P;
    double power[3] = {eval.tau.dot(qd), 0, 0};
    if (opt.joint_friction)
      for (int i = kBaseNv; i < nv; ++i)
        power[2] += coords[i].damping * qd[i] * qd[i] + coords[i].friction * std::abs(qd[i]);
    if (k == 0) {
      b.start = E;
      K_max = K;
      P_min = P_max = P;
    } else {
      const double h = 0.5 * opt.dt;
      b.work_applied += h * (power_prev[0] + power[0]);
      b.loss_friction += h * (power_prev[2] + power[2]);
      K_max = std::max(K_max, K);
      P_min = std::min(P_min, P);
      P_max = std::max(P_max, P);
    }
    for (int j = 0; j < 3; ++j) power_prev[j] = power[j];
    b.end = E;
    res.energy_before_failure = E;
    for (int i = kBaseNv; i < nv; ++i)
      now[2 * nv + i] = HasVelocityLimit(coords[i].limits) && std::abs(qd[i]) > coords[i].limits.velocity;
    note(k, LimitEventKind::kVelocity);
    if (k % opt.record_every == 0) {
      res.t.push_back(t);
      res.q.row(rec) = q.transpose();
      res.qd.row(rec) = qd.transpose();
      res.qdd.row(rec) = qdd.transpose();
      res.tau.row(rec) = eval.tau.transpose();
      res.energy.push_back(E);
      res.momentum.row(rec) = Centroidal(model, data, q, qd).momentum.transpose();
      ++rec;
    }
    for (int i = kBaseNv; i < nv; ++i) now[nv + i] = eval.effort_hit[i];
    if (k == opt.steps) {
      note(k, LimitEventKind::kEffort);
      break;
    }
    if (opt.progress && k > 0 && k % opt.progress_every == 0 && !opt.progress(k)) {
      stop(k, SimulationStatus::kCancelled, "cancelled after " + std::to_string(k) + " steps");
      break;
    }
    if (!Step(model, opt.integrator, q, qd, qdd, t, opt.dt, eval, rk4)) {
      stop(k, eval.status, eval.why);
      break;
    }
    for (int i = kBaseNv; i < nv; ++i) now[nv + i] = eval.effort_hit[i];
    note(k, LimitEventKind::kEffort);
    if (!(q.allFinite() && qd.allFinite())) {
      stop(k, SimulationStatus::kDiverged, "the state is not finite after the step");
      break;
    }
    // stops over the joints: positions [0 (6), joints], the impulse through the floating M
    pos.head<6>().setZero();
    pos.tail(n) = q.tail(n);
    bool outside = false;
    for (int i = kBaseNv; i < nv; ++i) {
      const JointLimits& l = coords[i].limits;
      const bool below = HasLowerLimit(l) && pos[i] < l.lower, above = HasUpperLimit(l) && pos[i] > l.upper;
      outside = outside || below || above;
      now[i] = opt.joint_limits == JointLimitMode::kEnforce
                   ? below || above || (HasLowerLimit(l) && pos[i] - l.lower <= 1e-9) ||
                         (HasUpperLimit(l) && l.upper - pos[i] <= 1e-9)
                   : below || above;
    }
    if (outside && opt.joint_limits == JointLimitMode::kEnforce) {
      double K0, P0;
      energy(q, qd, K0, P0);
      const int m = ClampToLimits(coords, pos, stops);
      q.tail(n) = pos.tail(n);
      double approach = 0, settle = 0;
      for (int r = 0; r < m; ++r) {
        const int i = stops.joint[r];
        approach = std::max(approach, std::abs(qd[i]));
        settle = std::max(settle, 2 * opt.dt * std::abs(qdd[i]));
      }
      try {
        StopImpulse(MassMatrix(model, data, q), qd, approach > settle ? opt.restitution : 0.0, stops);
      } catch (const NumericalError& e) {
        stop(k, SimulationStatus::kSingular, e.what());
        break;
      }
      double K1, P1;
      energy(q, qd, K1, P1);
      if (K1 + P1 > K0 + P0 && K1 > 0) {
        const double alpha2 = std::max(0.0, K0 + P0 - P1) / K1;
        qd *= std::sqrt(alpha2);
        K1 *= alpha2;
      }
      b.loss_impacts += (K0 + P0) - (K1 + P1);
    }
    note(k + 1, LimitEventKind::kPosition);
  }
  if (rec < records) {
    res.q.conservativeResize(rec, nq);
    res.qd.conservativeResize(rec, nv);
    res.qdd.conservativeResize(rec, nv);
    res.tau.conservativeResize(rec, nv);
    res.momentum.conservativeResize(rec, 6);
  }
  b.mismatch = (b.end - b.start) - (b.work_applied - b.work_tip - b.loss_friction - b.loss_impacts);
  b.scale = K_max + (P_max - P_min) + std::abs(b.work_applied) + b.loss_friction + std::abs(b.loss_impacts);
  return res;
}

}  // namespace

SimulationResult Simulate(const Model& model, Data& data, VecIn q0, VecIn qd0, const SimulationOptions& opt,
                          const TorqueFunction& torque) {
  if (model.floating) {
    if (opt.contact && opt.contact->detector)
      throw InvalidArgument("contact", "contact of a floating robot is not simulated yet: its root's contact Jacobian "
                                       "columns and the step on the group are not in the contact step");
    return SimulateFloating(model, data, q0, qd0, opt, torque);
  }
  const int n = model.dof();
  CheckJointVector("q", q0, n);
  CheckJointVector("qd", qd0, n);
  CheckSimulationOptions(opt);
  const int tip = detail::CheckLoads(model, opt.loads);
  Run run(model, data, nullptr, nullptr, model.joints, opt, torque, tip);
  return run.Execute(q0, qd0);
}

SimulationResult Simulate(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q0, VecIn qd0,
                          const SimulationOptions& opt, const TorqueFunction& torque) {
  if (coupling.full_dof() != model.dof() || data.n != coupling.dof() || data.full.n != model.dof())
    throw InvalidArgument("coupling", "the joint coupling, the model and the workspace do not belong together");
  if (coupling.identity()) return Simulate(model, data.full, q0, qd0, opt, torque);
  if (model.floating)
    throw InvalidArgument("coupling", "mimic joints on a floating robot are not simulated (simulate it without the "
                                      "coupling, or fixed)");
  if (opt.contact && opt.contact->detector)
    throw InvalidArgument("contact", "contact simulation of robots with mimic joints is not offered");
  const int n = coupling.dof();
  CheckJointVector("q", q0, n);
  CheckJointVector("qd", qd0, n);
  CheckSimulationOptions(opt);
  const int tip = detail::CheckLoads(model, opt.loads);
  Run run(model, data.full, &coupling, &data, CoordinateJoints(model, coupling), opt, torque, tip);
  return run.Execute(q0, qd0);
}

namespace {
void CheckTrajectoryMatrix(const char* name, const MatrixXd& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols)
    throw InvalidArgument(name, std::string(name) + " is " + std::to_string(m.rows()) + " x " +
                                    std::to_string(m.cols()) + ", expected " + std::to_string(rows) + " x " +
                                    std::to_string(cols));
  if (!m.allFinite()) throw InvalidArgument(name, std::string(name) + " is not finite");
}
}  // namespace

MatrixXd InverseDynamicsTrajectory(const Model& model, Data& data, const MatrixXd& thetamat,
                                   const MatrixXd& dthetamat, const MatrixXd& ddthetamat, const Vector3d& g,
                                   const MatrixXd& Ftipmat) {
  const int n = model.dof();
  const Eigen::Index N = thetamat.rows();
  CheckTrajectoryMatrix("thetamat", thetamat, N, n);
  CheckTrajectoryMatrix("dthetamat", dthetamat, N, n);
  CheckTrajectoryMatrix("ddthetamat", ddthetamat, N, n);
  CheckTrajectoryMatrix("Ftipmat", Ftipmat, N, 6);
  CheckFinite3("g", g);
  const int tip = ResolveTipFrame(model, -1);
  MatrixXd taumat(N, n);
  VectorXd th(n), dth(n), ddth(n);
  for (Eigen::Index k = 0; k < N; ++k) {
    // taumat[k] = InverseDynamics(thetamat[k], dthetamat[k], ddthetamat[k], g, Ftipmat[k])
    th = thetamat.row(k).transpose();
    dth = dthetamat.row(k).transpose();
    ddth = ddthetamat.row(k).transpose();
    const Vector6d Ftip = Ftipmat.row(k).transpose();
    detail::Rnea(model, data, th, dth, ddth, g, Ftip, tip, nullptr);
    taumat.row(k) = data.tau.transpose();
  }
  return taumat;
}

void ForwardDynamicsTrajectory(const Model& model, Data& data, VecIn q0, VecIn qd0, const MatrixXd& taumat,
                               const Vector3d& g, const MatrixXd& Ftipmat, double dt, int intRes,
                               MatrixXd& thetamat, MatrixXd& dthetamat) {
  const int n = model.dof();
  CheckJointVector("thetalist", q0, n);
  CheckJointVector("dthetalist", qd0, n);
  const Eigen::Index N = taumat.rows();
  CheckTrajectoryMatrix("taumat", taumat, N, n);
  CheckTrajectoryMatrix("Ftipmat", Ftipmat, N, 6);
  CheckFinite3("g", g);
  CheckTimeStep(dt);
  if (intRes < 1) throw InvalidArgument("intRes", "intRes must be >= 1 (got " + std::to_string(intRes) + ")");
  const int tip = ResolveTipFrame(model, -1);

  thetamat.resize(N, n);
  dthetamat.resize(N, n);
  if (N == 0) return;
  VectorXd q = q0, qd = qd0, tau(n);
  thetamat.row(0) = q.transpose();
  dthetamat.row(0) = qd.transpose();
  const double h = dt / intRes;
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    tau = taumat.row(k).transpose();
    const Vector6d Ftip = Ftipmat.row(k).transpose();
    // intRes Euler substeps of dt / intRes under taumat[k], Ftipmat[k]
    for (int s = 0; s < intRes; ++s) {
      detail::Aba(model, data, q, qd, tau, g, Ftip, tip);
      EulerStep(q, qd, data.qdd, h);
    }
    if (!(q.allFinite() && qd.allFinite()))
      throw NumericalError("ForwardDynamicsTrajectory: the state is not finite at row " + std::to_string(k + 1));
    thetamat.row(k + 1) = q.transpose();
    dthetamat.row(k + 1) = qd.transpose();
  }
}

}  // namespace chaindyn
