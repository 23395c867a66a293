"""The whole-body differential-IK QP (paper Sec. IV-D).

At every control step a QP over the 18 reduced velocities

    x = (pelvis twist in world axes (6): v [m/s], omega [rad/s]; waist rates (2); arm rates (10))

The legs are eliminated by the fixed-feet constraint: for each leg, ``J_foot,leg qd_leg +
J_foot,base v_base = e_foot / dt`` (``e_foot``: the foot's drift from its initial pose, removed
in one step), so the full velocity is affine in x, ``v = S x + s0``, and the feet stay where they
were to round-off. Tasks (weighted least squares on velocity residuals): hand position and
orientation (feed-forward target twist + gain on the pose error), strategy following (soft
mode: plan twist + gain on the offset to the plan), posture toward the reference (home in b1,
the plan in soft mode) and a small motion regulariser. Constraints: joint position and velocity
limits of all 24 joints (legs included, through S), a pelvis fence, pelvis linear speed and
acceleration caps (inner polytopes of the balls), an angular-speed cap, and the CoM projection
inside the support polygon shrunk by the margin.

In ``hard`` and ``arms_only`` modes the pelvis and waist rates are not decision variables: they
are set to reach the body reference of the next step exactly, and a 10-variable QP solves the
arms (joint limits only).

The QP is solved with DAQP (dual active set; ~20 us at this size). Building it is separate from
solving it: :meth:`WholeBodyIK.build` returns an inspectable :class:`QpProblem`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import daqp
import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ambit_lab.control.config import MODES, GroupWeights, Mode, WbikCfg
from ambit_lab.control.speed_polytope import inner_scale, slab_directions
from ambit_lab.model import Robot
from ambit_lab.model.support import shrink

LOCAL = pin.ReferenceFrame.LOCAL
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
N_X = 18  # reduced velocities
N_BODY = 8  # pelvis twist + waist


class HandsRef(NamedTuple):
    """Hand references at one step: poses (2, 4, 4) and world twists (2, 6) = (v, omega)."""

    T_world_hand: np.ndarray
    twist_world: np.ndarray


class BodyState(NamedTuple):
    """Pelvis pose (4, 4) and waist angles (2,) [rad] at one step (for references)."""

    T_world_pelvis: np.ndarray
    waist_rad: np.ndarray
    twist_world: np.ndarray  # (6,) feed-forward twist (zeros for a posture reference)
    waist_radps: np.ndarray  # (2,)


class ExtraRows(Protocol):
    """Extra linear rows of the b1 / soft QP (e.g. a test-time shift written as bounds for the
    reactive baseline): called at every step with the configuration q (nq,) and the problem's
    step ``dt_s`` [s]; returns ``(A (m, 18), lo (m,), hi (m,))`` with ``lo <= A x <= hi`` on the
    reduced velocities x. The rows are kept through both fallbacks of an infeasible step (only
    the acceleration cap and then the CoM rows are relaxed)."""

    def __call__(self, q: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass
class QpProblem:
    """``min 0.5 x'Hx + f'x  s.t.  lb <= x <= ub,  lbA <= A x <= ubA``."""

    H: np.ndarray
    f: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    A: np.ndarray
    lbA: np.ndarray
    ubA: np.ndarray


class StepResult(NamedTuple):
    """Outcome of one step: next configuration (nq,), full velocity v (nv,), reduced x (18,),
    and the solver status (1 solved; negative: infeasible, fallback used)."""

    q_next: np.ndarray
    v: np.ndarray
    x: np.ndarray
    status: int


def pose_error_world(T_ref: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Twist-like error (6,) that moves T toward T_ref: (p_ref - p, log3(R_ref R^T)), world axes."""
    return np.concatenate([T_ref[:3, 3] - T[:3, 3], pin.log3(T_ref[:3, :3] @ T[:3, :3].T)])


