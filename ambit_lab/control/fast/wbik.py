"""The diff-IK QP of :mod:`ambit_lab.control.wbik`, one compiled call per step."""

from __future__ import annotations

import numpy as np

from ambit_lab.control.config import MODES, Mode, WbikCfg
from ambit_lab.control.fast.extension import check_same_model, extension, model_text
from ambit_lab.control.wbik import BodyState, HandsRef, StepResult, WholeBodyIK
from ambit_lab.model import Robot


class FastWholeBodyIK(WholeBodyIK):
    """:class:`WholeBodyIK` with :meth:`reset` and :meth:`step` in C++ (same solution to
    round-off). The constants come from the Python constructor, the anchors from the Python
    :meth:`reset` (copied then: change ``home`` through :meth:`reset`); :meth:`build` and
    :meth:`solve` remain the Python ones, for inspection."""

    def __init__(self, robot: Robot, cfg: WbikCfg | None = None) -> None:
        super().__init__(robot, cfg)
        ext = extension()
        c = self.cfg
        p = ext.WbikParams()
        p.foot_ids, p.hand_ids = list(self.foot_ids), list(self.hand_ids)
        p.leg_v = [int(i) for i in self._legs]
        p.waist_v, p.arm_v = [int(i) for i in self.waist_v], [int(i) for i in self.arm_v]
        p.waist_q, p.arm_q = [int(i) for i in self.waist_q], [int(i) for i in self.arm_q]
        p.q_lo, p.q_hi, p.v_max = self.q_lo, self.q_hi, self.v_max
        p.dirs, p.c_inner = self.dirs, float(self.c_inner)
        p.posture_diag, p.motion_diag = self._posture_diag, self._motion_diag
        p.ee_sqrt_w, p.ee_gain = self._ee_sqrt_w, self._ee_gain
        p.fence_lo, p.fence_hi, p.fence_rot = self._fence_lo, self._fence_hi, self._fence_rot
        p.dt, p.w_strategy, p.k_strategy = c.dt_s, c.w_strategy, c.k_strategy_per_s
        p.k_posture = c.k_posture_per_s
        p.v_pelvis_max, p.a_pelvis_max = c.v_pelvis_max_mps, c.a_pelvis_max_mps2
        p.w_pelvis_max, p.foot_gain = c.w_pelvis_max_radps, c.foot_correction_gain
        p.w_ee_pos, p.w_ee_ori = c.w_ee_pos, c.w_ee_ori
        p.k_ee_pos, p.k_ee_ori = c.k_ee_pos_per_s, c.k_ee_ori_per_s
        p.w_post_arms = c.w_posture * c.posture_scale.arms
        p.w_motion_arms = c.w_motion.arms
        self._fast = ext.Wbik(model_text(self.model), p)
        check_same_model(self._fast, self.model)

    def __repr__(self) -> str:
        return f"FastWholeBodyIK(robot={self.robot.name!r}, dt_s={self.cfg.dt_s})"

    @property
    def v_pelvis_prev(self) -> np.ndarray:
        """Pelvis linear velocity of the previous step (3,) [m/s] (kept by the C++ side)."""
        fast = self.__dict__.get("_fast")
        return np.zeros(3) if fast is None else np.array(fast.v_pelvis_prev)

    @v_pelvis_prev.setter
    def v_pelvis_prev(self, value: np.ndarray) -> None:
        fast = self.__dict__.get("_fast")
        if fast is not None:  # the Python constructor sets it before the C++ side exists
            fast.v_pelvis_prev = np.asarray(value, dtype=float)

    def reset(self, q0: np.ndarray, home: BodyState | None = None) -> None:
        """As :meth:`WholeBodyIK.reset`; the anchors are copied to the C++ side."""
        super().reset(q0, home)
        assert self.home is not None and self._polygon is not None
        A_poly, b_poly = self._polygon
        self._fast.reset(
            [T.homogeneous for T in self.T_world_foot0],
            self.p_pelvis0,
            self.R_pelvis0,
            self.home.T_world_pelvis,
            self.home.waist_rad,
            self.q_home_arms,
            A_poly,
            b_poly,
        )

    def step(
        self,
        q: np.ndarray,
        hands: HandsRef,
        mode: Mode = "b1",
        body: BodyState | None = None,
        body_next: BodyState | None = None,
    ) -> StepResult:
        """As :meth:`WholeBodyIK.step` (same arguments, same result), in one C++ call."""
        fast = self._fast
        T_hands, tw_hands = hands.T_world_hand, hands.twist_world
        if mode == "b1":
            out = fast.step_b1(q, T_hands, tw_hands)
        elif mode == "soft":
            if body is None:
                raise ValueError("soft mode needs the plan's body state")
            T_body, waist, twist, rate = body
            out = fast.step_soft(q, T_hands, tw_hands, T_body, waist, twist, rate)
        elif mode in ("hard", "arms_only"):
            if body_next is None:
                raise ValueError(
                    f"{mode} mode needs body_next, the body reference of the next step"
                )
            out = fast.step_prescribed(
                q, T_hands, tw_hands, body_next.T_world_pelvis, body_next.waist_rad
            )
        else:
            raise ValueError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
        return StepResult(*out)
