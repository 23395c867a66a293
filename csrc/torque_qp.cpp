// The torque QP: the same computations as TorqueQP.solve (ambit_lab/control/torque_qp.py).
#include <algorithm>
#include <stdexcept>

#include <Eigen/Geometry>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/spatial/explog.hpp>

#include "daqp_dense.hpp"
#include "fast.hpp"

namespace ambit_fast {

namespace {
constexpr int N_ROWS = 30;  // 6 base equalities + 24 torque rows

pinocchio::SE3 xyzquat_to_se3(const Vec& q) {
  const Eigen::Quaterniond quat(Eigen::Vector4d(q.segment<4>(3)));
  return pinocchio::SE3(quat.toRotationMatrix(), Vec3(q.head<3>()));
}
}  // namespace

TorqueQp::TorqueQp(const std::string& model_text, TorqueParams params)
    : model_(model_from_string(model_text)), data_(model_), p_(std::move(params)) {
  nv_ = model_.nv;
  nc_ = static_cast<int>(p_.corner_ids.size());
  nz_ = nv_ + 4 * nc_;
  if (nc_ != 8 || p_.foot_ids.size() != 2 || p_.diag_w.size() != nz_) {
    throw std::invalid_argument("TorqueQp: unexpected parameter sizes");
  }
  for (int k = 0; k < 4; ++k) G4_.middleCols<4>(4 * k) = p_.G;
  M_ = Mat::Zero(nv_, nv_);
  Jw_ = Mat::Zero(6, nv_);
  Jl_ = Mat::Zero(6, nv_);
  JcT_G_ = Mat::Zero(nv_, 4 * nc_);
}

void TorqueQp::reset(const std::array<Mat4, 2>& T_foot0) {
  for (int i = 0; i < 2; ++i) {
    T_foot0_[i] = pinocchio::SE3(Mat3(T_foot0[i].topLeftCorner<3, 3>()),
                                 Vec3(T_foot0[i].topRightCorner<3, 1>()));
  }
  has_active_ = false;
  active_.clear();
}

TorqueOut TorqueQp::solve(const Vec& q, const Vec& v, const Vec& q_ref, const Vec& v_ref,
                          const Vec* a_ref) {
  const auto t0 = Clock::now();
  const int nv = nv_, nz = nz_, nj = nv_ - 6;
  const Vec zero = Vec::Zero(nv);
  pinocchio::forwardKinematics(model_, data_, q, v, zero);
  pinocchio::computeJointJacobians(model_, data_, q);
  pinocchio::updateFramePlacements(model_, data_);
  M_ = pinocchio::crba(model_, data_, q);
  M_.triangularView<Eigen::StrictlyLower>() = M_.transpose();
  h_ = pinocchio::nonLinearEffects(model_, data_, q, v) + p_.damping.cwiseProduct(v);
  const Vec& a_ff = a_ref ? *a_ref : zero;
  const int n_rows = p_.hard_feet ? N_ROWS + 12 : N_ROWS;
  H_ = RowMat::Zero(nz, nz);
  g_ = Vec::Zero(nz);
  A_.resize(n_rows, nz);
  lo_.resize(n_rows);
  hi_.resize(n_rows);
  if (p_.hard_feet) A_.bottomRows<12>().setZero();

  // contact generalised forces through the pyramid edges, per foot
  for (int i = 0; i < 2; ++i) {
    const int fid = p_.foot_ids[i];
    Jw_.setZero();
    pinocchio::getFrameJacobian(model_, data_, fid, pinocchio::LOCAL_WORLD_ALIGNED, Jw_);
    const Vec3 p_foot = data_.oMf[fid].translation();
    Eigen::Matrix<double, 3, 16> C;
    for (int k = 0; k < 4; ++k) {
      const Vec3 r = data_.oMf[p_.corner_ids[4 * i + k]].translation() - p_foot;
      for (int j = 0; j < 4; ++j) C.col(4 * k + j) = r.cross(Vec3(p_.G.col(j)));
    }
    JcT_G_.middleCols<16>(16 * i) =
        Jw_.topRows<3>().transpose() * G4_ + Jw_.bottomRows<3>().transpose() * C;
    // foot task: stay on the initial pose (6-D, local frame)
    Jl_.setZero();
    pinocchio::getFrameJacobian(model_, data_, fid, pinocchio::LOCAL, Jl_);
    const Vec6 drift =
        pinocchio::getFrameAcceleration(model_, data_, fid, pinocchio::LOCAL).toVector();
    const Vec6 vel = pinocchio::getFrameVelocity(model_, data_, fid, pinocchio::LOCAL).toVector();
    const Vec6 e_f = pinocchio::log6(data_.oMf[fid].actInv(T_foot0_[i])).toVector();
    const Vec6 b = p_.kp_foot * e_f - p_.kd_foot * vel - drift;
    if (p_.hard_feet) {
      A_.block(N_ROWS + 6 * i, 0, 6, nv) = Jl_;
      lo_.segment<6>(N_ROWS + 6 * i) = b;
      hi_.segment<6>(N_ROWS + 6 * i) = b;
    } else {
      H_.topLeftCorner(nv, nv) += p_.w_foot * (Jl_.transpose() * Jl_);
      g_.head(nv) -= p_.w_foot * (Jl_.transpose() * b);
    }
  }

  // joints: PD toward the reference; pelvis: PD on the pose in the local frame
  Vec a_j(nj);
  for (int j = 0; j < nj; ++j) {
    a_j[j] = a_ff[6 + j] + p_.kp_joint * (q_ref[7 + j] - q[7 + j]) +
             p_.kd_joint * (v_ref[6 + j] - v[6 + j]);
  }
  const pinocchio::SE3 M_b = xyzquat_to_se3(q);
  const pinocchio::SE3 M_rel = M_b.actInv(xyzquat_to_se3(q_ref));
  const Vec6 e_b = pinocchio::log6(M_rel).toVector();
  const Vec6 v_ref_b = M_rel.act(pinocchio::Motion(Vec6(v_ref.head<6>()))).toVector();
  const Vec6 a_b = a_ff.head<6>() + p_.kp_pelvis * e_b + p_.kd_pelvis * (v_ref_b - v.head<6>());
  H_.diagonal() += p_.diag_w;
  g_.head<6>() -= p_.w_pelvis * a_b;
  g_.segment(6, nj) -= p_.w_joint * a_j;

  // rows: base equations (equalities), joint torque bounds
  A_.topLeftCorner(N_ROWS, nv) = M_;
  A_.topRightCorner(N_ROWS, 4 * nc_) = -JcT_G_;
  for (int r = 0; r < 6; ++r) lo_[r] = hi_[r] = -h_[r];
  for (int j = 0; j < nj; ++j) {
    lo_[6 + j] = -p_.tau_max[j] - h_[6 + j];
    hi_[6 + j] = p_.tau_max[j] - h_[6 + j];
  }
  lb_ = p_.lb;
  ub_ = p_.ub;
  const double T = p_.limit_horizon;
  for (int j = 0; j < nj; ++j) {
    const double qj = q[7 + j], vj = v[6 + j];
    const double a_hi = 2.0 * (p_.q_hi[j] - qj - vj * T) / (T * T);
    const double a_lo = 2.0 * (p_.q_lo[j] - qj - vj * T) / (T * T);
    lb_[6 + j] = std::min(a_lo, a_hi);
    ub_[6 + j] = a_hi;
  }
  const int m = nz + n_rows;
  sense_.assign(m, 0);
  for (int r = 0; r < 6; ++r) sense_[nz + r] = 5;
  if (p_.hard_feet) {
    for (int r = 0; r < 12; ++r) sense_[nz + N_ROWS + r] = 5;
  }
  if (has_active_) {
    for (int i : active_) sense_[i] |= 1;
  }
  bu_.resize(m);
  bl_.resize(m);
  bu_.head(nz) = ub_;
  bu_.tail(n_rows) = hi_;
  bl_.head(nz) = lb_;
  bl_.tail(n_rows) = lo_;
  z_.resize(nz);
  lam_.resize(m);
  const auto t1 = Clock::now();
  const int status = daqp_dense(nz, m, nz, H_.data(), g_.data(), A_.data(), bu_.data(),
                                bl_.data(), sense_.data(), z_.data(), lam_.data(),
                                p_.eq_reduction);
  const auto t2 = Clock::now();
  TorqueOut out;
  if (status < 1) {
    has_active_ = false;
    active_.clear();
    out.tau = Vec::Zero(nj);
    out.a = Vec::Zero(nv);
    out.f = RowMat::Zero(nc_, 3);
    out.status = status;
    timing = {seconds(t0, t1), seconds(t1, t2), seconds(t2, Clock::now())};
    return out;
  }
  active_.clear();
  for (int i = 0; i < m; ++i) {
    if (lam_[i] != 0.0 && sense_[i] != 5 && sense_[i] != 6) active_.push_back(i);
  }
  has_active_ = true;
  out.a = z_.head(nv);
  const Vec lam = z_.tail(4 * nc_);
  const Vec tau = M_.bottomRows(nj) * out.a + h_.tail(nj) - JcT_G_.bottomRows(nj) * lam;
  out.tau = tau.cwiseMax(-p_.tau_max).cwiseMin(p_.tau_max);
  out.f.resize(nc_, 3);
  for (int c = 0; c < nc_; ++c) out.f.row(c) = (p_.G * lam.segment<4>(4 * c)).transpose();
  out.status = status;
  timing = {seconds(t0, t1), seconds(t1, t2), seconds(t2, Clock::now())};
  return out;
}

}  // namespace ambit_fast
