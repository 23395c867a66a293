// The per-step measurement of the simulation (see measure.cpp).
#pragma once

#include <string>

#include "fast.hpp"

namespace ambit_fast {

/// Number of values Measure writes to ``out``: CoM (3) [m], hand position errors (2) [m],
/// hand orientation errors (2) [rad], foot displacements from their initial positions (2) [m],
/// cos of the pelvis tilt against its reference (1), CoM margin to the support polygon (1) [m].
constexpr int kMeasureSize = 11;

/// Index maps between MuJoCo's qpos/qvel and pinocchio's q/v for the 24 joints.
struct MeasureParams {
  IntVec hand_ids, foot_ids;  // (2,), (2,) frame ids
  IntVec mj_qpos, mj_dof;     // (24,) MuJoCo addresses of the joints, config order
  IntVec pin_q, pin_v;        // (24,) pinocchio indices of the same joints
};

class Measure {
 public:
  Measure(const std::string& model_text, MeasureParams params);
  /// Anchor the feet (2, 3) [m] and the support polygon A p <= b (K, 2), (K,).
  void reset(const double* feet0, const RowMat& A_hull, const Vec& b_hull);
  /// Kinematics at q (nq,) against the hand targets (2, 4, 4) and the pelvis reference
  /// orientation (x, y, z, w): kMeasureSize values into out.
  void measure(const Vec& q, const double* T_hands, const double* quat_ref_xyzw, double* out);
  /// As measure, from MuJoCo's qpos (nq,) and qvel (nv,): also writes pinocchio's q and v.
  void measure_mj(const double* qpos, const double* qvel, const double* T_hands,
                  const double* quat_ref_xyzw, double* q_out, double* v_out, double* out);
  const pinocchio::Model& model() const { return model_; }

 private:
  pinocchio::Model model_;
  pinocchio::Data data_;
  MeasureParams p_;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> feet0_ = decltype(feet0_)::Zero();
  RowMat A_hull_;
  Vec b_hull_;
  Vec q_;
};

}  // namespace ambit_fast
