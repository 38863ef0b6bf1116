// wmm_accel: wmm's hot evaluations in compiled calls (wmm.model.compiled).
//
// * StageKernel.rate: one stage of the adaptive integrator, what
//   wmm.model.kernel.RobotKernel.task_terms, wmm.control.ComputedTorqueController.torque
//   (Eqs. 21-24 away from singularities: J^-1 by LU for a square task Jacobian; for a wide
//   one the minimum-norm solve with the null-space motion and the held joints),
//   RobotKernel.solve_reduced (Eq. 11 by Cholesky) and wmm.sim.Simulator.rate (Eq. 6)
//   compute, with the same operations; since 0.3.0, with set_damping(), also the damped
//   inverse of a square task Jacobian below the singular-value threshold (the Python
//   law's variable damping, J^T (J J^T + lambda^2 I)^-1 by Cholesky). Where the Python law
//   would take another branch (a wide Jacobian below the threshold, a non-finite torque,
//   a mass matrix that is not positive definite) the call returns false and the caller
//   evaluates the Python path: the compiled path never decides anything the Python path
//   would decide differently (but at round-off from the threshold, where sigma_min's SVDs
//   differ in their last bits).
// * StageKernel.control: ComputedTorqueController.compute where it holds no joint (and,
//   for a wide Jacobian, is undamped): the step ends and recorded samples of the
//   adaptive integrator.
// * StageKernel.kinematics / repair: the genetic algorithm's per-candidate evaluations
//   (wmm.redundancy.problem.PlacementProblem.kinematics, PlacementRepair._do).
// * StageKernel.task_inverse, guard_predict (0.4.0): the route guide's joint guard's
//   kinematics (wmm.planning.limits.LimitGuard._terms, configuration_at): the task position
//   and the damped inverse of a square task Jacobian, and the Newton steps to the
//   configuration at the planner's point.
// * StageKernel.element_poses: the collision elements' world poses
//   (wmm.collision.RobotGeometry.element_poses).
// * advance_filter: the planner's reference filter (wmm.planning.generator), bit for bit.
// * FieldKernel.evaluate: the potential field's terms around its FCL queries
//   (wmm.planning.field.PotentialField.evaluate): the bodies' placement and attachment
//   weights, Eq. (13), the ground's Eq. (14) and the collision screen's lower bound
//   (wmm.collision.screen); the repulsion from the obstacles stays with python-fcl.
//
// The Pinocchio model is the one the Python side serialises (Pinocchio's text archive).
#include <nanobind/nanobind.h>
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/array.h>

#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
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

