// nanobind bindings of the fast path (module ambit_lab.control.fast._fastqp).
// pinocchio first: it sets the boost MPL limits its joint variant needs
#include <pinocchio/fwd.hpp>
#include <sstream>
#include <stdexcept>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <pinocchio/serialization/model.hpp>

#include "fast.hpp"
#include "measure.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace ambit_fast {

pinocchio::Model model_from_string(const std::string& text) {
  pinocchio::Model model;
  model.loadFromString(text);
  return model;
}

}  // namespace ambit_fast

namespace {
using ambit_fast::Mat4;
using ambit_fast::Vec;
using Arr = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using OutArr = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using StepTuple = std::tuple<Vec, Vec, Vec, int>;

const double* checked(const Arr& a, size_t n, const char* what) {
  if (a.size() != n) {
    std::ostringstream msg;
    msg << what << ": expected " << n << " values, got " << a.size();
    throw std::invalid_argument(msg.str());
  }
  return a.data();
}

StepTuple as_tuple(ambit_fast::WbikOut&& o) {
  return {std::move(o.q_next), std::move(o.v), std::move(o.x), o.status};
}

/// (build, solve, rest) wall times [s] of the last call.
std::tuple<double, double, double> timing_tuple(const ambit_fast::Timing& t) {
  return {t.build_s, t.solve_s, t.rest_s};
}

std::vector<std::string> frame_names(const pinocchio::Model& model) {
  std::vector<std::string> names;
  for (const auto& f : model.frames) names.push_back(f.name);
  return names;
}
}  // namespace

