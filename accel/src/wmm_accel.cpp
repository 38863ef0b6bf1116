// wmm_accel: wmm's hot evaluations in compiled calls (wmm.model.compiled).
//
// * StageKernel.rate: one stage of the adaptive integrator, what
//   wmm.model.kernel.RobotKernel.task_terms, wmm.control.ComputedTorqueController.torque
//   (Eqs. 21-24 away from singularities: J^-1 by LU for a square task Jacobian; for a wide
//   one the minimum-norm solve with the null-space motion and the held joints),
//   RobotKernel.solve_reduced (Eq. 11 by Cholesky) and wmm.sim.Simulator.rate (Eq. 6)
//   compute, with the same operations. Where the Python law would take another branch
//   (sigma_min below the threshold, a non-finite torque, a mass matrix that is not
//   positive definite) the call returns false and the caller evaluates the Python path:
//   the compiled path never decides anything the Python path would decide differently.
// * StageKernel.kinematics / repair: the genetic algorithm's per-candidate evaluations
//   (wmm.redundancy.problem.PlacementProblem.kinematics, PlacementRepair._do).
//
// The Pinocchio model is the one the Python side serialises (Pinocchio's text archive).
#include <nanobind/nanobind.h>
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace nb = nanobind;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using VecRef = Eigen::Ref<const VectorXd>;
using MatRef = Eigen::Ref<const MatrixXd>;

constexpr int TASK = 5;

class StageKernel {
 public:
  StageKernel(const std::string& model_text, const MatRef& H, int ee_frame, int pc_frame,
              int root_iq, double pc_x, double pc_y, const std::vector<int>& arm_iq,
              const std::vector<bool>& arm_cont, int wheel_r_iq, int wheel_l_iq,
              double right_sign, double left_sign, double wheel_radius, double half_track,
              double offset)
      : H_(H), Ht_(H.transpose()), ee_(ee_frame), pc_(pc_frame), root_iq_(root_iq),
        pcx_(pc_x), pcy_(pc_y), arm_iq_(arm_iq), arm_cont_(arm_cont), wr_iq_(wheel_r_iq),
        wl_iq_(wheel_l_iq), rs_(right_sign), ls_(left_sign), R_(wheel_radius),
        b_(half_track), d_(offset) {
    model_.loadFromString(model_text);
    data_ = pinocchio::Data(model_);
    nv_ = static_cast<int>(H.cols());
    if (H.rows() != model_.nv) throw std::invalid_argument("H must have model.nv rows");
    if (arm_iq_.size() != arm_cont_.size() || static_cast<int>(arm_iq_.size()) != nv_ - 2)
      throw std::invalid_argument("arm_iq and arm_cont must have nv - 2 entries");
    nq_ = 3 + nv_ - 2;
    qf_ = pinocchio::neutral(model_);
    vf_.resize(model_.nv);
    Jf_.setZero(6, model_.nv);
    Jp_.setZero(6, model_.nv);
    Jt_.resize(TASK, model_.nv);
    J_.resize(TASK, nv_);
    M_.resize(nv_, nv_);
    h_.resize(nv_);
    kp_ = VectorXd::Zero(TASK);
    kv_ = VectorXd::Zero(TASK);
    lim_ = VectorXd::Constant(nv_, std::numeric_limits<double>::infinity());
  }

  // The control law's constants (ComputedTorqueController): gains kp, kv (5,), the
  // singular-value threshold [m/rad], torque limits (nv,) when clipped, B^-1 if B != I.
  void set_law(const VecRef& kp, const VecRef& kv, double sigma_threshold, bool torque_limits,
               const VecRef& torque_limit, const MatRef& B_inv, bool has_B_inv,
               const MatRef& B, bool has_B) {
    kp_ = kp;
    kv_ = kv;
    thr2_ = sigma_threshold * sigma_threshold;
    clip_ = torque_limits;
    lim_ = torque_limit;
    Binv_ = B_inv;
    has_Binv_ = has_B_inv;
    B_ = B;
    has_B_ = has_B;
    law_ = nv_ == TASK;  // a redundant robot's law needs set_null()
  }