// An Eigen result handed to Python without a copy: moved to the heap, owned by a capsule
// (nanobind's default copies it through numpy.copy, a Python call per array).
inline nb::ndarray<nb::numpy, double> owned(VectorXd&& v) {
  auto* p = new VectorXd(std::move(v));
  nb::capsule owner(p, [](void* x) noexcept { delete static_cast<VectorXd*>(x); });
  return nb::ndarray<nb::numpy, double>(p->data(), {static_cast<size_t>(p->size())}, owner);
}
inline nb::ndarray<nb::numpy, double> owned(RowMat&& m) {
  auto* p = new RowMat(std::move(m));
  nb::capsule owner(p, [](void* x) noexcept { delete static_cast<RowMat*>(x); });
  return nb::ndarray<nb::numpy, double>(
      p->data(), {static_cast<size_t>(p->rows()), static_cast<size_t>(p->cols())}, owner);
}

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
    thr_ = sigma_threshold;
    thr2_ = sigma_threshold * sigma_threshold;
    clip_ = torque_limits;
    lim_ = torque_limit;
    Binv_ = B_inv;
    has_Binv_ = has_B_inv;
    B_ = B;
    has_B_ = has_B;
    law_ = nv_ == TASK;  // a redundant robot's law needs set_null()
  }

  // The damped inverse of a square J (nv == 5) where sigma_min(J) < sigma_threshold:
  // lambda^2 = lambda_max^2 (1 - (sigma_min / sigma_threshold)^2) (wmm.model.dls
  // variable_damping) and v_dot = J^T (J J^T + lambda^2 I)^-1 rhs (damped_least_squares,
  // method "cholesky"), as ComputedTorqueController._law. Until this is called (or with a
  // negative value) those states are handed back to the Python path, as before 0.3.0; a
  // redundant robot's damped states always are.
  void set_damping(double lambda_max2) { lam_max2_ = lambda_max2; }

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

  // ---- the collision elements' world poses (wmm.collision.RobotGeometry.element_poses)

  // The elements: each one's frame and its pose in that frame (origins: (n, 16), each row
  // a row-major 4 x 4 homogeneous matrix; identity: Python's "None", the frame's own pose).
  void set_elements(const std::vector<int>& frames, const Eigen::Ref<const RowMat>& origins,
                    const std::vector<bool>& identity) {
    if (origins.rows() != static_cast<Eigen::Index>(frames.size()) || origins.cols() != 16 ||
        identity.size() != frames.size())
      throw std::invalid_argument("origins must be (n_elements, 16), identity (n_elements,)");
    el_frames_ = frames;
    el_identity_ = identity;
    el_origins_.clear();
    for (Eigen::Index k = 0; k < origins.rows(); ++k) {
      Eigen::Matrix4d T;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) T(r, c) = origins(k, 4 * r + c);
      el_origins_.emplace_back(T);
    }
  }

  // The world pose of every element at q (framesForwardKinematics, then oMf[frame] * origin
  // as Pinocchio's SE3 product): rotations into R (n, 9) (row-major 3 x 3 each),
  // translations into p (n, 3); and the end-effector and platform-point positions into
  // X (5,) [x_e, y_e, z_e, x_c, y_c].
  void element_poses(const VecRef& q, Eigen::Ref<RowMat> R, Eigen::Ref<RowMat> p,
                     Eigen::Ref<VectorXd> X) {
    const Eigen::Index n = static_cast<Eigen::Index>(el_frames_.size());
    if (q.size() != nq_ || R.rows() != n || R.cols() != 9 || p.rows() != n || p.cols() != 3 ||
        X.size() != TASK)
      throw std::invalid_argument("element_poses: q (nq,), R (n, 9), p (n, 3), X (5,)");
    terms_valid_ = false;  // data_ now holds another configuration's kinematics
    fill_q(q, nullptr);
    pinocchio::framesForwardKinematics(model_, data_, qf_);
    for (Eigen::Index k = 0; k < n; ++k) {
      const pinocchio::SE3& oMf = data_.oMf[el_frames_[k]];
      const pinocchio::SE3 oMe = el_identity_[k] ? oMf : oMf * el_origins_[k];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R(k, 3 * r + c) = oMe.rotation()(r, c);
      p.row(k) = oMe.translation().transpose();
    }
    X.head<3>() = data_.oMf[ee_].translation();
    X.tail<2>() = data_.oMf[pc_].translation().head<2>();
  }

  // element_poses at every row of Q (N, nq): rotations into R (N n, 9), translations into
  // p (N n, 3), rows i n .. i n + n - 1 for Q's row i (the GA's batched clearances).
  void element_poses_rows(const Eigen::Ref<const RowMat>& Q, Eigen::Ref<RowMat> R,
                          Eigen::Ref<RowMat> p) {
    const Eigen::Index n = static_cast<Eigen::Index>(el_frames_.size());
    if (Q.cols() != nq_ || R.rows() != Q.rows() * n || R.cols() != 9 || p.rows() != Q.rows() * n ||
        p.cols() != 3)
      throw std::invalid_argument("element_poses_rows: Q (N, nq), R (N n, 9), p (N n, 3)");
    Eigen::Matrix<double, TASK, 1> X;
    for (Eigen::Index i = 0; i < Q.rows(); ++i)
      element_poses(Q.row(i).transpose(), R.middleRows(i * n, n), p.middleRows(i * n, n), X);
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

  // ---- the route guide's joint guard (wmm.planning.limits.LimitGuard)

  // LimitGuard._terms at q: the task position X (5,) and the inverse of the square task
  // Jacobian (nv == 5) from its SVD, damped below the singular-value threshold thr [m/rad]:
  // J^-1 = V diag(s / (s^2 + lambda^2)) U^T, lambda^2 = thr^2 max(0, 1 - (s_min / thr)^2)
  // where s_min < thr, else 0. The same numbers as the Python path to round-off (Eigen's
  // Jacobi SVD, not LAPACK's dgesdd).
  void task_inverse(const VecRef& q, double thr, Eigen::Ref<VectorXd> X,
                    Eigen::Ref<RowMat> Jinv) {
    if (nv_ != TASK) throw std::invalid_argument("task_inverse needs nv == 5 (a square J)");
    if (q.size() != nq_ || X.size() != TASK || Jinv.rows() != TASK || Jinv.cols() != TASK)
      throw std::invalid_argument("task_inverse: q (nq,), X (5,), Jinv (5, 5)");
    terms_valid_ = false;  // data_ now holds another configuration's kinematics
    fill_q(q, nullptr);
    pinocchio::computeJointJacobians(model_, data_, qf_);
    X.head<3>() = pinocchio::updateFramePlacement(model_, data_, ee_).translation();
    X.tail<2>() = pinocchio::updateFramePlacement(model_, data_, pc_).translation().head<2>();
    task_rows();
    using Mat5 = Eigen::Matrix<double, TASK, TASK>;
    const Mat5 J = Jt_ * H_;
    const Eigen::JacobiSVD<Mat5> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix<double, TASK, 1>& s = svd.singularValues();
    const double s_min = s[TASK - 1];
    double lam2 = 0.0;
    if (s_min < thr) {
      const double r = s_min / thr;
      lam2 = thr * thr * std::max(0.0, 1.0 - r * r);
    }
    const Eigen::Matrix<double, TASK, 1> f = s.array() / (s.array().square() + lam2);
    Jinv = svd.matrixV() * f.asDiagonal() * svd.matrixU().transpose();
  }

  // LimitGuard.configuration_at: the configuration the robot will have at the planner's
  // point Z (5,): from q with the arm at `first` (the first-order step, from X0 = X(q) and
  // Jinv0 = J^-1(q) of task_inverse), up to `steps` Newton steps q += H(q) J^-1(q) (Z - X(q))
  // (H: Eq. 6 for the platform, the identity for the arm), each kept only if it brings X(q)
  // nearer (a step across a singularity can overshoot). Into q_hat (nq,), and X(q_hat),
  // J^-1(q_hat) (task_inverse's) into X and Jinv.
  void guard_predict(const VecRef& q, const VecRef& X0, const Eigen::Ref<const RowMat>& Jinv0,
                     const VecRef& Z, const VecRef& first, double thr, int steps,
                     Eigen::Ref<VectorXd> q_hat, Eigen::Ref<VectorXd> X, Eigen::Ref<RowMat> Jinv) {
    if (nv_ != TASK) throw std::invalid_argument("guard_predict needs nv == 5 (a square J)");
    if (q.size() != nq_ || X0.size() != TASK || Jinv0.rows() != TASK || Jinv0.cols() != TASK ||
        Z.size() != TASK || first.size() != nq_ - 3 || q_hat.size() != nq_ || X.size() != TASK ||
        Jinv.rows() != TASK || Jinv.cols() != TASK)
      throw std::invalid_argument(
          "guard_predict: q (nq,), X0 (5,), Jinv0 (5, 5), Z (5,), first (nq - 3,), q_hat (nq,), "
          "X (5,), Jinv (5, 5)");
    Eigen::Matrix<double, TASK, 1> v = Jinv0 * (Z - X0);
    VectorXd qh = q;
    move(qh, v);
    qh.tail(nq_ - 3) = first;
    using Inv = Eigen::Matrix<double, TASK, TASK, Eigen::RowMajor>;  // task_inverse's layout
    Eigen::Matrix<double, TASK, 1> Xh;
    Inv Ih;
    task_inverse(qh, thr, Xh, Ih);
    Eigen::Matrix<double, TASK, 1> residual = Z - Xh;
    VectorXd trial(nq_);
    Eigen::Matrix<double, TASK, 1> Xt;
    Inv It;
    for (int k = 0; k < steps; ++k) {
      trial = qh;
      v = Ih * residual;
      move(trial, v);
      task_inverse(trial, thr, Xt, It);
      const Eigen::Matrix<double, TASK, 1> r_trial = Z - Xt;
      if (!(r_trial.squaredNorm() < residual.squaredNorm())) break;  // across a singularity
      qh = trial;
      residual = r_trial;
      Xh = Xt;
      Ih = It;
    }
    q_hat = qh;
    X = Xh;
    Jinv = Ih;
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
    return nb::make_tuple(owned(VectorXd(X_)), owned(RowMat(J_)), owned(VectorXd(drift_)),
                          owned(RowMat(M_)), owned(VectorXd(h_)), owned(VectorXd(tw)));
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
    Eigen::Matrix<double, TASK, 1> X_dot, e, e_dot;
    VectorXd v_dot_c;
    bool saturated = false;
    VectorXd t;
    double lam2 = 0.0;
    if (!law(q, v, Xd, Xd_dot, Xd_ddot, s, false, X_dot, e, e_dot, v_dot_c, t, saturated, lam2))
      return false;
    tau = t;
    return plant(q, v, t, yd);
  }

  // ComputedTorqueController.compute at y with the reference (X_d, Xd_dot, Xd_ddot): the
  // measured law (the SVD of J for sigma_min and the manipulability) and, for a redundant
  // robot with hard limits, the held joints decided (only where none would be held: the
  // call returns None otherwise, and where sigma_min is below the threshold, unless
  // set_damping() serves the square law there). Writes the closed loop's rate into yd and
  // returns (tau, X_dot, e, e_dot, v_dot, sigma_min, manipulability, saturated, lambda^2),
  // without lambda^2 where set_damping() was not called.
  nb::object control(const VecRef& y, const VecRef& Xd, const VecRef& Xd_dot,
                     const VecRef& Xd_ddot, Eigen::Ref<VectorXd> yd) {
    if (!law_) return nb::none();
    const auto q = y.head(nq_);
    const auto w = y.segment(nq_, 2);
    const auto v = y.tail(nv_);
    compute_terms(q, v, w.data());
    const VectorXd sv = Eigen::JacobiSVD<MatrixXd>(MatrixXd(J_)).singularValues();
    double manip = 1.0;
    for (Eigen::Index k = 0; k < sv.size(); ++k) manip *= sv[k];
    const double sigma_min = sv[sv.size() - 1];
    if (!std::isfinite(manip) || !std::isfinite(sigma_min)) return nb::none();
    // variable_damping: lambda > 0 (the damped inverse, Python's) exactly when sigma_min < thr
    double lam2 = 0.0;
    if (!(sigma_min >= thr_)) {
      if (!damps()) return nb::none();
      lam2 = damping(sigma_min);
    }
    Eigen::Matrix<double, TASK, 1> X_dot, e, e_dot;
    VectorXd v_dot_c, t;
    bool saturated = false;
    if (!law(q, v, Xd, Xd_dot, Xd_ddot, 0.0, true, X_dot, e, e_dot, v_dot_c, t, saturated, lam2))
      return nb::none();
    if (!plant(q, v, t, yd)) return nb::none();
    if (lam_max2_ < 0.0)  // set_damping() not called: 0.2.0's tuple, for a wmm that reads it
      return nb::make_tuple(owned(std::move(t)), owned(VectorXd(X_dot)), owned(VectorXd(e)),
                            owned(VectorXd(e_dot)), owned(std::move(v_dot_c)), sigma_min,
                            manip, saturated);
    return nb::make_tuple(owned(std::move(t)), owned(VectorXd(X_dot)), owned(VectorXd(e)),
                          owned(VectorXd(e_dot)), owned(std::move(v_dot_c)), sigma_min, manip,
                          saturated, lam2);
  }

 private:
  // Eqs. (21)-(24) at the terms of the last compute_terms(), the reference held s seconds
  // ahead; `decide`: compute()'s choice of held joints, here only its outcome "none held"
  // (false where a joint would be held). False where the Python law takes another branch.
  template <class Q, class V>
  bool law(const Q& q, const V& v, const VecRef& Xd, const VecRef& Xd_dot,
           const VecRef& Xd_ddot, double s, bool decide, Eigen::Matrix<double, TASK, 1>& X_dot,
           Eigen::Matrix<double, TASK, 1>& e, Eigen::Matrix<double, TASK, 1>& e_dot,
           VectorXd& v_dot_c, VectorXd& t, bool& saturated, double& lam2) {
    Eigen::Matrix<double, TASK, 1> xd, xdd;
    const Eigen::Matrix<double, TASK, 1> a = Xd_ddot;
    if (s == 0.0) {
      xd = Xd;
      xdd = Xd_dot;
    } else {
      xd = Xd + s * Xd_dot + (0.5 * s * s) * a;
      xdd = Xd_dot + s * a;
    }
    X_dot = J_ * v;
    e = xd - X_;
    e_dot = xdd - X_dot;
    const Eigen::Matrix<double, TASK, 1> rhs =
        a + kv_.cwiseProduct(e_dot) + kp_.cwiseProduct(e) - drift_;
    if (!decide) {  // torque(): sigma_min(J) > thr <=> J J^T - thr^2 I positive definite
      Eigen::Matrix<double, TASK, TASK> G = J_ * J_.transpose();
      G.diagonal().array() -= thr2_;
      Eigen::LLT<Eigen::Matrix<double, TASK, TASK>> llt(G);
      lam2 = 0.0;
      if (llt.info() != Eigen::Success) {  // Python: the SVD's sigma_min, variable_damping
        if (!damps()) return false;
        const double sigma_min = Eigen::JacobiSVD<MatrixXd>(MatrixXd(J_)).singularValues().minCoeff();
        if (!std::isfinite(sigma_min)) return false;
        lam2 = sigma_min < thr_ ? damping(sigma_min) : 0.0;
      }
    }  // control() (decide) passes the lambda^2 of its own SVD
    if (!redundant_ && lam2 > 0.0) {
      if (!dls(J_, rhs, lam2, VectorXd::Zero(nv_), v_dot_c)) return false;
    } else if (!redundant_) {
      const Eigen::Matrix<double, TASK, TASK> Jsq = J_;
      const Eigen::PartialPivLU<Eigen::Matrix<double, TASK, TASK>> lu(Jsq);
      v_dot_c = lu.solve(rhs);
    } else if (!redundant_law(q, v, rhs, v_dot_c, decide)) {
      return false;
    }
    t = M_ * v_dot_c + h_;
    if (has_Binv_) t = Binv_ * t;
    saturated = false;
    if (clip_ && (t.array().abs() > lim_.array()).any()) {
      saturated = true;
      t = t.cwiseMax(-lim_).cwiseMin(lim_);
    }
    return std::isfinite(t.squaredNorm());
  }

 public:

  // The plant's rate for a torque held over the step (the integrator's fallback).
  // The stages 1-6 of one Dormand-Prince 5(4) step of size h from (t, y), K (7, n_y) with
  // K[0] the rate at y (wmm.sim.adaptive's loop): stage i at y + h sum_{j<i} A[i, j] K[j]
  // and at the reference held (t + C[i] h) - t_sample past the sample (X_d, Xd_dot,
  // Xd_ddot), or with the torque tau_hold (held); the seventh at y_new, its torque into
  // tau. A (7, 7) and C (7,) the tableau (wmm.sim.dormand_prince). Returns the number of
  // stages done: 7, or i where stage i is to be evaluated by the Python path (rows < i of
  // K are the stages done).
  int dp_step(const VecRef& y, double h, Eigen::Ref<RowMat> K, const Eigen::Ref<const RowMat>& A,
              const VecRef& C, double t, double t_sample, const VecRef& Xd,
              const VecRef& Xd_dot, const VecRef& Xd_ddot, bool held, const VecRef& tau_hold,
              Eigen::Ref<VectorXd> y_new, Eigen::Ref<VectorXd> tau) {
    const Eigen::Index n = y.size();
    if (K.rows() != 7 || K.cols() != n || A.rows() != 7 || A.cols() != 7 || C.size() != 7 ||
        y_new.size() != n || tau.size() != nv_)
      throw std::invalid_argument("dp_step: K (7, n), A (7, 7), C (7,), y_new (n,), tau (nv,)");
    VectorXd yi(n), yd(n);
    for (int i = 1; i < 7; ++i) {
      for (Eigen::Index c = 0; c < n; ++c) {
        double acc = 0.0;
        for (int j = 0; j < i; ++j) acc += A(i, j) * K(j, c);
        yi[c] = y[c] + h * acc;
      }
      const double s = (t + C[i] * h) - t_sample;
      const bool ok = held ? rate_held(yi, tau_hold, yd) : rate(yi, Xd, Xd_dot, Xd_ddot, s, yd, tau);
      if (!ok) return i;
      K.row(i) = yd.transpose();
    }
    y_new = yi;
    if (held) tau = tau_hold;
    return 7;
  }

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
    // The same state as the last call (a step's last stage, then the step end's control):
    // the same terms, kept.
    if (terms_valid_ && (q.array() == cq_.array()).all() && (v.array() == cv_.array()).all() &&
        w[0] == cw_[0] && w[1] == cw_[1])
      return;
    terms_valid_ = false;
    fill_q(q, w);
    vf_.noalias() = H_ * v;
    pinocchio::computeAllTerms(model_, data_, qf_, vf_);
    data_.M.triangularView<Eigen::StrictlyLower>() =
        data_.M.transpose().triangularView<Eigen::StrictlyLower>();
    const auto lwa = pinocchio::LOCAL_WORLD_ALIGNED;
    task_rows();
    J_.noalias() = Jt_ * H_;
    M_.noalias() = Ht_ * data_.M * H_;
    h_.noalias() = Ht_ * data_.nle;
    X_.head<3>() = pinocchio::updateFramePlacement(model_, data_, ee_).translation();
    X_.tail<2>() = pinocchio::updateFramePlacement(model_, data_, pc_).translation().head<2>();
    drift_.head<3>() =
        pinocchio::getFrameClassicalAcceleration(model_, data_, ee_, lwa).linear();
    drift_.tail<2>() =
        pinocchio::getFrameClassicalAcceleration(model_, data_, pc_, lwa).linear().head<2>();
    cq_ = q;
    cv_ = v;
    cw_[0] = w[0];
    cw_[1] = w[1];
    terms_valid_ = true;
  }

  // q += H(q) v for v = [w_r, w_l, arm rates] (5,): Eq. (6) for the platform
  // (wmm.model.drive.DifferentialDrive.platform_rates), the identity for the arm. Only for
  // nv == 5 (three arm joints, nq == 6: guard_predict checks it before calling).
  void move(VectorXd& q, const Eigen::Matrix<double, TASK, 1>& v) const {
    const double u = R_ / 2.0 * (v[0] + v[1]);
    const double om = R_ / (2.0 * b_) * (v[0] - v[1]);
    const double c = std::cos(q[2]), s = std::sin(q[2]);
    q[0] += u * c - d_ * om * s;
    q[1] += u * s + d_ * om * c;
    q[2] += om;
    q.tail(nq_ - 3) += v.tail<TASK - 2>();
  }

  // The task rows of the end-effector's and the platform point's frame Jacobians
  // (world-aligned axes) into Jt_ (5, model.nv), from the joint Jacobians in data_.
  void task_rows() {
    const auto lwa = pinocchio::LOCAL_WORLD_ALIGNED;
    Jf_.setZero();
    Jp_.setZero();
    pinocchio::getFrameJacobian(model_, data_, ee_, lwa, Jf_);
    pinocchio::getFrameJacobian(model_, data_, pc_, lwa, Jp_);
    Jt_.topRows<3>() = Jf_.topRows<3>();
    Jt_.bottomRows<2>() = Jp_.topRows<2>();
  }

  void check_ga(Eigen::Index cols) const {
    if (cols != nq_) throw std::invalid_argument("X must have nq columns");
    if (arm_iv_.empty()) throw std::invalid_argument("set_arm_columns() first");
  }

  // RobotKernel.ee_point: the end-effector position and the arm's position Jacobian.
  template <class Q>
  void ee_point(const Q& q, Eigen::Vector3d& p, MatrixXd& Ja) {
    terms_valid_ = false;  // data_ now holds another configuration's kinematics
    fill_q(q, nullptr);
    pinocchio::computeJointJacobians(model_, data_, qf_);
    p = pinocchio::updateFramePlacement(model_, data_, ee_).translation();
    Jf_.setZero();
    pinocchio::getFrameJacobian(model_, data_, ee_, pinocchio::LOCAL_WORLD_ALIGNED, Jf_);
    Ja.resize(3, static_cast<Eigen::Index>(arm_iv_.size()));
    for (size_t k = 0; k < arm_iv_.size(); ++k) Ja.col(k) = Jf_.col(arm_iv_[k]).head<3>();
  }

  // Whether the damped square law is served here (set_damping; never for a redundant robot).
  bool damps() const { return !redundant_ && lam_max2_ >= 0.0; }
  // wmm.model.dls.variable_damping at sigma_min < sigma_threshold.
  double damping(double sigma_min) const {
    const double r = sigma_min / thr_;
    return lam_max2_ * (1.0 - r * r);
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
                     VectorXd& v_dot, bool decide) {
    if (!has_rest_) return false;
    const Eigen::Index n = nv_ - 2;
    VectorXd v0 = -kd_ * v;
    const VectorXd arm = q.tail(n);
    v0.tail(n) -= kn_ * (arm - rest_);
    v0.tail(n) -= kl_ * (arm - arm.cwiseMax(llo_).cwiseMin(lhi_));
    if (!dls(J_, rhs, 0.0, v0, v_dot)) return false;
    const double kv = wn_, ka = 4.0 * wn_, s = 0.01;
    const VectorXd w = v.tail(n);
    if (hard_ && decide) {  // _bound_by_limits(decide=True): served only if none breaks its bound
      for (Eigen::Index k = 0; k < n; ++k) {
        const double acc = v_dot[2 + k];
        const double a_hi = ka * (kv * (hi_[k] - s - arm[k]) - w[k]);
        const double a_lo = ka * (-kv * (arm[k] - lo_[k] - s) - w[k]);
        if (acc > a_hi || acc < a_lo) return false;
      }
      return true;
    }
    if (!hard_ || !any_held_) return true;
    // The held joints at the bound of the side they broke; the task on the others.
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
  // compute_terms' last state, whose terms are in X_, J_, drift_, M_, h_ and data_
  bool terms_valid_ = false;
  VectorXd cq_, cv_;
  double cw_[2] = {0.0, 0.0};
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
  double thr_ = 0.0, thr2_ = 0.0;
  double lam_max2_ = -1.0;  // < 0: the damped square law handed back (set_damping)
  bool clip_ = false, has_Binv_ = false, has_B_ = false, law_ = false;
  // a redundant robot's law (set_null, set_state)
  bool redundant_ = false, hard_ = false, has_rest_ = false, any_held_ = false;
  double kd_ = 0.0, kn_ = 0.0, kl_ = 0.0, wn_ = 0.0;
  VectorXd llo_, lhi_, lo_, hi_, rest_, side_;
  std::vector<bool> held_;
  // the collision elements
  std::vector<int> el_frames_;
  std::vector<bool> el_identity_;
  std::vector<pinocchio::SE3> el_origins_;
  // the genetic algorithm's evaluations
  std::vector<int> arm_iv_;
  MatrixXd Ja_;
};

