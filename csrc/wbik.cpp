// The diff-IK step: the same computations as WholeBodyIK.build / solve / _fallback /
// _integrate / _project_feet / _step_prescribed (ambit_lab/control/wbik.py), in that order.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/spatial/explog.hpp>

#include "daqp_dense.hpp"
#include "fast.hpp"

namespace ambit_fast {

namespace {
constexpr int N_X = 18;
constexpr int N_BODY = 8;
constexpr int N_LEG = 12;
constexpr int N_SLAB = 13;

/// (p_ref - p, log3(R_ref R^T)): the twist-like error that moves (R, p) toward the reference.
Vec6 pose_error(const Mat3& R_ref, const Vec3& p_ref, const Mat3& R, const Vec3& p) {
  Vec6 e;
  e.head<3>() = p_ref - p;
  const Mat3 R_err = R_ref * R.transpose();
  e.tail<3>() = pinocchio::log3(R_err);
  return e;
}

Mat4 mat4_at(const double* T) {
  return Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(T);
}

Mat3 quat_matrix(const Vec& q) {
  const Eigen::Quaterniond quat(Eigen::Vector4d(q.segment<4>(3)));
  return quat.toRotationMatrix();
}
}  // namespace

Wbik::Wbik(const std::string& model_text, WbikParams params)
    : model_(model_from_string(model_text)), data_(model_), p_(std::move(params)) {
  nv_ = model_.nv;
  if (p_.leg_v.size() != 12 || p_.waist_v.size() != 2 || p_.arm_v.size() != 10 ||
      p_.foot_ids.size() != 2 || p_.hand_ids.size() != 2 || p_.dirs.rows() != N_SLAB) {
    throw std::invalid_argument("Wbik: unexpected parameter sizes");
  }
  S_template_ = Mat::Zero(nv_, N_X);
  for (int i = 0; i < 2; ++i) S_template_(p_.waist_v[i], 6 + i) = 1.0;
  for (int i = 0; i < 10; ++i) S_template_(p_.arm_v[i], 8 + i) = 1.0;
  S_ = S_template_;
  s0_ = Vec::Zero(nv_);
  J_ = Mat::Zero(6, nv_);
  H_ = RowMat::Zero(N_X, N_X);
  f_ = Vec::Zero(N_X);
  lb_ = Vec::Zero(N_X);
  ub_ = Vec::Zero(N_X);
  x_ = Vec::Zero(N_X);
  q_home_arms_ = Vec::Zero(10);
}

void Wbik::reset(const std::array<Mat4, 2>& T_foot0, const Vec3& p_pelvis0,
                 const Mat3& R_pelvis0, const Mat4& T_home, const Eigen::Vector2d& waist_home,
                 const Vec& q_home_arms, const RowMat& A_poly, const Vec& b_poly) {
  for (int i = 0; i < 2; ++i) {
    T_foot0_[i] = pinocchio::SE3(Mat3(T_foot0[i].topLeftCorner<3, 3>()),
                                 Vec3(T_foot0[i].topRightCorner<3, 1>()));
  }
  p_pelvis0_ = p_pelvis0;
  R_pelvis0_ = R_pelvis0;
  T_home_ = T_home;
  waist_home_ = waist_home;
  q_home_arms_ = q_home_arms;
  A_poly_ = A_poly;
  b_poly_ = b_poly;
  v_pelvis_prev.setZero();
  const int rows = N_LEG + N_SLAB + static_cast<int>(b_poly.size());
  A_ = RowMat::Zero(rows, N_X);
  lbA_ = Vec::Zero(rows);
  ubA_ = Vec::Zero(rows);
  has_reset_ = true;
}

void Wbik::reduced_map() {
  const Mat3 Rt = data_.oMi[1].rotation().transpose();
  S_ = S_template_;
  s0_.setZero();
  S_.block<3, 3>(0, 0) = Rt;
  S_.block<3, 3>(3, 3) = Rt;
  const double gain = p_.foot_gain / p_.dt;
  for (int i = 0; i < 2; ++i) {
    const int fid = p_.foot_ids[i];
    J_.setZero();
    pinocchio::getFrameJacobian(model_, data_, fid, pinocchio::LOCAL, J_);
    Eigen::Matrix<double, 6, 7> rhs;
    rhs.leftCols<6>() = J_.leftCols<6>() * S_.topLeftCorner<6, 6>();
    rhs.col(6) = gain * pinocchio::log6(data_.oMf[fid].actInv(T_foot0_[i])).toVector();
    Mat6 J_leg;
    for (int c = 0; c < 6; ++c) J_leg.col(c) = J_.col(p_.leg_v[6 * i + c]);
    lu_[i].compute(J_leg);
    const auto& U = lu_[i].matrixLU();
    for (int c = 0; c < 6; ++c) {
      if (U(c, c) == 0.0) throw std::runtime_error("singular leg Jacobian");
    }
    const Eigen::Matrix<double, 6, 7> sol = lu_[i].solve(rhs);
    for (int r = 0; r < 6; ++r) {
      const int row = p_.leg_v[6 * i + r];
      S_.row(row).head<6>() = -sol.row(r).head<6>();
      s0_[row] = sol(r, 6);
    }
  }
}

int Wbik::solve_qp(int n_rows) {
  const int m = N_X + n_rows;
  bu_.resize(m);
  bl_.resize(m);
  bu_.head(N_X) = ub_;
  bl_.head(N_X) = lb_;
  bu_.tail(n_rows) = ubA_.head(n_rows);
  bl_.tail(n_rows) = lbA_.head(n_rows);
  sense_.assign(m, 0);
  lam_.resize(m);
  return daqp_dense(N_X, m, N_X, H_.data(), f_.data(), A_.data(), bu_.data(), bl_.data(),
                    sense_.data(), x_.data(), lam_.data());
}

WbikOut Wbik::step_qp(const Vec& q, const double* T_hands, const double* tw_hands, bool soft,
                      const Mat4& T_body, const Eigen::Vector2d& waist_body,
                      const Vec6& tw_body, const Eigen::Vector2d& waist_rate_body) {
  if (!has_reset_) throw std::runtime_error("FastWholeBodyIK.reset(q0) must be called before step()");
  const auto t0 = Clock::now();
  const double dt = p_.dt;
  pinocchio::computeJointJacobians(model_, data_, q);
  pinocchio::updateFramePlacements(model_, data_);
  reduced_map();
  // hand tasks, stacked with sqrt weights
  Eigen::Matrix<double, 12, N_X, Eigen::RowMajor> A_ee;
  Eigen::Matrix<double, 12, 1> b_ee;
  for (int i = 0; i < 2; ++i) {
    const int hid = p_.hand_ids[i];
    J_.setZero();
    pinocchio::getFrameJacobian(model_, data_, hid, pinocchio::LOCAL_WORLD_ALIGNED, J_);
    A_ee.block<6, 6>(6 * i, 0) = J_.leftCols<6>() * S_.topLeftCorner<6, 6>();
    for (int c = 0; c < 2; ++c) A_ee.block<6, 1>(6 * i, 6 + c) = J_.col(p_.waist_v[c]);
    for (int c = 0; c < 10; ++c) A_ee.block<6, 1>(6 * i, 8 + c) = J_.col(p_.arm_v[c]);
    const Mat4 T_ref = mat4_at(T_hands + 16 * i);
    const auto& oMf = data_.oMf[hid];
    const Vec6 e = pose_error(T_ref.topLeftCorner<3, 3>(), T_ref.topRightCorner<3, 1>(),
                              oMf.rotation(), oMf.translation());
    const Eigen::Map<const Vec6> tw(tw_hands + 6 * i);
    for (int r = 0; r < 6; ++r) {
      A_ee.row(6 * i + r) *= p_.ee_sqrt_w[r];
      b_ee[6 * i + r] = p_.ee_sqrt_w[r] * (tw[r] + p_.ee_gain[r] * e[r]);
    }
  }
  H_.setZero();
  H_.selfadjointView<Eigen::Lower>().rankUpdate(A_ee.transpose());
  H_.triangularView<Eigen::StrictlyUpper>() = H_.transpose();
  f_ = -(A_ee.transpose() * b_ee);

  // body: strategy following (soft) and posture toward the reference, all diagonal
  const Mat4& T_ref_body = soft ? T_body : T_home_;
  const Eigen::Vector2d& waist_ref = soft ? waist_body : waist_home_;
  const auto& oMp = data_.oMi[1];
  Eigen::Matrix<double, N_BODY, 1> e_body;
  e_body.head<6>() = pose_error(T_ref_body.topLeftCorner<3, 3>(),
                                T_ref_body.topRightCorner<3, 1>(), oMp.rotation(),
                                oMp.translation());
  for (int c = 0; c < 2; ++c) e_body[6 + c] = waist_ref[c] - q[p_.waist_q[c]];
  Vec diag = p_.motion_diag;
  if (soft) {
    const double ws = p_.w_strategy, k = p_.k_strategy;
    Eigen::Matrix<double, N_BODY, 1> target;
    target.head<6>() = tw_body;
    target.tail<2>() = waist_rate_body;
    target += k * e_body;
    diag.head<N_BODY>().array() += ws;
    f_.head<N_BODY>() -= ws * target;
  }
  const double kp = p_.k_posture;
  const Vec& w_post = p_.posture_diag;
  diag += w_post;
  f_.head<N_BODY>() -= (w_post.head<N_BODY>() * kp).cwiseProduct(e_body);
  for (int c = 0; c < 10; ++c) {
    f_[N_BODY + c] -= w_post[N_BODY + c] * kp * (q_home_arms_[c] - q[p_.arm_q[c]]);
  }
  H_.diagonal() += diag;

  // bounds on x: pelvis fence and angular cap, waist and arm joint limits
  const double a_stop = 0.5 * p_.c_inner * p_.a_pelvis_max;
  for (int j = 0; j < 3; ++j) {
    const double room_lo = std::max(q[j] - (p_pelvis0_[j] + p_.fence_lo[j]), 0.0);
    const double room_hi = std::max(p_pelvis0_[j] + p_.fence_hi[j] - q[j], 0.0);
    lb_[j] = -std::min(room_lo / dt, std::sqrt(2.0 * a_stop * room_lo));
    ub_[j] = std::min(room_hi / dt, std::sqrt(2.0 * a_stop * room_hi));
  }
  const Mat3 R_dev = oMp.rotation() * R_pelvis0_.transpose();
  const Vec3 r_dev = pinocchio::log3(R_dev);
  for (int j = 0; j < 3; ++j) {
    lb_[3 + j] = std::max(-p_.w_pelvis_max, (-p_.fence_rot[j] - r_dev[j]) / dt);
    ub_[3 + j] = std::min(p_.w_pelvis_max, (p_.fence_rot[j] - r_dev[j]) / dt);
    lb_[3 + j] = std::min(lb_[3 + j], ub_[3 + j]);
  }
  const int nj = nv_ - 6;
  Vec jlo(nj), jhi(nj);
  for (int j = 0; j < nj; ++j) {
    const double qj = q[7 + j];
    jlo[j] = std::max(-p_.v_max[j], (p_.q_lo[j] - qj) / dt) - s0_[6 + j];
    jhi[j] = std::min(p_.v_max[j], (p_.q_hi[j] - qj) / dt) - s0_[6 + j];
    jlo[j] = std::min(jlo[j], jhi[j]);
  }
  for (int c = 0; c < 2; ++c) {
    lb_[6 + c] = jlo[p_.waist_v[c] - 6];
    ub_[6 + c] = jhi[p_.waist_v[c] - 6];
  }
  for (int c = 0; c < 10; ++c) {
    lb_[8 + c] = jlo[p_.arm_v[c] - 6];
    ub_[8 + c] = jhi[p_.arm_v[c] - 6];
  }

  // general rows: leg joint limits, pelvis speed/acceleration slabs, CoM polygon
  for (int r = 0; r < N_LEG; ++r) {
    const int leg = p_.leg_v[r];
    A_.row(r) = S_.row(leg);
    lbA_[r] = jlo[leg - 6];
    ubA_[r] = jhi[leg - 6];
  }
  const double c_v = p_.c_inner * p_.v_pelvis_max;
  const double c_a = p_.c_inner * p_.a_pelvis_max * dt;
  const Eigen::Matrix<double, N_SLAB, 1> dprev = p_.dirs * v_pelvis_prev;
  for (int k = 0; k < N_SLAB; ++k) {
    const int r = N_LEG + k;
    A_.row(r).setZero();
    A_.row(r).head<3>() = p_.dirs.row(k);
    const double slab_lo = std::max(-c_v, dprev[k] - c_a);
    const double slab_hi = std::min(c_v, dprev[k] + c_a);
    lbA_[r] = std::min(slab_lo, slab_hi);
    ubA_[r] = slab_hi;
  }
  const Eigen::Matrix<double, 3, Eigen::Dynamic>& Jcom3 =
      pinocchio::jacobianCenterOfMass(model_, data_, q, false);
  const Eigen::Matrix<double, 2, Eigen::Dynamic> Jcom = Jcom3.topRows<2>();
  const Eigen::Vector2d com = data_.com[0].head<2>();
  const int K = static_cast<int>(b_poly_.size());
  const Vec room = (b_poly_ - A_poly_ * com).cwiseMax(0.0);
  const RowMat AJ = A_poly_ * Jcom;
  const RowMat poly_rows = AJ * S_;
  const Vec Js0 = Jcom * s0_;
  const Vec poly_s0 = A_poly_ * Js0;
  for (int k = 0; k < K; ++k) {
    const int r = N_LEG + N_SLAB + k;
    const double v_edge = std::min(room[k] / dt, std::sqrt(2.0 * a_stop * room[k]));
    A_.row(r) = poly_rows.row(k);
    ubA_[r] = v_edge - poly_s0[k];
    lbA_[r] = -1e9;
  }

  // solve, with the fallback of WholeBodyIK._fallback on an infeasible step
  const int n_rows = N_LEG + N_SLAB + K;
  const auto t1 = Clock::now();
  int status = solve_qp(n_rows);
  if (status < 1) {
    for (int k = 0; k < N_SLAB; ++k) {
      lbA_[N_LEG + k] = -c_v;
      ubA_[N_LEG + k] = c_v;
    }
    status = solve_qp(n_rows);
    if (status >= 1) {
      status = -1;
    } else {
      status = solve_qp(N_LEG + N_SLAB);
      if (status >= 1) {
        status = -2;
      } else {
        x_.setZero();
        status = -3;
      }
    }
  }
  const auto t2 = Clock::now();
  WbikOut out = integrate(q, status);
  timing = {seconds(t0, t1), seconds(t1, t2), seconds(t2, Clock::now())};
  return out;
}

WbikOut Wbik::integrate(const Vec& q, int status) {
  const double dt = p_.dt;
  WbikOut out;
  out.x = x_;
  out.v = S_ * x_ + s0_;
  v_pelvis_prev = x_.head<3>();
  out.q_next = q;
  out.q_next.tail(nv_ - 6) += out.v.tail(nv_ - 6) * dt;
  out.q_next.head<3>() += x_.head<3>() * dt;
  const Vec3 w_dt = x_.segment<3>(3) * dt;
  const Mat3 R = pinocchio::exp3(w_dt) * quat_matrix(q);
  out.q_next.segment<4>(3) = Eigen::Quaterniond(R).coeffs();
  project_feet(out.q_next);
  out.status = status;
  return out;
}

void Wbik::project_feet(Vec& q) {
  pinocchio::forwardKinematics(model_, data_, q);
  for (int i = 0; i < 2; ++i) {
    const int fid = p_.foot_ids[i];
    const Vec6 e =
        pinocchio::log6(pinocchio::updateFramePlacement(model_, data_, fid).actInv(T_foot0_[i]))
            .toVector();
    const Vec6 dq = lu_[i].solve(e);
    for (int r = 0; r < 6; ++r) q[p_.leg_v[6 * i + r] + 1] += dq[r];
  }
}

WbikOut Wbik::step_prescribed(const Vec& q, const double* T_hands, const double* tw_hands,
                              const Mat4& T_next, const Eigen::Vector2d& waist_next) {
  if (!has_reset_) throw std::runtime_error("FastWholeBodyIK.reset(q0) must be called before step()");
  const auto t0 = Clock::now();
  const double dt = p_.dt;
  pinocchio::computeJointJacobians(model_, data_, q);
  pinocchio::updateFramePlacements(model_, data_);
  reduced_map();
  x_.setZero();
  const Mat3 R_cur = quat_matrix(q);
  const Vec3 p_cur = q.head<3>();
  x_.head<6>() = pose_error(T_next.topLeftCorner<3, 3>(), T_next.topRightCorner<3, 1>(), R_cur,
                            p_cur) /
                 dt;
  for (int c = 0; c < 2; ++c) x_[6 + c] = (waist_next[c] - q[p_.waist_q[c]]) / dt;
  const Vec s_body = s0_ + S_.leftCols<N_BODY>() * x_.head<N_BODY>();
  const auto Sa = S_.rightCols<10>();
  Eigen::Matrix<double, 10, 10, Eigen::RowMajor> H = Eigen::Matrix<double, 10, 10>::Zero();
  Eigen::Matrix<double, 10, 1> f = Eigen::Matrix<double, 10, 1>::Zero();
  for (int i = 0; i < 2; ++i) {
    const int hid = p_.hand_ids[i];
    J_.setZero();
    pinocchio::getFrameJacobian(model_, data_, hid, pinocchio::LOCAL_WORLD_ALIGNED, J_);
    const Eigen::Matrix<double, 6, 10> JS = J_ * Sa;
    const Mat4 T_ref = mat4_at(T_hands + 16 * i);
    const auto& oMf = data_.oMf[hid];
    const Vec6 e = pose_error(T_ref.topLeftCorner<3, 3>(), T_ref.topRightCorner<3, 1>(),
                              oMf.rotation(), oMf.translation());
    const Eigen::Map<const Vec6> tw(tw_hands + 6 * i);
    Vec6 b;
    b.head<3>() = tw.head<3>() + p_.k_ee_pos * e.head<3>();
    b.tail<3>() = tw.tail<3>() + p_.k_ee_ori * e.tail<3>();
    b -= J_ * s_body;
    H += p_.w_ee_pos * JS.topRows<3>().transpose() * JS.topRows<3>() +
         p_.w_ee_ori * JS.bottomRows<3>().transpose() * JS.bottomRows<3>();
    f -= p_.w_ee_pos * JS.topRows<3>().transpose() * b.head<3>() +
         p_.w_ee_ori * JS.bottomRows<3>().transpose() * b.tail<3>();
  }
  const double kp = p_.k_posture;
  const double w_post = p_.w_post_arms;
  H.diagonal().array() += w_post + p_.w_motion_arms;
  for (int c = 0; c < 10; ++c) f[c] -= w_post * kp * (q_home_arms_[c] - q[p_.arm_q[c]]);
  Eigen::Matrix<double, 10, 1> lo, hi, xa, lam;
  for (int c = 0; c < 10; ++c) {
    const int j = p_.arm_v[c] - 6;
    const double qj = q[7 + j];
    lo[c] = std::max(-p_.v_max[j], (p_.q_lo[j] - qj) / dt);
    hi[c] = std::min(p_.v_max[j], (p_.q_hi[j] - qj) / dt);
    lo[c] = std::min(lo[c], hi[c]);
  }
  int sense[10] = {0};
  const auto t1 = Clock::now();
  const int status = daqp_dense(10, 10, 10, H.data(), f.data(), nullptr, hi.data(), lo.data(),
                                sense, xa.data(), lam.data());
  x_.tail<10>() = xa;
  const auto t2 = Clock::now();
  WbikOut out = integrate(q, status);
  timing = {seconds(t0, t1), seconds(t1, t2), seconds(t2, Clock::now())};
  return out;
}

}  // namespace ambit_fast
