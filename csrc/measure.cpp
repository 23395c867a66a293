// What the simulation measures at every control step, on pinocchio's C++ API: the centre of
// mass and its support margin, the hand errors against their targets, the feet displacements
// and the pelvis tilt against its reference (ambit_lab/control/simulation.py,
// Simulation._measure, whose Python branch is the reference).
#include "measure.hpp"

#include <cmath>
#include <stdexcept>

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/spatial/explog.hpp>

namespace ambit_fast {

Measure::Measure(const std::string& model_text, MeasureParams params)
    : model_(model_from_string(model_text)), data_(model_), p_(std::move(params)) {
  if (p_.hand_ids.size() != 2 || p_.foot_ids.size() != 2) {
    throw std::invalid_argument("Measure: two hand frames and two foot frames");
  }
  if (p_.mj_qpos.size() != p_.pin_q.size() || p_.mj_dof.size() != p_.pin_v.size()) {
    throw std::invalid_argument("Measure: index maps of different lengths");
  }
  q_ = Vec::Zero(model_.nq);
}

void Measure::reset(const double* feet0, const RowMat& A_hull, const Vec& b_hull) {
  for (int i = 0; i < 6; ++i) feet0_.data()[i] = feet0[i];
  A_hull_ = A_hull;
  b_hull_ = b_hull;
}

void Measure::measure(const Vec& q, const double* T_hands, const double* quat_ref_xyzw,
                      double* out) {
  const Vec3 com = pinocchio::centerOfMass(model_, data_, q, false);  // forward kinematics
  pinocchio::updateFramePlacements(model_, data_);
  for (int i = 0; i < 3; ++i) out[i] = com[i];
  for (int h = 0; h < 2; ++h) {
    const double* T = T_hands + 16 * h;  // (2, 4, 4) row-major
    Mat3 R_ref;
    Vec3 p_ref;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_ref(r, c) = T[4 * r + c];
      p_ref[r] = T[4 * r + 3];
    }
    const pinocchio::SE3& M = data_.oMf[p_.hand_ids[h]];
    out[3 + h] = (p_ref - M.translation()).norm();
    const Mat3 R_err = R_ref * M.rotation().transpose();
    out[5 + h] = pinocchio::log3(R_err).norm();
  }
  for (int f = 0; f < 2; ++f) {
    out[7 + f] = (data_.oMf[p_.foot_ids[f]].translation() - feet0_.row(f).transpose()).norm();
  }
  const Eigen::Quaterniond quat(quat_ref_xyzw[3], quat_ref_xyzw[0], quat_ref_xyzw[1],
                                quat_ref_xyzw[2]);
  const Mat3 R_tilt = data_.oMi[1].rotation().transpose() * quat.toRotationMatrix();
  out[9] = 0.5 * (R_tilt.trace() - 1.0);
  double margin = INFINITY;
  for (Eigen::Index i = 0; i < A_hull_.rows(); ++i) {
    margin = std::min(margin, b_hull_[i] - A_hull_(i, 0) * com[0] - A_hull_(i, 1) * com[1]);
  }
  out[10] = margin;
}

void Measure::measure_mj(const double* qpos, const double* qvel, const double* T_hands,
                         const double* quat_ref_xyzw, double* q_out, double* v_out,
                         double* out) {
  // MuJoCo (w, x, y, z) -> pinocchio (x, y, z, w); joints through the index maps
  for (int i = 0; i < 3; ++i) q_[i] = qpos[i];
  q_[3] = qpos[4];
  q_[4] = qpos[5];
  q_[5] = qpos[6];
  q_[6] = qpos[3];
  for (size_t j = 0; j < p_.pin_q.size(); ++j) q_[p_.pin_q[j]] = qpos[p_.mj_qpos[j]];
  measure(q_, T_hands, quat_ref_xyzw, out);
  for (Eigen::Index i = 0; i < model_.nq; ++i) q_out[i] = q_[i];
  // the free joint's linear velocity: world axes in MuJoCo, the pelvis's in pinocchio
  const Vec3 v_world(qvel[0], qvel[1], qvel[2]);
  const Vec3 v_body = data_.oMi[1].rotation().transpose() * v_world;
  for (int i = 0; i < 3; ++i) v_out[i] = v_body[i];
  for (int i = 3; i < 6; ++i) v_out[i] = qvel[i];
  for (size_t j = 0; j < p_.pin_v.size(); ++j) v_out[p_.pin_v[j]] = qvel[p_.mj_dof[j]];
}

}  // namespace ambit_fast