// PathGenerator._integrate (wmm.planning.generator): the planner's reference filter and
// heading moved through the periods `dts` with the command u held, in semi-implicit Euler
// sub-steps with w h <= 0.05; the same operations in the same order as the Python floats'
// (and no fused multiply-add), so the same numbers to the last bit. Returns
// (moved, Z_p, X_d, Xd_dot, phi_d, Xd_ddot).
using Vec5 = std::array<double, 5>;
nb::tuple advance_filter(Vec5 z, Vec5 x, Vec5 xd, double phi, const Vec5& u,
                         const std::vector<double>& dts, double w, double d) {
  const double ww = w * w, w2 = 2.0 * w;
  bool moved = false;
  for (const double dt : dts) {
    if (dt == 0.0) continue;
    moved = true;
    const int n = std::max(1, static_cast<int>(std::ceil(dt * w / 0.05)));
    const double h = dt / n;
    const double hh = 0.5 * h;
    for (int k = 0; k < n; ++k) {
      Vec5 xd_new;
      for (int i = 0; i < 5; ++i) z[i] = z[i] + h * u[i];
      for (int i = 0; i < 5; ++i) {
        const double a = ww * (z[i] - x[i]) - w2 * xd[i];
        xd_new[i] = xd[i] + h * a;
      }
      for (int i = 0; i < 5; ++i) x[i] = x[i] + hh * (xd[i] + xd_new[i]);
      const double vx = 0.5 * (xd[3] + xd_new[3]);
      const double vy = 0.5 * (xd[4] + xd_new[4]);
      xd = xd_new;
      const double half = phi + 0.5 * h * (vy * std::cos(phi) - vx * std::sin(phi)) / d;
      phi += h * (vy * std::cos(half) - vx * std::sin(half)) / d;
    }
  }
  Vec5 xdd;
  for (int i = 0; i < 5; ++i) xdd[i] = ww * (z[i] - x[i]) - w2 * xd[i];
  return nb::make_tuple(moved, z, x, xd, phi, xdd);
}


