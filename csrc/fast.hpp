// The compiled fast path of the two control QPs: the whole-body diff-IK step
// (ambit_lab/control/wbik.py) and the torque QP (ambit_lab/control/torque_qp.py), line by line
// the same computations, on pinocchio's C++ API and DAQP's C API.
#pragma once

#include <array>
#include <chrono>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

namespace ambit_fast {

using Vec = Eigen::VectorXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Mat = Eigen::MatrixXd;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat4 = Eigen::Matrix4d;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using IntVec = std::vector<int>;

using Clock = std::chrono::steady_clock;

/// Wall times [s] of the parts of the last call: building the QP (kinematics included), the
/// DAQP solves, the rest (integration, foot projection, outputs).
struct Timing {
  double build_s = 0.0, solve_s = 0.0, rest_s = 0.0;
};

inline double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// Load a pinocchio model from ``pin.Model.saveToString()`` (boost text archive).
pinocchio::Model model_from_string(const std::string& text);

/// The constants of a diff-IK (WholeBodyIK's precomputed arrays and WbikCfg's numbers).
struct WbikParams {
  IntVec foot_ids, hand_ids;  // (2,), (2,) frame ids
  IntVec leg_v;               // (12,) v indices, left leg then right leg
  IntVec waist_v, arm_v;      // (2,), (10,) v indices
  IntVec waist_q, arm_q;      // (2,), (10,) q indices
  Vec q_lo, q_hi, v_max;      // (24,) [rad], [rad/s]
  RowMat dirs;                // (13, 3) slab directions
  double c_inner = 0.0;
  Vec posture_diag, motion_diag;  // (18,)
  Vec ee_sqrt_w, ee_gain;         // (6,)
  Vec fence_lo, fence_hi, fence_rot;  // (3,)
  double dt = 0.01, w_strategy = 0.0, k_strategy = 0.0, k_posture = 0.0;
  double v_pelvis_max = 0.0, a_pelvis_max = 0.0, w_pelvis_max = 0.0, foot_gain = 1.0;
  double w_ee_pos = 0.0, w_ee_ori = 0.0, k_ee_pos = 0.0, k_ee_ori = 0.0;
  double w_post_arms = 0.0, w_motion_arms = 0.0;
};

/// One diff-IK step's outcome (as StepResult).
struct WbikOut {
  Vec q_next, v, x;
  int status = 0;
};

class Wbik {
 public:
  Wbik(const std::string& model_text, WbikParams params);
  /// The per-episode anchors (WholeBodyIK.reset's state): foot poses (2, 4, 4), pelvis
  /// position and rotation, home pelvis pose and waist, home arm angles, shrunk polygon.
  void reset(const std::array<Mat4, 2>& T_foot0, const Vec3& p_pelvis0, const Mat3& R_pelvis0,
             const Mat4& T_home, const Eigen::Vector2d& waist_home, const Vec& q_home_arms,
             const RowMat& A_poly, const Vec& b_poly);
  /// b1 (soft = false; the body reference is home) or soft (body reference given).
  WbikOut step_qp(const Vec& q, const double* T_hands, const double* tw_hands, bool soft,
                  const Mat4& T_body, const Eigen::Vector2d& waist_body, const Vec6& tw_body,
                  const Eigen::Vector2d& waist_rate_body);
  /// hard / arms_only: pelvis and waist reach (T_next, waist_next) exactly.
  WbikOut step_prescribed(const Vec& q, const double* T_hands, const double* tw_hands,
                          const Mat4& T_next, const Eigen::Vector2d& waist_next);
  Vec3 v_pelvis_prev = Vec3::Zero();
  Timing timing;
  const pinocchio::Model& model() const { return model_; }

 private:
  void reduced_map();
  int solve_qp(int n_rows);
  WbikOut integrate(const Vec& q, int status);
  void project_feet(Vec& q);

  pinocchio::Model model_;
  pinocchio::Data data_;
  WbikParams p_;
  int nv_ = 0;
  std::array<pinocchio::SE3, 2> T_foot0_;
  Vec3 p_pelvis0_ = Vec3::Zero();
  Mat3 R_pelvis0_ = Mat3::Identity();
  Mat4 T_home_ = Mat4::Identity();
  Eigen::Vector2d waist_home_ = Eigen::Vector2d::Zero();
  Vec q_home_arms_;
  RowMat A_poly_;
  Vec b_poly_;
  bool has_reset_ = false;
  // scratch of one step
  Mat S_template_, S_;  // (nv, 18)
  Vec s0_;              // (nv,)
  Mat J_;               // (6, nv)
  std::array<Eigen::PartialPivLU<Mat6>, 2> lu_;
  RowMat H_, A_;        // (18, 18), (rows, 18)
  Vec f_, lb_, ub_, lbA_, ubA_, x_, bu_, bl_, lam_;
  std::vector<int> sense_;
};

/// The constants of a torque QP (TorqueQP's precomputed arrays and TorqueQpCfg's numbers).
struct TorqueParams {
  IntVec foot_ids;      // (2,)
  IntVec corner_ids;    // (8,) four per foot, left foot first
  Eigen::Matrix<double, 3, 4> G;  // pyramid edges (3, 4)
  Vec tau_max, q_lo, q_hi;        // (24,)
  Vec damping;                    // (nv,)
  Vec diag_w, lb, ub;             // (nz,)
  double kp_joint = 0, kd_joint = 0, kp_pelvis = 0, kd_pelvis = 0, kp_foot = 0, kd_foot = 0;
  double w_joint = 0, w_pelvis = 0, w_foot = 0, limit_horizon = 0.01;
  bool hard_feet = true;
  // DAQP's equality reduction: -1 off (the default here: about half the solve time for the
  // 18 equalities, same solution to ~1e-11), 0 automatic (what daqp.solve does)
  int eq_reduction = -1;
};

struct TorqueOut {
  Vec tau, a;
  RowMat f;  // (8, 3)
  int status = 0;
};

class TorqueQp {
 public:
  TorqueQp(const std::string& model_text, TorqueParams params);
  void reset(const std::array<Mat4, 2>& T_foot0);
  TorqueOut solve(const Vec& q, const Vec& v, const Vec& q_ref, const Vec& v_ref,
                  const Vec* a_ref);
  Timing timing;
  const pinocchio::Model& model() const { return model_; }

 private:
  pinocchio::Model model_;
  pinocchio::Data data_;
  TorqueParams p_;
  int nv_ = 0, nz_ = 0, nc_ = 8;
  std::array<pinocchio::SE3, 2> T_foot0_;
  Eigen::Matrix<double, 3, 16> G4_;
  std::vector<int> active_;
  bool has_active_ = false;
  // scratch
  Mat M_, Jw_, Jl_, JcT_G_;
  RowMat H_, A_;
  Vec h_, g_, lo_, hi_, lb_, ub_, z_, bu_, bl_, lam_;
  std::vector<int> sense_;
};

}  // namespace ambit_fast