class WholeBodyIK:
    """The diff-IK QP of one robot. Call :meth:`reset` with the initial configuration (the feet
    and the fence are anchored there), then :meth:`step` every ``cfg.dt_s``. ``extra_rows``
    adds rows to the b1 / soft QP (see :class:`ExtraRows`); None leaves the QP unchanged."""

    def __init__(
        self, robot: Robot, cfg: WbikCfg | None = None, extra_rows: ExtraRows | None = None
    ) -> None:
        self.robot = robot
        self.cfg = cfg or WbikCfg()
        self.extra_rows = extra_rows
        self.model = robot.pin_model
        self.data = self.model.createData()
        idx = robot.index
        self.leg_v = [idx.group_v("left_leg"), idx.group_v("right_leg")]
        self.waist_v = idx.group_v("waist")
        self.arm_v = idx.group_v("left_arm", "right_arm")
        self.waist_q = idx.waist_q
        self.arm_q = idx.arms_q
        self.foot_ids = [robot.frame_id(f.body) for f in robot.cfg.feet]
        self.hand_ids = [robot.frame_id(h) for h in robot.cfg.hand_frames]
        lo = self.model.lowerPositionLimit[7:] + self.cfg.joint_limit_margin_rad
        hi = self.model.upperPositionLimit[7:] - self.cfg.joint_limit_margin_rad
        self.q_lo, self.q_hi = lo, hi  # (24,) in pinocchio joint order (v index - 6)
        self.v_max = self.model.velocityLimit[6:].copy()
        self.dirs = slab_directions()
        self.c_inner = inner_scale()
        self.T_world_foot0: list[pin.SE3] = []
        self.p_pelvis0 = np.zeros(3)
        self.v_pelvis_prev = np.zeros(3)
        self.home: BodyState | None = None
        self.q_home_arms = robot.q_home[self.arm_q].copy()
        self._polygon: tuple[np.ndarray, np.ndarray] | None = None
        # per leg, the LU factors of the LOCAL foot Jacobian wrt its joints (direct LAPACK:
        # numpy's solve costs several times more at 6 x 6)
        self._J_leg: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        c = self.cfg

        def per_group(w: GroupWeights) -> np.ndarray:
            return np.array([w.pelvis] * 6 + [w.waist] * 2 + [w.arms] * 10)

        self._posture_diag = c.w_posture * per_group(c.posture_scale)
        self._motion_diag = per_group(c.w_motion)
        self._ee_sqrt_w = np.sqrt(np.array([c.w_ee_pos] * 3 + [c.w_ee_ori] * 3))
        self._ee_gain = np.array([c.k_ee_pos_per_s] * 3 + [c.k_ee_ori_per_s] * 3)
        self._diag_idx = np.arange(N_X)
        self._fence_lo = np.array(c.fence_lo_m)
        self._fence_hi = np.array(c.fence_hi_m)
        self._fence_rot = np.array(c.fence_rot_rad)
        self.R_pelvis0 = np.eye(3)
        self._legs = np.concatenate(self.leg_v)
        self._S_template = np.zeros((self.model.nv, N_X))
        self._S_template[self.waist_v, 6:8] = np.eye(2)
        self._S_template[self.arm_v, 8:18] = np.eye(10)

    def __repr__(self) -> str:
        return f"WholeBodyIK(robot={self.robot.name!r}, dt_s={self.cfg.dt_s})"

    def reset(self, q0: np.ndarray, home: BodyState | None = None) -> None:
        """Anchor the feet, the fence and the support polygon at ``q0``; the posture reference
        of b1 is ``home`` (default: the body state of ``q0``)."""
        pin.framesForwardKinematics(self.model, self.data, q0)
        self.T_world_foot0 = [self.data.oMf[f].copy() for f in self.foot_ids]
        self.p_pelvis0 = q0[:3].copy()
        self.R_pelvis0 = pin.Quaternion(q0[3:7]).toRotationMatrix()
        self.v_pelvis_prev = np.zeros(3)
        self.home = home or self.body_state(q0)
        self.q_home_arms = self.robot.q_home[self.arm_q].copy()
        hull = self.robot.support_polygon(q0)
        self._polygon = shrink(hull, self.cfg.com_shrink_m)

    def body_state(self, q: np.ndarray) -> BodyState:
        """The pelvis pose and waist angles of ``q`` as a (zero-velocity) reference."""
        T = np.eye(4)
        T[:3, :3] = pin.Quaternion(q[3:7]).toRotationMatrix()
        T[:3, 3] = q[:3]
        return BodyState(T, q[self.waist_q].copy(), np.zeros(6), np.zeros(2))

    # --- the reduced map -------------------------------------------------------------------
    def reduced_map(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``S`` (nv, 18) and ``s0`` (nv,) with ``v = S x + s0`` (feet fixed). Needs
        ``computeJointJacobians`` and ``updateFramePlacements`` at q on ``self.data``."""
        nv = self.model.nv
        R = self.data.oMi[1].rotation
        S = self._S_template.copy()  # waist and arm identity blocks are constant
        s0 = np.zeros(nv)
        S[0:3, 0:3] = R.T
        S[3:6, 3:6] = R.T
        self._J_leg = {}
        gain = self.cfg.foot_correction_gain / self.cfg.dt_s
        for leg, fid, T0 in zip(self.leg_v, self.foot_ids, self.T_world_foot0, strict=True):
            J = pin.getFrameJacobian(self.model, self.data, fid, LOCAL)
            rhs = np.empty((6, 7))
            rhs[:, :6] = J[:, 0:6] @ S[0:6, 0:6]
            rhs[:, 6] = gain * pin.log6(self.data.oMf[fid].actInv(T0)).vector  # local frame
            lu, piv, info = lapack.dgetrf(J[:, leg])  # LU of the 6 x 6 leg Jacobian
            if info != 0:
                raise np.linalg.LinAlgError(f"singular leg Jacobian (LAPACK info {info})")
            self._J_leg[len(self._J_leg)] = (lu, piv)
            sol = lapack.dgetrs(lu, piv, rhs)[0]
            S[leg, 0:6] = -sol[:, :6]
            s0[leg] = sol[:, 6]
        return S, s0

    # --- building the QP -------------------------------------------------------------------
    def build(
        self,
        q: np.ndarray,
        hands: HandsRef,
        mode: Mode = "b1",
        body: BodyState | None = None,
    ) -> tuple[QpProblem, np.ndarray, np.ndarray]:
        """The QP at q for ``b1`` or ``soft`` mode, with S and s0. ``body`` is the plan's state
        at this step (soft mode)."""
        cfg, model, data = self.cfg, self.model, self.data
        if self.home is None or self._polygon is None:
            raise RuntimeError("WholeBodyIK.reset(q0) must be called before step()")
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        S, s0 = self.reduced_map(q)
        # hand tasks, stacked with sqrt weights: the hands do not depend on the legs, so
        # J S = [J_base blkdiag(R^T, R^T), J_waist, J_arms] and J s0 = 0
        sw, gains = self._ee_sqrt_w, self._ee_gain
        A_ee = np.empty((12, N_X))
        b_ee = np.empty(12)
        for i, (hid, T_ref, tw) in enumerate(
            zip(self.hand_ids, hands.T_world_hand, hands.twist_world, strict=True)
        ):
            J = pin.getFrameJacobian(model, data, hid, LWA)
            hr = slice(6 * i, 6 * i + 6)
            A_ee[hr, 0:6] = J[:, 0:6] @ S[0:6, 0:6]
            A_ee[hr, 6:8] = J[:, self.waist_v]
            A_ee[hr, 8:18] = J[:, self.arm_v]
            e = pose_error_world(T_ref, data.oMf[hid].homogeneous)
            A_ee[hr] *= sw[:, None]
            b_ee[hr] = sw * (tw + gains * e)
        H = A_ee.T @ A_ee
        f = -(A_ee.T @ b_ee)

        # body: strategy following (soft) and posture toward the reference, all diagonal
        cur = BodyState(data.oMi[1].homogeneous, q[self.waist_q], np.zeros(6), np.zeros(2))
        ref = self.home if mode == "b1" else body
        if ref is None:
            raise ValueError("soft mode needs the plan's body state")
        e_body = np.concatenate(
            [
                pose_error_world(ref.T_world_pelvis, cur.T_world_pelvis),
                ref.waist_rad - cur.waist_rad,
            ]
        )
        diag = self._motion_diag.copy()
        if mode == "soft":
            ws, k = cfg.w_strategy, cfg.k_strategy_per_s
            target = np.concatenate([ref.twist_world, ref.waist_radps]) + k * e_body
            diag[:N_BODY] += ws
            f[:N_BODY] -= ws * target
        kp = cfg.k_posture_per_s
        w_post = self._posture_diag
        diag += w_post
        f[:N_BODY] -= w_post[:N_BODY] * kp * e_body
        f[N_BODY:] -= w_post[N_BODY:] * kp * (self.q_home_arms - q[self.arm_q])
        H[self._diag_idx, self._diag_idx] += diag

        # bounds on x: pelvis fence and angular cap, waist and arm joint limits
        dt = cfg.dt_s
        lb = np.empty(N_X)
        ub = np.empty(N_X)
        # the fence as a speed bound from which the pelvis can still stop before it
        a_stop = 0.5 * self.c_inner * cfg.a_pelvis_max_mps2  # half: discrete-time braking room
        room_lo = np.maximum(q[:3] - (self.p_pelvis0 + self._fence_lo), 0.0)
        room_hi = np.maximum(self.p_pelvis0 + self._fence_hi - q[:3], 0.0)
        lb[0:3] = -np.minimum(room_lo / dt, np.sqrt(2.0 * a_stop * room_lo))
        ub[0:3] = np.minimum(room_hi / dt, np.sqrt(2.0 * a_stop * room_hi))
        r_dev = pin.log3(data.oMi[1].rotation @ self.R_pelvis0.T)
        lb[3:6] = np.maximum(-cfg.w_pelvis_max_radps, (-self._fence_rot - r_dev) / dt)
        ub[3:6] = np.minimum(cfg.w_pelvis_max_radps, (self._fence_rot - r_dev) / dt)
        lb[3:6] = np.minimum(lb[3:6], ub[3:6])
        qj = q[7:]
        jlo = np.maximum(-self.v_max, (self.q_lo - qj) / dt) - s0[6:]
        jhi = np.minimum(self.v_max, (self.q_hi - qj) / dt) - s0[6:]
        jlo = np.minimum(jlo, jhi)  # a joint already outside its limit may only return
        wv, av = self.waist_v - 6, self.arm_v - 6
        lb[6:8], ub[6:8] = jlo[wv], jhi[wv]
        lb[8:18], ub[8:18] = jlo[av], jhi[av]

        # general rows: leg joint limits, pelvis speed/acceleration slabs, CoM polygon
        legs = self._legs
        rows = [S[legs]]
        lo_rows = [jlo[legs - 6]]
        hi_rows = [jhi[legs - 6]]
        c_v = self.c_inner * cfg.v_pelvis_max_mps
        c_a = self.c_inner * cfg.a_pelvis_max_mps2 * dt
        D = np.zeros((len(self.dirs), N_X))
        D[:, 0:3] = self.dirs
        dprev = self.dirs @ self.v_pelvis_prev
        rows.append(D)
        slab_lo = np.maximum(-c_v, dprev - c_a)
        slab_hi = np.minimum(c_v, dprev + c_a)
        lo_rows.append(np.minimum(slab_lo, slab_hi))
        hi_rows.append(slab_hi)
        if self.extra_rows is not None:
            A_x, lo_x, hi_x = self.extra_rows(q, dt)
            rows.append(A_x)
            lo_rows.append(np.minimum(lo_x, hi_x))
            hi_rows.append(hi_x)
        Jcom = pin.jacobianCenterOfMass(model, data, q, False)[:2]
        com = data.com[0][:2]
        A_poly, b_poly = self._polygon
        # CoM: the velocity toward each shrunk edge is capped so that the CoM can still stop
        # before it at the pelvis deceleration (a one-step linear bound alone would demand an
        # instantaneous stop and conflict with the acceleration cap)
        room = np.maximum(b_poly - A_poly @ com, 0.0)
        v_edge = np.minimum(room / dt, np.sqrt(2.0 * a_stop * room))
        rows.append(A_poly @ Jcom @ S)
        hi_rows.append(v_edge - A_poly @ (Jcom @ s0))
        lo_rows.append(np.full(len(b_poly), -1e9))
        A = np.vstack(rows)
        return QpProblem(H, f, lb, ub, A, np.concatenate(lo_rows), np.concatenate(hi_rows)), S, s0

    # --- solving ---------------------------------------------------------------------------
    @staticmethod
    def solve(problem: QpProblem) -> tuple[np.ndarray, int]:
        """Solve with DAQP; returns (x, exitflag)."""
        p = problem
        bupper = np.concatenate([p.ub, p.ubA])
        blower = np.concatenate([p.lb, p.lbA])
        sense = np.zeros(len(bupper), dtype=np.int32)
        x, _, exitflag, _ = daqp.solve(p.H, p.f, p.A, bupper, blower, sense)
        return np.asarray(x), int(exitflag)

    def step(
        self,
        q: np.ndarray,
        hands: HandsRef,
        mode: Mode = "b1",
        body: BodyState | None = None,
        body_next: BodyState | None = None,
    ) -> StepResult:
        """One control step from q: solve, integrate over ``dt``, return the next configuration.

        Args:
            q: current configuration (nq,).
            hands: hand references at this step.
            mode: ``b1``, ``soft``, ``hard`` or ``arms_only``.
            body: the plan's body state at this step (soft).
            body_next: the body reference at the next step (hard, arms_only): pelvis and waist
                reach it exactly.
        """
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
        if mode in ("hard", "arms_only"):
            if body_next is None:
                raise ValueError(
                    f"{mode} mode needs body_next, the body reference of the next step"
                )
            return self._step_prescribed(q, hands, body_next)
        problem, S, s0 = self.build(q, hands, mode, body)
        x, status = self.solve(problem)
        if status < 1:
            x, status = self._fallback(problem)
        return self._integrate(q, S, s0, x, status)

    def _fallback(self, problem: QpProblem) -> tuple[np.ndarray, int]:
        """An infeasible step: first drop the acceleration cap (keep the speed cap and the CoM),
        then the CoM rows too. Returns status -1 or -2; -3 (x = 0) when even that fails."""
        n_leg, n_slab = 12, len(self.dirs)
        slabs = slice(n_leg, n_leg + n_slab)
        c_v = self.c_inner * self.cfg.v_pelvis_max_mps
        problem.lbA[slabs], problem.ubA[slabs] = -c_v, c_v
        x, status = self.solve(problem)
        if status >= 1:
            return x, -1
        assert self._polygon is not None
        keep = len(problem.A) - len(self._polygon[1])  # legs, slabs, extra rows
        problem.A, problem.lbA, problem.ubA = (
            problem.A[:keep],
            problem.lbA[:keep],
            problem.ubA[:keep],
        )
        x, status = self.solve(problem)
        return (x, -2) if status >= 1 else (np.zeros(N_X), -3)

    def _integrate(
        self, q: np.ndarray, S: np.ndarray, s0: np.ndarray, x: np.ndarray, status: int
    ) -> StepResult:
        """Joints by Euler steps of v; the pelvis by its world twist (p += v dt, R <- exp(w dt) R),
        so that the pelvis speed and acceleration seen in the trajectory are exactly those the
        QP bounded."""
        dt = self.cfg.dt_s
        v = S @ x + s0
        self.v_pelvis_prev = x[0:3].copy()
        q_next = q.copy()
        q_next[7:] += v[6:] * dt
        q_next[:3] += x[0:3] * dt
        R = pin.exp3(x[3:6] * dt) @ pin.Quaternion(q[3:7]).toRotationMatrix()
        q_next[3:7] = pin.Quaternion(R).coeffs()
        self._project_feet(q_next)
        return StepResult(q_next, v, x, status)

    def _project_feet(self, q: np.ndarray) -> None:
        """One Newton step per leg (Jacobian of the current step) that puts each foot back on
        its initial pose: removes the O(dt^2) drift of the Euler step, in place."""
        pin.forwardKinematics(self.model, self.data, q)
        for i, (leg, fid, T0) in enumerate(
            zip(self.leg_v, self.foot_ids, self.T_world_foot0, strict=True)
        ):
            e = pin.log6(pin.updateFramePlacement(self.model, self.data, fid).actInv(T0)).vector
            lu, piv = self._J_leg[i]
            q[leg + 1] += lapack.dgetrs(lu, piv, e)[0]

    def _step_prescribed(self, q: np.ndarray, hands: HandsRef, body_next: BodyState) -> StepResult:
        cfg, model, data = self.cfg, self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        S, s0 = self.reduced_map(q)
        cur = self.body_state(q)
        x = np.zeros(N_X)
        x[0:6] = pose_error_world(body_next.T_world_pelvis, cur.T_world_pelvis) / cfg.dt_s
        x[6:8] = (body_next.waist_rad - cur.waist_rad) / cfg.dt_s
        s_body = s0 + S[:, :N_BODY] @ x[:N_BODY]
        Sa = S[:, N_BODY:]
        H = np.zeros((10, 10))
        f = np.zeros(10)
        for hid, T_ref, tw in zip(
            self.hand_ids, hands.T_world_hand, hands.twist_world, strict=True
        ):
            J = pin.getFrameJacobian(model, data, hid, LWA)
            JS = J @ Sa
            e = pose_error_world(T_ref, data.oMf[hid].homogeneous)
            b = tw + np.concatenate([cfg.k_ee_pos_per_s * e[:3], cfg.k_ee_ori_per_s * e[3:]])
            b = b - J @ s_body
            H += cfg.w_ee_pos * JS[:3].T @ JS[:3] + cfg.w_ee_ori * JS[3:].T @ JS[3:]
            f -= cfg.w_ee_pos * JS[:3].T @ b[:3] + cfg.w_ee_ori * JS[3:].T @ b[3:]
        kp = cfg.k_posture_per_s
        w_post = cfg.w_posture * cfg.posture_scale.arms
        H += (w_post + cfg.w_motion.arms) * np.eye(10)
        f -= w_post * kp * (self.q_home_arms - q[self.arm_q])
        qj = q[7:]
        av = self.arm_v - 6
        lo = np.maximum(-self.v_max[av], (self.q_lo[av] - qj[av]) / cfg.dt_s)
        hi = np.minimum(self.v_max[av], (self.q_hi[av] - qj[av]) / cfg.dt_s)
        lo = np.minimum(lo, hi)
        xa, _, status, _ = daqp.solve(H, f, np.zeros((0, 10)), hi, lo, np.zeros(10, dtype=np.int32))
        x[N_BODY:] = xa
        return self._integrate(q, S, s0, x, int(status))