  // The terms of a redundant robot's law (nv > 5): the null-space motion
  // v0 = -null_damping v, v0[2:] -= null_stiffness (q_arm - rest)
  //                                 + limit_stiffness (q_arm - clip(q_arm, limit_lo, limit_hi)),
  // and the joints held at their URDF limits (hard_limits: velocity dampers with
  // k_v = omega_n, k_a = 4 omega_n, s = 0.01). The rest posture and the held joints are the
  // controller's state, which set_state() copies after each of its compute() calls.
  void set_null(double null_damping, double null_stiffness, double limit_stiffness,
                const VecRef& limit_lo, const VecRef& limit_hi, bool hard_limits,
                double omega_n, const VecRef& lower, const VecRef& upper) {
    const Eigen::Index n = nv_ - 2;
    if (limit_lo.size() != n || limit_hi.size() != n || lower.size() != n || upper.size() != n)
      throw std::invalid_argument("the null-space terms need nv - 2 entries each");
    kd_ = null_damping;
    kn_ = null_stiffness;
    kl_ = limit_stiffness;
    llo_ = limit_lo;
    lhi_ = limit_hi;
    hard_ = hard_limits;
    wn_ = omega_n;
    lo_ = lower;  // -inf / +inf for continuous joints
    hi_ = upper;
    law_ = true;
    redundant_ = true;
  }

  // The controller's state the law reads: its rest posture (has_rest false: not set yet,
  // rate() returns false) and the arm joints it holds (held, side +1 upper / -1 lower).
  void set_state(const VecRef& rest, bool has_rest, const std::vector<bool>& held,
                 const VecRef& side) {
    rest_ = rest;
    has_rest_ = has_rest;
    held_ = held;
    side_ = side;
    any_held_ = false;
    for (bool h : held_) any_held_ = any_held_ || h;
  }

  // ---- the genetic algorithm's evaluations (wmm.redundancy.problem)

  // The arm joints' columns in Pinocchio's v (Robot.indices.arm_idx_v), for J_arm.
  void set_arm_columns(const std::vector<int>& arm_iv) {
    if (static_cast<int>(arm_iv.size()) != nv_ - 2)
      throw std::invalid_argument("arm_iv must have nv - 2 entries");
    arm_iv_ = arm_iv;
  }

