// What the simulation measures at every control step, on pinocchio's C++ API: the centre of
// mass, the hand errors against their targets, the feet positions and the pelvis tilt
// against its reference (ambit_lab/control/simulation.py, Simulation._measure).
#include "measure.hpp"

#include <cmath>
#include <stdexcept>

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/spatial/explog.hpp>

namespace ambit_fast {

Measure::Measure(const std::string& model_text, IntVec hand_ids, IntVec foot_ids)
    : model_(model_from_string(model_text)),
      data_(model_),
      hand_ids_(std::move(hand_ids)),
      foot_ids_(std::move(foot_ids)) {
  if (hand_ids_.size() != 2 || foot_ids_.size() != 2) {
    throw std::invalid_argument("Measure: two hand frames and two foot frames");
  }
}

void Measure::measure(const Vec& q, const double* T_hands, const double* quat_ref_xyzw,
                      double* out) {
  const Vec3 com = pinocchio::centerOfMass(model_, data_, q, false);  // forward kinematics
  pinocchio::updateFramePlacements(model_, data_);
  for (int i = 0; i < 3; ++i) out[i] = com[i];
  for (int h = 0; h < 2; ++h) {
    // T_hands: (2, 4, 4) row-major
    const double* T = T_hands + 16 * h;
    Mat3 R_ref;
    Vec3 p_ref;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_ref(r, c) = T[4 * r + c];
      p_ref[r] = T[4 * r + 3];
    }
    const pinocchio::SE3& M = data_.oMf[hand_ids_[h]];
    out[3 + h] = (p_ref - M.translation()).norm();
    const Mat3 R_err = R_ref * M.rotation().transpose();
    out[5 + h] = pinocchio::log3(R_err).norm();
  }
  for (int f = 0; f < 2; ++f) {
    const Vec3& p = data_.oMf[foot_ids_[f]].translation();
    for (int i = 0; i < 3; ++i) out[7 + 3 * f + i] = p[i];
  }
  // cos of the angle between the measured pelvis orientation and the reference
  const Eigen::Quaterniond quat(quat_ref_xyzw[3], quat_ref_xyzw[0], quat_ref_xyzw[1],
                                quat_ref_xyzw[2]);
  const Mat3 R_tilt = data_.oMi[1].rotation().transpose() * quat.toRotationMatrix();
  out[13] = 0.5 * (R_tilt.trace() - 1.0);
}

}  // namespace ambit_fast