// wmm.planning.field.PotentialField.evaluate without its FCL queries, for one robot
// geometry (its elements, bodies and ground shapes) and one scene (the screen's bounds).
// The same formulas as the Python path; round-off may differ (numpy's reductions).
class FieldKernel {
 public:
  // body (n_e,) body of each element; n_bodies; on_platform, arm (n_bodies,): the bodies
  // with weight 0 and those the ground repels; kind (n_e,) 0 sphere, 1 cylinder, 2 box,
  // 3 hull; shape (n_e, 3): sphere (r, -, -), cylinder (r, length/2, -), box (size/2);
  // hulls: per element its vertices (m, 3) (empty unless a hull); radii (n_e,): the
  // screen's balls; cyl (k, 5) [cx, cy, cz, r, h/2], box (k, 15) [c, R row-major, half],
  // ball (k, 4) [c, r].
  FieldKernel(const std::vector<int>& body, int n_bodies, const std::vector<bool>& on_platform,
              const std::vector<bool>& arm, const std::vector<int>& kind,
              const Eigen::Ref<const RowMat>& shape, const std::vector<RowMat>& hulls,
              const VecRef& radii, const Eigen::Ref<const RowMat>& cyl,
              const Eigen::Ref<const RowMat>& box, const Eigen::Ref<const RowMat>& ball)
      : body_(body), nb_(n_bodies), on_platform_(on_platform), arm_(arm), kind_(kind),
        shape_(shape), hulls_(hulls), radii_(radii), cyl_(cyl), box_(box), ball_(ball) {
    const size_t n = body_.size();
    if (kind_.size() != n || static_cast<size_t>(shape_.rows()) != n || hulls_.size() != n ||
        static_cast<size_t>(radii_.size()) != n || on_platform_.size() != static_cast<size_t>(nb_) ||
        arm_.size() != static_cast<size_t>(nb_))
      throw std::invalid_argument("FieldKernel: inconsistent element or body arrays");
    count_.assign(nb_, 0.0);
    for (int b : body_) count_.at(b) += 1.0;
    any_arm_ = std::find(arm_.begin(), arm_.end(), true) != arm_.end();
  }