NB_MODULE(_fastqp, m) {
  m.doc() = "Compiled diff-IK and torque QPs (pinocchio C++ + DAQP C), see ambit_lab.control.fast";

  nb::class_<ambit_fast::WbikParams>(m, "WbikParams")
      .def(nb::init<>())
      .def_rw("foot_ids", &ambit_fast::WbikParams::foot_ids)
      .def_rw("hand_ids", &ambit_fast::WbikParams::hand_ids)
      .def_rw("leg_v", &ambit_fast::WbikParams::leg_v)
      .def_rw("waist_v", &ambit_fast::WbikParams::waist_v)
      .def_rw("arm_v", &ambit_fast::WbikParams::arm_v)
      .def_rw("waist_q", &ambit_fast::WbikParams::waist_q)
      .def_rw("arm_q", &ambit_fast::WbikParams::arm_q)
      .def_rw("q_lo", &ambit_fast::WbikParams::q_lo)
      .def_rw("q_hi", &ambit_fast::WbikParams::q_hi)
      .def_rw("v_max", &ambit_fast::WbikParams::v_max)
      .def_rw("dirs", &ambit_fast::WbikParams::dirs)
      .def_rw("c_inner", &ambit_fast::WbikParams::c_inner)
      .def_rw("posture_diag", &ambit_fast::WbikParams::posture_diag)
      .def_rw("motion_diag", &ambit_fast::WbikParams::motion_diag)
      .def_rw("ee_sqrt_w", &ambit_fast::WbikParams::ee_sqrt_w)
      .def_rw("ee_gain", &ambit_fast::WbikParams::ee_gain)
      .def_rw("fence_lo", &ambit_fast::WbikParams::fence_lo)
      .def_rw("fence_hi", &ambit_fast::WbikParams::fence_hi)
      .def_rw("fence_rot", &ambit_fast::WbikParams::fence_rot)
      .def_rw("dt", &ambit_fast::WbikParams::dt)
      .def_rw("w_strategy", &ambit_fast::WbikParams::w_strategy)
      .def_rw("k_strategy", &ambit_fast::WbikParams::k_strategy)
      .def_rw("k_posture", &ambit_fast::WbikParams::k_posture)
      .def_rw("v_pelvis_max", &ambit_fast::WbikParams::v_pelvis_max)
      .def_rw("a_pelvis_max", &ambit_fast::WbikParams::a_pelvis_max)
      .def_rw("w_pelvis_max", &ambit_fast::WbikParams::w_pelvis_max)
      .def_rw("foot_gain", &ambit_fast::WbikParams::foot_gain)
      .def_rw("w_ee_pos", &ambit_fast::WbikParams::w_ee_pos)
      .def_rw("w_ee_ori", &ambit_fast::WbikParams::w_ee_ori)
      .def_rw("k_ee_pos", &ambit_fast::WbikParams::k_ee_pos)
      .def_rw("k_ee_ori", &ambit_fast::WbikParams::k_ee_ori)
      .def_rw("w_post_arms", &ambit_fast::WbikParams::w_post_arms)
      .def_rw("w_motion_arms", &ambit_fast::WbikParams::w_motion_arms);

  nb::class_<ambit_fast::Wbik>(m, "Wbik")
      .def(nb::init<const std::string&, ambit_fast::WbikParams>(), "model_text"_a, "params"_a)
      .def("reset", &ambit_fast::Wbik::reset, "T_foot0"_a, "p_pelvis0"_a, "R_pelvis0"_a,
           "T_home"_a, "waist_home"_a, "q_home_arms"_a, "A_poly"_a, "b_poly"_a)
      .def(
          "step_b1",
          [](ambit_fast::Wbik& w, const Vec& q, const Arr& T_hands, const Arr& tw_hands) {
            const Mat4 I = Mat4::Identity();
            return as_tuple(w.step_qp(q, checked(T_hands, 32, "T_world_hand"),
                                      checked(tw_hands, 12, "twist_world"), false, I,
                                      Eigen::Vector2d::Zero(), ambit_fast::Vec6::Zero(),
                                      Eigen::Vector2d::Zero()));
          },
          "q"_a, "T_hands"_a, "tw_hands"_a)
      .def(
          "step_soft",
          [](ambit_fast::Wbik& w, const Vec& q, const Arr& T_hands, const Arr& tw_hands,
             const Mat4& T_body, const Eigen::Vector2d& waist, const ambit_fast::Vec6& twist,
             const Eigen::Vector2d& waist_rate) {
            return as_tuple(w.step_qp(q, checked(T_hands, 32, "T_world_hand"),
                                      checked(tw_hands, 12, "twist_world"), true, T_body, waist,
                                      twist, waist_rate));
          },
          "q"_a, "T_hands"_a, "tw_hands"_a, "T_body"_a, "waist"_a, "twist"_a, "waist_rate"_a)
      .def(
          "step_prescribed",
          [](ambit_fast::Wbik& w, const Vec& q, const Arr& T_hands, const Arr& tw_hands,
             const Mat4& T_next, const Eigen::Vector2d& waist_next) {
            return as_tuple(w.step_prescribed(q, checked(T_hands, 32, "T_world_hand"),
                                              checked(tw_hands, 12, "twist_world"), T_next,
                                              waist_next));
          },
          "q"_a, "T_hands"_a, "tw_hands"_a, "T_next"_a, "waist_next"_a)
      .def_rw("v_pelvis_prev", &ambit_fast::Wbik::v_pelvis_prev)
      .def("timing", [](const ambit_fast::Wbik& w) { return timing_tuple(w.timing); })
      .def("frame_names", [](const ambit_fast::Wbik& w) { return frame_names(w.model()); })
      .def_prop_ro("nq", [](const ambit_fast::Wbik& w) { return w.model().nq; })
      .def_prop_ro("nv", [](const ambit_fast::Wbik& w) { return w.model().nv; });

  nb::class_<ambit_fast::TorqueParams>(m, "TorqueParams")
      .def(nb::init<>())
      .def_rw("foot_ids", &ambit_fast::TorqueParams::foot_ids)
      .def_rw("corner_ids", &ambit_fast::TorqueParams::corner_ids)
      .def_rw("G", &ambit_fast::TorqueParams::G)
      .def_rw("tau_max", &ambit_fast::TorqueParams::tau_max)
      .def_rw("q_lo", &ambit_fast::TorqueParams::q_lo)
      .def_rw("q_hi", &ambit_fast::TorqueParams::q_hi)
      .def_rw("damping", &ambit_fast::TorqueParams::damping)
      .def_rw("diag_w", &ambit_fast::TorqueParams::diag_w)
      .def_rw("lb", &ambit_fast::TorqueParams::lb)
      .def_rw("ub", &ambit_fast::TorqueParams::ub)
      .def_rw("kp_joint", &ambit_fast::TorqueParams::kp_joint)
      .def_rw("kd_joint", &ambit_fast::TorqueParams::kd_joint)
      .def_rw("kp_pelvis", &ambit_fast::TorqueParams::kp_pelvis)
      .def_rw("kd_pelvis", &ambit_fast::TorqueParams::kd_pelvis)
      .def_rw("kp_foot", &ambit_fast::TorqueParams::kp_foot)
      .def_rw("kd_foot", &ambit_fast::TorqueParams::kd_foot)
      .def_rw("w_joint", &ambit_fast::TorqueParams::w_joint)
      .def_rw("w_pelvis", &ambit_fast::TorqueParams::w_pelvis)
      .def_rw("w_foot", &ambit_fast::TorqueParams::w_foot)
      .def_rw("limit_horizon", &ambit_fast::TorqueParams::limit_horizon)
      .def_rw("hard_feet", &ambit_fast::TorqueParams::hard_feet)
      .def_rw("eq_reduction", &ambit_fast::TorqueParams::eq_reduction);

  nb::class_<ambit_fast::TorqueQp>(m, "TorqueQp")
      .def(nb::init<const std::string&, ambit_fast::TorqueParams>(), "model_text"_a, "params"_a)
      .def("reset", &ambit_fast::TorqueQp::reset, "T_foot0"_a)
      .def(
          "solve",
          [](ambit_fast::TorqueQp& t, const Vec& q, const Vec& v, const Vec& q_ref,
             const Vec& v_ref, std::optional<Vec> a_ref) {
            ambit_fast::TorqueOut o = t.solve(q, v, q_ref, v_ref, a_ref ? &*a_ref : nullptr);
            return std::make_tuple(std::move(o.tau), std::move(o.a), std::move(o.f), o.status);
          },
          "q"_a, "v"_a, "q_ref"_a, "v_ref"_a, "a_ref"_a = nb::none())
      .def("timing", [](const ambit_fast::TorqueQp& t) { return timing_tuple(t.timing); })
      .def("frame_names", [](const ambit_fast::TorqueQp& t) { return frame_names(t.model()); })
      .def_prop_ro("nq", [](const ambit_fast::TorqueQp& t) { return t.model().nq; })
      .def_prop_ro("nv", [](const ambit_fast::TorqueQp& t) { return t.model().nv; });

  nb::class_<ambit_fast::MeasureParams>(m, "MeasureParams")
      .def(nb::init<>())
      .def_rw("hand_ids", &ambit_fast::MeasureParams::hand_ids)
      .def_rw("foot_ids", &ambit_fast::MeasureParams::foot_ids)
      .def_rw("mj_qpos", &ambit_fast::MeasureParams::mj_qpos)
      .def_rw("mj_dof", &ambit_fast::MeasureParams::mj_dof)
      .def_rw("pin_q", &ambit_fast::MeasureParams::pin_q)
      .def_rw("pin_v", &ambit_fast::MeasureParams::pin_v);

  nb::class_<ambit_fast::Measure>(m, "Measure")
      .def(nb::init<const std::string&, ambit_fast::MeasureParams>(), "model_text"_a, "params"_a)
      .def(
          "reset",
          [](ambit_fast::Measure& me, const Arr& feet0, const ambit_fast::RowMat& A_hull,
             const Vec& b_hull) { me.reset(checked(feet0, 6, "feet0"), A_hull, b_hull); },
          "feet0"_a, "A_hull"_a, "b_hull"_a)
      .def(
          "measure",
          [](ambit_fast::Measure& me, const Vec& q, const Arr& T_hands, const Arr& quat_ref,
             OutArr out) {
            if (out.size() != ambit_fast::kMeasureSize) {
              throw std::invalid_argument("Measure.measure: out must hold 11 values");
            }
            me.measure(q, checked(T_hands, 32, "T_world_hand"), checked(quat_ref, 4, "quat_ref"),
                       out.data());
          },
          "q"_a, "T_hands"_a, "quat_ref"_a, "out"_a)
      .def(
          "measure_mj",
          [](ambit_fast::Measure& me, const Arr& qpos, const Arr& qvel, const Arr& T_hands,
             const Arr& quat_ref, OutArr q_out, OutArr v_out, OutArr out) {
            const auto nq = static_cast<size_t>(me.model().nq);
            const auto nv = static_cast<size_t>(me.model().nv);
            if (out.size() != ambit_fast::kMeasureSize || q_out.size() != nq ||
                v_out.size() != nv) {
              throw std::invalid_argument("Measure.measure_mj: out (11,), q_out (nq,), v_out (nv,)");
            }
            me.measure_mj(checked(qpos, nq, "qpos"), checked(qvel, nv, "qvel"),
                          checked(T_hands, 32, "T_world_hand"), checked(quat_ref, 4, "quat_ref"),
                          q_out.data(), v_out.data(), out.data());
          },
          "qpos"_a, "qvel"_a, "T_hands"_a, "quat_ref"_a, "q_out"_a, "v_out"_a, "out"_a)
      .def("frame_names", [](const ambit_fast::Measure& me) { return frame_names(me.model()); })
      .def_prop_ro("nq", [](const ambit_fast::Measure& me) { return me.model().nq; })
      .def_prop_ro("nv", [](const ambit_fast::Measure& me) { return me.model().nv; });
}
