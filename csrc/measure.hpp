// The per-step measurement of the simulation (see measure.cpp).
#pragma once

#include <string>

#include "fast.hpp"

namespace ambit_fast {

/// Number of values Measure::measure writes: CoM (3), hand position errors (2) [m], hand
/// orientation errors (2) [rad], feet positions (2 x 3) [m], cos of the pelvis tilt (1).
constexpr int kMeasureSize = 14;

class Measure {
 public:
  Measure(const std::string& model_text, IntVec hand_ids, IntVec foot_ids);
  /// Kinematics at q (nq,) against the hand targets T_hands (2, 4, 4) and the pelvis
  /// reference orientation (x, y, z, w): kMeasureSize values into out.
  void measure(const Vec& q, const double* T_hands, const double* quat_ref_xyzw, double* out);
  const pinocchio::Model& model() const { return model_; }

 private:
  pinocchio::Model model_;
  pinocchio::Data data_;
  IntVec hand_ids_, foot_ids_;
};

}  // namespace ambit_fast