  // params: [xi, m1, xi_ga, m2, D, eta, n, ground_rho_0]. Writes X (5,), w (n_bodies,),
  // R (n, 9) and the shifted translations p (n, 3), grad_att (5,), grad_ground (5,);
  // returns (U_att, ga_active, U_ground, ground_clearance, lower_bound).
  nb::tuple evaluate(StageKernel& k, const VecRef& q, const VecRef& X_plan, bool has_plan,
                     const VecRef& goal, const VecRef& ga_offset, bool has_ga,
                     const VecRef& params, Eigen::Ref<RowMat> R, Eigen::Ref<RowMat> p,
                     Eigen::Ref<VectorXd> X, Eigen::Ref<VectorXd> w,
                     Eigen::Ref<VectorXd> g_att, Eigen::Ref<VectorXd> g_gnd) {
    const Eigen::Index n = static_cast<Eigen::Index>(body_.size());
    if (w.size() != nb_ || g_att.size() != TASK || g_gnd.size() != TASK || goal.size() != TASK ||
        X_plan.size() != TASK || ga_offset.size() != 2 || params.size() != 8)
      throw std::invalid_argument("FieldKernel.evaluate: wrong array sizes");
    Eigen::Matrix<double, TASK, 1> Xq;
    k.element_poses(q, R, p, Xq);
    const double xi = params[0], m1 = params[1], xi_ga = params[2], m2 = params[3],
                 D = params[4], eta = params[5], rt_n = params[6], g_rho0 = params[7];
    // PotentialField._weights: each body's centre against the platform point
    std::vector<double> cx(nb_, 0.0), cy(nb_, 0.0);
    for (Eigen::Index e = 0; e < n; ++e) {
      cx[body_[e]] += p(e, 0);
      cy[body_[e]] += p(e, 1);
    }
    const double rx = Xq[0] - Xq[3], ry = Xq[1] - Xq[4];
    const double reach = std::max(std::sqrt(rx * rx + ry * ry), 1e-3);
    for (int b = 0; b < nb_; ++b) {
      const double dx = cx[b] / count_[b] - Xq[3], dy = cy[b] / count_[b] - Xq[4];
      w[b] = on_platform_[b] ? 0.0 : std::clamp(std::sqrt(dx * dx + dy * dy) / reach, 0.0, 1.0);
    }
    // PotentialField.place_bodies: each body moved with its point to X_plan
    X = Xq;
    if (has_plan) {
      X = X_plan;
      const double de[3] = {X[0] - Xq[0], X[1] - Xq[1], X[2] - Xq[2]};
      const double dc[3] = {X[3] - Xq[3], X[4] - Xq[4], 0.0};
      for (Eigen::Index e = 0; e < n; ++e) {
        const double we = w[body_[e]];
        for (int i = 0; i < 3; ++i) p(e, i) = p(e, i) + we * de[i] + (1.0 - we) * dc[i];
      }
    }
    // PotentialField.attraction: Eq. (13)
    double U_att = 0.0;
    g_att.setZero();
    U_att += attractive(X.data(), goal.data(), 3, xi, m1, g_att.data());
    U_att += attractive(X.data() + 3, goal.data() + 3, 2, xi, m1, g_att.data() + 3);
    bool active = false;
    if (has_ga) {
      const double qga[2] = {X[0] + ga_offset[0], X[1] + ga_offset[1]};
      const double gx = qga[0] - X[3], gy = qga[1] - X[4];
      if (std::sqrt(gx * gx + gy * gy) < D) {
        double g[2] = {0.0, 0.0};
        U_att += attractive(X.data() + 3, qga, 2, xi_ga, m2, g);
        for (int i = 0; i < 2; ++i) {
          g_att[3 + i] += g[i];
          g_att[i] -= g[i];
        }
        active = true;
      }
    }
    // PotentialField.ground_repulsion: Eq. (14) with the ground plane z = 0
    Eigen::Matrix<double, TASK, 1> diff = X - goal;
    const double rho_rt = diff.norm();
    double U_gnd = 0.0, ground = std::numeric_limits<double>::infinity();
    g_gnd.setZero();
    if (g_rho0 > 0.0 && any_arm_) {
      std::vector<double> height;
      heights(R, p, height);
      double c_rt = 0.0;
      for (int b = 0; b < nb_; ++b) {
        if (!arm_[b]) continue;
        ground = std::min(ground, height[b]);
        double value, d_rho, d_rt;
        repulsive(height[b], rho_rt, eta, g_rho0, rt_n, value, d_rho, d_rt);
        U_gnd += value;
        g_gnd[2] += w[b] * d_rho;
        c_rt += d_rt;
      }
      if (rho_rt > 0.0 && c_rt != 0.0) g_gnd += c_rt * diff / rho_rt;
    }
    // wmm.collision.screen: the least lower bound of an element-obstacle distance
    double lower = std::numeric_limits<double>::infinity();
    for (Eigen::Index e = 0; e < n; ++e) {
      const double px = p(e, 0), py = p(e, 1), pz = p(e, 2);
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index j = 0; j < cyl_.rows(); ++j) {
        const double radial = std::hypot(px - cyl_(j, 0), py - cyl_(j, 1)) - cyl_(j, 3);
        const double axial = std::abs(pz - cyl_(j, 2)) - cyl_(j, 4);
        const double out = std::hypot(std::max(radial, 0.0), std::max(axial, 0.0));
        best = std::min(best, out + std::min(std::max(radial, axial), 0.0));
      }
      for (Eigen::Index j = 0; j < box_.rows(); ++j) {
        const double d[3] = {px - box_(j, 0), py - box_(j, 1), pz - box_(j, 2)};
        double u[3], outside = 0.0, worst = -std::numeric_limits<double>::infinity();
        for (int i = 0; i < 3; ++i) {  // R^T d: column i of R
          const double l = box_(j, 3 + i) * d[0] + box_(j, 6 + i) * d[1] + box_(j, 9 + i) * d[2];
          u[i] = std::abs(l) - box_(j, 12 + i);
          outside += std::max(u[i], 0.0) * std::max(u[i], 0.0);
          worst = std::max(worst, u[i]);
        }
        best = std::min(best, std::sqrt(outside) + std::min(worst, 0.0));
      }
      for (Eigen::Index j = 0; j < ball_.rows(); ++j) {
        const double dx = px - ball_(j, 0), dy = py - ball_(j, 1), dz = pz - ball_(j, 2);
        best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz) - ball_(j, 3));
      }
      lower = std::min(lower, best - radii_[e]);
    }
    return nb::make_tuple(U_att, active, U_gnd, ground, lower);
  }

  // wmm.collision.ground_clearances: the least ground height of the bodies `bodies`
  // (n_bodies,) at every row of Q (N, nq) into out (N,) (inf where none is selected).
  void ground_rows(StageKernel& k, const Eigen::Ref<const RowMat>& Q,
                   const std::vector<bool>& bodies, Eigen::Ref<VectorXd> out) {
    const Eigen::Index n = static_cast<Eigen::Index>(body_.size());
    if (out.size() != Q.rows() || bodies.size() != static_cast<size_t>(nb_))
      throw std::invalid_argument("ground_rows: Q (N, nq), bodies (n_bodies,), out (N,)");
    RowMat R(n, 9), p(n, 3);
    Eigen::Matrix<double, TASK, 1> X;
    std::vector<double> height;
    for (Eigen::Index i = 0; i < Q.rows(); ++i) {
      k.element_poses(Q.row(i).transpose(), R, p, X);
      heights(R, p, height);
      double least = std::numeric_limits<double>::infinity();
      for (int b = 0; b < nb_; ++b)
        if (bodies[b]) least = std::min(least, height[b]);
      out[i] = least;
    }
  }

 private:
  // wmm.collision.ground_heights: each body's lowest point above z = 0 for the element
  // poses R (n, 9) and p (n, 3), into height (n_bodies,).
  template <class RM, class PM>
  void heights(const RM& R, const PM& p, std::vector<double>& height) const {
    height.assign(nb_, std::numeric_limits<double>::infinity());
    for (Eigen::Index e = 0; e < static_cast<Eigen::Index>(body_.size()); ++e) {
      const double z = p(e, 2);
      double d;
      switch (kind_[e]) {
        case 0: d = z - shape_(e, 0); break;
        case 1: {
          const double az = R(e, 8);
          d = z - shape_(e, 1) * std::abs(az) - shape_(e, 0) * std::sqrt(std::max(0.0, 1.0 - az * az));
          break;
        }
        case 2:
          d = z - (std::abs(R(e, 6)) * shape_(e, 0) + std::abs(R(e, 7)) * shape_(e, 1) +
                   std::abs(R(e, 8)) * shape_(e, 2));
          break;
        default: {
          const RowMat& V = hulls_[e];
          d = std::numeric_limits<double>::infinity();
          for (Eigen::Index j = 0; j < V.rows(); ++j)
            d = std::min(d, V(j, 0) * R(e, 6) + V(j, 1) * R(e, 7) + V(j, 2) * R(e, 8) + z);
        }
      }
      height[body_[e]] = std::min(height[body_[e]], d);
    }
  }

  // wmm.planning.potentials.attractive: 1/2 xi |d|^m, gradient -m/2 xi |d|^(m-2) d (d = tar - rob)
  static double attractive(const double* rob, const double* tar, int dim, double xi, double m,
                           double* grad) {
    double d[5], rr = 0.0;
    for (int i = 0; i < dim; ++i) {
      d[i] = tar[i] - rob[i];
      rr += d[i] * d[i];
    }
    const double r = std::sqrt(rr);
    if (r == 0.0) return 0.0;
    const double f = -0.5 * m * xi * std::pow(r, m - 2.0);
    for (int i = 0; i < dim; ++i) grad[i] += f * d[i];
    return 0.5 * xi * std::pow(r, m);
  }

  // wmm.planning.potentials.repulsive: Eq. (14) (corrected), floored at 1 mm
  static void repulsive(double rho, double rho_rt, double eta, double rho_0, double n,
                        double& value, double& d_rho, double& d_rt) {
    if (rho > rho_0) {
      value = d_rho = d_rt = 0.0;
      return;
    }
    rho = std::max(rho, 1e-3);
    const double g = 1.0 / rho - 1.0 / rho_0;
    const double rt_n = n != 0.0 ? std::pow(rho_rt, n) : 1.0;
    value = 0.5 * eta * g * g * rt_n;
    d_rho = -eta * g * rt_n / (rho * rho);
    d_rt = (n != 0.0 && rho_rt > 0.0) ? 0.5 * eta * g * g * n * std::pow(rho_rt, n - 1.0) : 0.0;
  }

  std::vector<int> body_;
  int nb_;
  std::vector<bool> on_platform_, arm_;
  std::vector<int> kind_;
  RowMat shape_;
  std::vector<RowMat> hulls_;
  VectorXd radii_;
  RowMat cyl_, box_, ball_;
  std::vector<double> count_;
  bool any_arm_ = false;
};