  // PlacementProblem.kinematics: the end-effector error |p_e - target| [m] and the arm's
  // manipulability (the product of J_arm's singular values) of each row of X (N, nq).
  void kinematics(const Eigen::Ref<const RowMat>& X, const Eigen::Vector3d& target,
                  Eigen::Ref<VectorXd> err, Eigen::Ref<VectorXd> manip) {
    check_ga(X.cols());
    Eigen::Vector3d p;
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      ee_point(X.row(i).transpose(), p, Ja_);
      err[i] = (p - target).norm();
      const VectorXd sv = Eigen::JacobiSVD<MatrixXd>(Ja_).singularValues();
      double w = 1.0;
      for (Eigen::Index k = 0; k < sv.size(); ++k) w *= sv[k];
      manip[i] = w;
    }
  }

  // PlacementRepair._do on X (N, nq) in place: up to `iterations` damped Newton steps of
  // the weighted least squares (W = diag(w_inv), LU) that move each row's end-effector onto
  // the target, each step clipped to [xl, xu], until |e| < tol.
  void repair(Eigen::Ref<RowMat> X, const Eigen::Vector3d& target, double tol,
              const VecRef& w_inv, double lam2, int iterations, const VecRef& xl,
              const VecRef& xu) {
    check_ga(X.cols());
    Eigen::Vector3d p;
    MatrixXd Jq = MatrixXd::Zero(3, nq_);
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      VectorXd x = X.row(i).transpose();
      for (int it = 0; it < iterations; ++it) {
        ee_point(x, p, Ja_);
        const Eigen::Vector3d e = target - p;
        if (e.dot(e) < tol * tol) break;
        // ee_configuration_jacobian_from: e_x, e_y, z x (p_e - p_c), then J_arm
        Jq.setZero();
        Jq(0, 0) = 1.0;
        Jq(1, 1) = 1.0;
        Jq(0, 2) = -(p[1] - x[1]);
        Jq(1, 2) = p[0] - x[0];
        Jq.rightCols(nq_ - 3) = Ja_;
        const MatrixXd JW = Jq * w_inv.asDiagonal();
        Eigen::Matrix3d G = JW * Jq.transpose();
        if (lam2 > 0.0) G.diagonal().array() += lam2;
        const Eigen::Vector3d y = Eigen::PartialPivLU<Eigen::Matrix3d>(G).solve(e);
        x = (x + JW.transpose() * y).cwiseMax(xl).cwiseMin(xu);
      }
      X.row(i) = x.transpose();
    }
  }

  int nq() const { return nq_; }
  int nv() const { return nv_; }

  // RobotKernel.task_terms: (X, J, drift, M, h, platform twist).
  nb::tuple terms(const VecRef& q, const VecRef& v, const VecRef& w) {
    compute_terms(q, v, w.data());
    return last_terms();
  }

  // The terms of the last evaluation (terms, rate or rate_held), as terms() returns them.
  nb::tuple last_terms() {
    Eigen::Vector3d tw;
    const pinocchio::Motion vel =
        pinocchio::getFrameVelocity(model_, data_, pc_, pinocchio::LOCAL_WORLD_ALIGNED);
    tw << vel.linear()[0], vel.linear()[1], vel.angular()[2];
    return nb::make_tuple(VectorXd(X_), RowMat(J_), VectorXd(drift_), RowMat(M_),
                          VectorXd(h_), VectorXd(tw));
  }

  // The closed loop's rate at y = [q, wheel angles, v] with the reference held ``s``
  // seconds past the sample (X_d, Xd_dot, Xd_ddot) to second order: writes
  // [H(q) v (Eq. 6), v_w, v_dot (Eq. 11)] into yd and the torque into tau; false where
  // the Python path must evaluate instead (nothing written then is meaningful).
  bool rate(const VecRef& y, const VecRef& Xd, const VecRef& Xd_dot, const VecRef& Xd_ddot,
            double s, Eigen::Ref<VectorXd> yd, Eigen::Ref<VectorXd> tau) {
    if (!law_) return false;
    const auto q = y.head(nq_);
    const auto w = y.segment(nq_, 2);
    const auto v = y.tail(nv_);
    compute_terms(q, v, w.data());
    Eigen::Matrix<double, TASK, 1> xd, xdd;
    const Eigen::Matrix<double, TASK, 1> a = Xd_ddot;
    if (s == 0.0) {
      xd = Xd;
      xdd = Xd_dot;
    } else {
      xd = Xd + s * Xd_dot + (0.5 * s * s) * a;
      xdd = Xd_dot + s * a;
    }
    const Eigen::Matrix<double, TASK, 1> X_dot = J_ * v;
    const Eigen::Matrix<double, TASK, 1> e = xd - X_;
    const Eigen::Matrix<double, TASK, 1> e_dot = xdd - X_dot;
    const Eigen::Matrix<double, TASK, 1> rhs =
        a + kv_.cwiseProduct(e_dot) + kp_.cwiseProduct(e) - drift_;
    // sigma_min(J) > sigma_threshold  <=>  J J^T - thr^2 I positive definite.
    Eigen::Matrix<double, TASK, TASK> G = J_ * J_.transpose();
    G.diagonal().array() -= thr2_;
    Eigen::LLT<Eigen::Matrix<double, TASK, TASK>> llt(G);
    if (llt.info() != Eigen::Success) return false;
    VectorXd v_dot_c;
    if (!redundant_) {
      const Eigen::Matrix<double, TASK, TASK> Jsq = J_;
      const Eigen::PartialPivLU<Eigen::Matrix<double, TASK, TASK>> lu(Jsq);
      v_dot_c = lu.solve(rhs);
    } else if (!redundant_law(q, v, rhs, v_dot_c)) {
      return false;
    }
    VectorXd t = M_ * v_dot_c + h_;
    if (has_Binv_) t = Binv_ * t;
    if (clip_ && (t.array().abs() > lim_.array()).any()) t = t.cwiseMax(-lim_).cwiseMin(lim_);
    if (!std::isfinite(t.squaredNorm())) return false;
    tau = t;
    return plant(q, v, t, yd);
  }

  // The plant's rate for a torque held over the step (the integrator's fallback).
  bool rate_held(const VecRef& y, const VecRef& tau, Eigen::Ref<VectorXd> yd) {
    const auto q = y.head(nq_);
    const auto w = y.segment(nq_, 2);
    const auto v = y.tail(nv_);
    compute_terms(q, v, w.data());
    return plant(q, v, tau, yd);
  }

 private:
  // Robot.full_configuration_unchecked into qf_ (w: the wheel angles, nullptr: zero).
  template <class Q>
  void fill_q(const Q& q, const double* w) {
    const double c = std::cos(q[2]), s = std::sin(q[2]);
    qf_[root_iq_] = q[0] - (c * pcx_ - s * pcy_);
    qf_[root_iq_ + 1] = q[1] - (s * pcx_ + c * pcy_);
    qf_[root_iq_ + 2] = c;
    qf_[root_iq_ + 3] = s;
    for (size_t k = 0; k < arm_iq_.size(); ++k) {
      const double x = q[3 + k];
      if (arm_cont_[k]) {
        qf_[arm_iq_[k]] = std::cos(x);
        qf_[arm_iq_[k] + 1] = std::sin(x);
      } else {
        qf_[arm_iq_[k]] = x;
      }
    }
    if (w == nullptr) {
      qf_[wr_iq_] = 1.0;
      qf_[wr_iq_ + 1] = 0.0;
      qf_[wl_iq_] = 1.0;
      qf_[wl_iq_ + 1] = 0.0;
      return;
    }
    const double ar = rs_ * w[0], al = ls_ * w[1];
    qf_[wr_iq_] = std::cos(ar);
    qf_[wr_iq_ + 1] = std::sin(ar);
    qf_[wl_iq_] = std::cos(al);
    qf_[wl_iq_ + 1] = std::sin(al);
  }

  template <class Q, class V>
  void compute_terms(const Q& q, const V& v, const double* w) {
    fill_q(q, w);
    vf_.noalias() = H_ * v;
    pinocchio::computeAllTerms(model_, data_, qf_, vf_);
    data_.M.triangularView<Eigen::StrictlyLower>() =
        data_.M.transpose().triangularView<Eigen::StrictlyLower>();
    const auto lwa = pinocchio::LOCAL_WORLD_ALIGNED;
    Jf_.setZero();
    Jp_.setZero();
    pinocchio::getFrameJacobian(model_, data_, ee_, lwa, Jf_);
    pinocchio::getFrameJacobian(model_, data_, pc_, lwa, Jp_);
    Jt_.topRows<3>() = Jf_.topRows<3>();
    Jt_.bottomRows<2>() = Jp_.topRows<2>();
    J_.noalias() = Jt_ * H_;
    M_.noalias() = Ht_ * data_.M * H_;
    h_.noalias() = Ht_ * data_.nle;
    X_.head<3>() = pinocchio::updateFramePlacement(model_, data_, ee_).translation();
    X_.tail<2>() = pinocchio::updateFramePlacement(model_, data_, pc_).translation().head<2>();
    drift_.head<3>() =
        pinocchio::getFrameClassicalAcceleration(model_, data_, ee_, lwa).linear();
    drift_.tail<2>() =
        pinocchio::getFrameClassicalAcceleration(model_, data_, pc_, lwa).linear().head<2>();
  }

  void check_ga(Eigen::Index cols) const {
    if (cols != nq_) throw std::invalid_argument("X must have nq columns");
    if (arm_iv_.empty()) throw std::invalid_argument("set_arm_columns() first");
  }

  // RobotKernel.ee_point: the end-effector position and the arm's position Jacobian.
  template <class Q>
  void ee_point(const Q& q, Eigen::Vector3d& p, MatrixXd& Ja) {
    fill_q(q, nullptr);
    pinocchio::computeJointJacobians(model_, data_, qf_);
    p = pinocchio::updateFramePlacement(model_, data_, ee_).translation();
    Jf_.setZero();
    pinocchio::getFrameJacobian(model_, data_, ee_, pinocchio::LOCAL_WORLD_ALIGNED, Jf_);
    Ja.resize(3, static_cast<Eigen::Index>(arm_iv_.size()));
    for (size_t k = 0; k < arm_iv_.size(); ++k) Ja.col(k) = Jf_.col(arm_iv_[k]).head<3>();
  }

  // damped_least_squares(J, b, lam2, null=x0, method="cholesky") of wmm.model.dls.
  static bool dls(const Eigen::Matrix<double, TASK, Eigen::Dynamic>& J,
                  const Eigen::Matrix<double, TASK, 1>& b, double lam2, const VectorXd& x0,
                  VectorXd& x) {
    Eigen::Matrix<double, TASK, TASK> G = J * J.transpose();
    if (lam2 > 0.0) G.diagonal().array() += lam2;
    Eigen::LLT<Eigen::Matrix<double, TASK, TASK>> llt(G);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::Matrix<double, TASK, 1> y = llt.solve(b);
    x = J.transpose() * y;
    const Eigen::Matrix<double, TASK, 1> Jx0 = J * x0;
    const Eigen::Matrix<double, TASK, 1> y0 = llt.solve(Jx0);
    x = x + x0 - J.transpose() * y0;
    return true;
  }

  // The law of a redundant robot away from singularities (lambda = 0): Python's
  // ComputedTorqueController._law with measured=False and _bound_by_limits(decide=False).
  template <class Q, class V>
  bool redundant_law(const Q& q, const V& v, const Eigen::Matrix<double, TASK, 1>& rhs,
                     VectorXd& v_dot) {
    if (!has_rest_) return false;
    const Eigen::Index n = nv_ - 2;
    VectorXd v0 = -kd_ * v;
    const VectorXd arm = q.tail(n);
    v0.tail(n) -= kn_ * (arm - rest_);
    v0.tail(n) -= kl_ * (arm - arm.cwiseMax(llo_).cwiseMin(lhi_));
    if (!dls(J_, rhs, 0.0, v0, v_dot)) return false;
    if (!hard_ || !any_held_) return true;
    // The held joints at the bound of the side they broke; the task on the others.
    const double kv = wn_, ka = 4.0 * wn_, s = 0.01;
    const VectorXd w = v.tail(n);
    Eigen::Matrix<double, TASK, Eigen::Dynamic> J_free = J_;
    VectorXd v0_free = v0;
    Eigen::Matrix<double, TASK, 1> b = rhs;
    Eigen::Matrix<double, TASK, 1> Jfixed = Eigen::Matrix<double, TASK, 1>::Zero();
    std::vector<std::pair<Eigen::Index, double>> fixed;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (!held_[k]) continue;
      const double a = side_[k] > 0 ? ka * (kv * (hi_[k] - s - arm[k]) - w[k])
                                    : ka * (-kv * (arm[k] - lo_[k] - s) - w[k]);
      fixed.emplace_back(2 + k, a);
    }
    for (const auto& [c, a] : fixed) Jfixed += J_.col(c) * a;
    b = rhs - Jfixed;
    for (const auto& [c, a] : fixed) {
      J_free.col(c).setZero();
      v0_free[c] = 0.0;
    }
    if (!dls(J_free, b, 0.0 + 1e-9, v0_free, v_dot)) return false;
    for (const auto& [c, a] : fixed) v_dot[c] = a;
    return true;
  }

  template <class Q, class V>
  bool plant(const Q& q, const V& v, const VectorXd& tau, Eigen::Ref<VectorXd> yd) {
    VectorXd rhs = has_B_ ? VectorXd(B_ * tau) : tau;
    rhs -= h_;
    Eigen::LLT<MatrixXd> llt(M_);
    if (llt.info() != Eigen::Success) return false;
    const double wr = v[0], wl = v[1];
    const double u = R_ / 2.0 * (wr + wl);
    const double om = R_ / (2.0 * b_) * (wr - wl);
    const double c = std::cos(q[2]), s = std::sin(q[2]);
    yd[0] = u * c - d_ * om * s;
    yd[1] = u * s + d_ * om * c;
    yd[2] = om;
    yd.segment(3, nv_ - 2) = v.tail(nv_ - 2);
    yd[nq_] = wr;
    yd[nq_ + 1] = wl;
    yd.tail(nv_) = llt.solve(rhs);
    return true;
  }

  pinocchio::Model model_;
  pinocchio::Data data_;
  MatrixXd H_, Ht_;
  int ee_, pc_, root_iq_;
  double pcx_, pcy_;
  std::vector<int> arm_iq_;
  std::vector<bool> arm_cont_;
  int wr_iq_, wl_iq_;
  double rs_, ls_, R_, b_, d_;
  int nq_ = 0, nv_ = 0;
  VectorXd qf_, vf_;
  MatrixXd Jf_, Jp_, Jt_;
  Eigen::Matrix<double, TASK, Eigen::Dynamic> J_;
  MatrixXd M_;
  VectorXd h_;
  Eigen::Matrix<double, TASK, 1> X_, drift_;
  VectorXd kp_, kv_, lim_;
  MatrixXd Binv_, B_;
  double thr2_ = 0.0;
  bool clip_ = false, has_Binv_ = false, has_B_ = false, law_ = false;
  // a redundant robot's law (set_null, set_state)
  bool redundant_ = false, hard_ = false, has_rest_ = false, any_held_ = false;
  double kd_ = 0.0, kn_ = 0.0, kl_ = 0.0, wn_ = 0.0;
  VectorXd llo_, lhi_, lo_, hi_, rest_, side_;
  std::vector<bool> held_;
  // the genetic algorithm's evaluations
  std::vector<int> arm_iv_;
  MatrixXd Ja_;
};

NB_MODULE(wmm_accel, m) {
  m.doc() = "wmm's closed-loop stage evaluation in one compiled call (wmm.model.compiled)";
  m.attr("__version__") = "0.1.0";
  // The Pinocchio the module was compiled against: wmm uses it only with the same version
  // (the model comes as Pinocchio's text archive).
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  nb::class_<StageKernel>(m, "StageKernel")
      .def(nb::init<const std::string&, const MatRef&, int, int, int, double, double,
                    const std::vector<int>&, const std::vector<bool>&, int, int, double,
                    double, double, double, double>())
      .def("set_law", &StageKernel::set_law)
      .def("set_null", &StageKernel::set_null)
      .def("set_state", &StageKernel::set_state)
      .def("set_arm_columns", &StageKernel::set_arm_columns)
      .def("kinematics", &StageKernel::kinematics)
      .def("repair", &StageKernel::repair)
      .def("terms", &StageKernel::terms)
      .def("last_terms", &StageKernel::last_terms)
      .def("rate", &StageKernel::rate)
      .def("rate_held", &StageKernel::rate_held)
      .def_prop_ro("nq", &StageKernel::nq)
      .def_prop_ro("nv", &StageKernel::nv);
}