NB_MODULE(wmm_accel, m) {
  m.doc() = "wmm's closed-loop stage evaluation in one compiled call (wmm.model.compiled)";
  m.attr("__version__") = "0.4.0";
  // The Pinocchio the module was compiled against: wmm uses it only with the same version
  // (the model comes as Pinocchio's text archive).
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  m.def("advance_filter", &advance_filter);
  nb::class_<StageKernel>(m, "StageKernel")
      .def(nb::init<const std::string&, const MatRef&, int, int, int, double, double,
                    const std::vector<int>&, const std::vector<bool>&, int, int, double,
                    double, double, double, double>())
      .def("set_law", &StageKernel::set_law)
      .def("set_null", &StageKernel::set_null)
      .def("set_damping", &StageKernel::set_damping)
      .def("set_state", &StageKernel::set_state)
      .def("set_arm_columns", &StageKernel::set_arm_columns)
      .def("set_elements", &StageKernel::set_elements)
      .def("element_poses", &StageKernel::element_poses)
      .def("element_poses_rows", &StageKernel::element_poses_rows)
      .def("kinematics", &StageKernel::kinematics)
      .def("repair", &StageKernel::repair)
      .def("task_inverse", &StageKernel::task_inverse)
      .def("guard_predict", &StageKernel::guard_predict)
      .def("terms", &StageKernel::terms)
      .def("last_terms", &StageKernel::last_terms)
      .def("rate", &StageKernel::rate)
      .def("rate_held", &StageKernel::rate_held)
      .def("dp_step", &StageKernel::dp_step)
      .def("control", &StageKernel::control)
      .def_prop_ro("nq", &StageKernel::nq)
      .def_prop_ro("nv", &StageKernel::nv);
  nb::class_<FieldKernel>(m, "FieldKernel")
      .def(nb::init<const std::vector<int>&, int, const std::vector<bool>&,
                    const std::vector<bool>&, const std::vector<int>&,
                    const Eigen::Ref<const RowMat>&, const std::vector<RowMat>&, const VecRef&,
                    const Eigen::Ref<const RowMat>&, const Eigen::Ref<const RowMat>&,
                    const Eigen::Ref<const RowMat>&>())
      .def("evaluate", &FieldKernel::evaluate)
      .def("ground_rows", &FieldKernel::ground_rows);
}
