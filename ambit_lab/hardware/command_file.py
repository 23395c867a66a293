"""Command files: sealed joint trajectories for the 24 joints, made from an executed strategy.

A command file is one JSON document, written in canonical form (keys sorted, no whitespace,
ASCII, shortest round-trip floats, one trailing newline)::

    {"format": "ambit-command-file/1",
     "header": {robot, joint_names, control_period_s, source_episode, source_strategy,
                source_kind, created_utc, project_version, git_revision,
                trajectory_start_s, trajectory_end_s, notes},
     "trajectory": {t_s (N,), q_rad (N, 24), dq_radps (N, 24), tau_ff_nm (N, 24) or null,
                    kp_nm_per_rad (24,), kd_nms_per_rad (24,)},
     "seal": {"algorithm": "sha256", "digest": "<64 hex>"}}

The digest is the sha256 of the canonical serialisation of the document without its ``seal``.
Reading re-derives both: the digest from the parsed content, and the canonical bytes from the
parsed document; a file is accepted only if both match. So a change to any byte, in the content,
the header or the layout, is refused (:class:`~ambit_lab.hardware.exceptions.SealError`).

Samples are uniform at ``control_period_s`` from ``t_s[0] = 0``. Joint columns follow
``joint_names`` (the robot config's order). Values are rounded to 1e-7 (rad, rad/s, N m) before
sealing so that what is in memory is exactly what is on disk. The trajectory is: a hold at the
home pose, a minimum-jerk ramp-in to the first planned sample, the planned motion
(``trajectory_start_s`` to ``trajectory_end_s``), a minimum-jerk ramp-out to home and a hold.
An executor interpolates q, dq and tau_ff linearly between samples.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

import ambit_lab
from ambit_lab.control.record import RolloutRecord
from ambit_lab.hardware.exceptions import CommandFileError, SealError
from ambit_lab.model import Robot

if TYPE_CHECKING:
    from ambit_lab.control import KinematicRun

FORMAT = "ambit-command-file/1"
DECIMALS = 7  # values are rounded to 1e-7 [rad, rad/s, N m] before sealing
SourceKind = Literal["kinematic_run", "rollout", "oracle_candidate", "manual"]
SOURCE_KINDS: tuple[str, ...] = ("kinematic_run", "rollout", "oracle_candidate", "manual")
HEADER_FIELDS = (
    "robot",
    "joint_names",
    "control_period_s",
    "source_episode",
    "source_strategy",
    "source_kind",
    "created_utc",
    "project_version",
    "git_revision",
    "trajectory_start_s",
    "trajectory_end_s",
    "notes",
)
TRAJECTORY_FIELDS = ("t_s", "q_rad", "dq_radps", "tau_ff_nm", "kp_nm_per_rad", "kd_nms_per_rad")


def canonical_json(obj: Any) -> bytes:
    """The canonical serialisation: sorted keys, no whitespace, ASCII, no NaN/inf."""
    return json.dumps(
        obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False
    ).encode("ascii")


def git_revision() -> str:
    """The checkout's ``git rev-parse HEAD`` (with ``-dirty`` if it has changes), or "unknown"."""
    root = Path(__file__).resolve().parents[2]
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev + ("-dirty" if dirty else "")


@dataclass(frozen=True, kw_only=True)
class CommandHeader:
    """What a command file is for and where it came from.

    Attributes:
        robot: robot name, e.g. "r1".
        joint_names: the 24 joint names, in the order of every joint column.
        control_period_s: sample period [s].
        source_episode: the episode the strategy was executed on (e.g. "r1/main/seed0/10").
        source_strategy: which strategy of that episode (e.g. "b1", "soft:0.7").
        source_kind: "kinematic_run", "rollout", "oracle_candidate" or "manual".
        created_utc: ISO 8601 creation time (UTC).
        project_version: ``ambit_lab.__version__`` of the writer.
        git_revision: the writer's git revision, "unknown" outside a checkout.
        trajectory_start_s: end of the ramp-in, start of the planned motion [s].
        trajectory_end_s: end of the planned motion, start of the ramp-out [s].
        notes: free text.
    """

    robot: str
    joint_names: tuple[str, ...]
    control_period_s: float
    source_episode: str
    source_strategy: str
    source_kind: str
    created_utc: str
    project_version: str
    git_revision: str
    trajectory_start_s: float
    trajectory_end_s: float
    notes: str = ""

    def to_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in HEADER_FIELDS}
        d["joint_names"] = list(self.joint_names)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CommandHeader:
        missing = [k for k in HEADER_FIELDS if k not in d]
        extra = sorted(set(d) - set(HEADER_FIELDS))
        if missing or extra:
            raise CommandFileError(
                f"command header: missing {missing}, unexpected {extra}; "
                f"expected exactly {list(HEADER_FIELDS)}"
            )
        if d["source_kind"] not in SOURCE_KINDS:
            raise CommandFileError(
                f"command header: source_kind {d['source_kind']!r} is not one of {SOURCE_KINDS}"
            )
        return cls(**{**d, "joint_names": tuple(d["joint_names"])})


@dataclass(frozen=True, kw_only=True, eq=False)
class CommandFile:
    """A sealed joint trajectory (arrays read-only).

    Attributes:
        header: the header.
        t_s: sample times (N,) [s], ``k * control_period_s``.
        q_rad: joint positions (N, 24) [rad].
        dq_radps: joint velocities (N, 24) [rad/s].
        tau_ff_nm: feed-forward torques (N, 24) [N m], or None for none.
        kp_nm_per_rad: PD stiffness per joint (24,) [N m/rad].
        kd_nms_per_rad: PD damping per joint (24,) [N m s/rad].
        sha256: the seal (hex digest of the canonical content).
    """

    header: CommandHeader
    t_s: np.ndarray
    q_rad: np.ndarray
    dq_radps: np.ndarray
    tau_ff_nm: np.ndarray | None
    kp_nm_per_rad: np.ndarray
    kd_nms_per_rad: np.ndarray
    sha256: str = field(default="")

    def __repr__(self) -> str:
        h = self.header
        return (
            f"CommandFile({h.robot!r}, {h.source_episode!r}/{h.source_strategy!r}, "
            f"N={self.n_samples}, {self.duration_s:.2f} s, sha256={self.sha256[:12]}...)"
        )

    @property
    def n_samples(self) -> int:
        return len(self.t_s)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])

    def trajectory_mask(self, t_s: np.ndarray | None = None) -> np.ndarray:
        """Boolean mask (N,) of the planned-motion phase at ``t_s`` (default: the samples)."""
        t = self.t_s if t_s is None else np.asarray(t_s)
        h = self.header
        return (t >= h.trajectory_start_s - 1e-9) & (t <= h.trajectory_end_s + 1e-9)

    def interpolate(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q (M, 24) [rad], dq (M, 24) [rad/s], tau_ff (M, 24) [N m] linearly interpolated at
        times ``t_s`` (M,) [s] (held at the ends), the executor's rule."""
        t = np.asarray(t_s, dtype=float)

        def interp(x: np.ndarray) -> np.ndarray:
            return np.stack([np.interp(t, self.t_s, x[:, j]) for j in range(x.shape[1])], 1)

        if self.tau_ff_nm is None:
            tau = np.zeros((len(t), self.q_rad.shape[1]))
        else:
            tau = interp(self.tau_ff_nm)
        return interp(self.q_rad), interp(self.dq_radps), tau

    def body(self) -> dict[str, Any]:
        """The sealed content: the document without its seal."""
        return {
            "format": FORMAT,
            "header": self.header.to_dict(),
            "trajectory": {
                "t_s": self.t_s.tolist(),
                "q_rad": self.q_rad.tolist(),
                "dq_radps": self.dq_radps.tolist(),
                "tau_ff_nm": None if self.tau_ff_nm is None else self.tau_ff_nm.tolist(),
                "kp_nm_per_rad": self.kp_nm_per_rad.tolist(),
                "kd_nms_per_rad": self.kd_nms_per_rad.tolist(),
            },
        }

    def compute_sha256(self) -> str:
        """sha256 of the canonical serialisation of :meth:`body`."""
        return hashlib.sha256(canonical_json(self.body())).hexdigest()

    def to_bytes(self) -> bytes:
        """The file's exact bytes (canonical JSON of the sealed document, one newline)."""
        doc = {**self.body(), "seal": {"algorithm": "sha256", "digest": self.sha256}}
        return canonical_json(doc) + b"\n"


def _array(x: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        a = np.round(np.asarray(x, dtype=float), DECIMALS) + 0.0  # + 0.0: no negative zeros
    except (TypeError, ValueError) as err:
        raise CommandFileError(f"command file: {name} is not numeric ({err})") from None
    if a.shape != shape:
        raise CommandFileError(f"command file: {name} has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise CommandFileError(f"command file: {name} has non-finite entries")
    a.setflags(write=False)
    return a


def make_command_file(
    header: CommandHeader,
    *,
    t_s: Any,
    q_rad: Any,
    dq_radps: Any,
    tau_ff_nm: Any | None,
    kp_nm_per_rad: Any,
    kd_nms_per_rad: Any,
) -> CommandFile:
    """Validate, round (1e-7) and seal a joint trajectory.

    Raises:
        CommandFileError: a wrong shape, a non-finite value, a non-uniform time grid, a
            non-positive gain or phase bounds outside the trajectory (the message says which).
    """
    n_j = len(header.joint_names)
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        raise CommandFileError(f"command file: t_s must be (N,) with N >= 2, got {t.shape}")
    n = len(t)
    period = header.control_period_s
    if not (np.isfinite(period) and period > 0):
        raise CommandFileError(f"command header: control_period_s must be > 0, got {period}")
    grid = np.arange(n) * period
    if np.max(np.abs(t - grid)) > 1e-6:
        raise CommandFileError(
            "command file: t_s must be uniform from 0 at control_period_s "
            f"({period} s); worst deviation {np.max(np.abs(t - grid)):.3g} s"
        )
    kp = _array(kp_nm_per_rad, (n_j,), "kp_nm_per_rad")
    kd = _array(kd_nms_per_rad, (n_j,), "kd_nms_per_rad")
    if np.any(kp <= 0) or np.any(kd < 0):
        raise CommandFileError("command file: kp must be > 0 and kd >= 0 for every joint")
    h = header
    if not (0.0 <= h.trajectory_start_s <= h.trajectory_end_s <= grid[-1] + 1e-9):
        raise CommandFileError(
            "command header: need 0 <= trajectory_start_s <= trajectory_end_s <= duration; got "
            f"{h.trajectory_start_s}, {h.trajectory_end_s}, {grid[-1]}"
        )
    cmd = CommandFile(
        header=header,
        t_s=_array(grid, (n,), "t_s"),
        q_rad=_array(q_rad, (n, n_j), "q_rad"),
        dq_radps=_array(dq_radps, (n, n_j), "dq_radps"),
        tau_ff_nm=None if tau_ff_nm is None else _array(tau_ff_nm, (n, n_j), "tau_ff_nm"),
        kp_nm_per_rad=kp,
        kd_nms_per_rad=kd,
    )
    object.__setattr__(cmd, "sha256", cmd.compute_sha256())
    return cmd


# --- reading and the seal -------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class SealReport:
    """Result of checking a file's seal: ``ok``, the stored and recomputed digests, and why not."""

    ok: bool
    stored: str | None
    computed: str | None
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "ok": self.ok,
            "stored": self.stored,
            "computed": self.computed,
            "reason": self.reason,
        }


def _check_seal(raw: bytes) -> tuple[SealReport, dict[str, Any] | None]:
    try:
        doc = json.loads(raw.decode("ascii"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        return SealReport(ok=False, stored=None, computed=None, reason=f"not JSON: {err}"), None
    if not isinstance(doc, dict) or not isinstance(doc.get("seal"), dict):
        return SealReport(ok=False, stored=None, computed=None, reason="no seal"), None
    seal = doc["seal"]
    stored = seal.get("digest")
    if seal.get("algorithm") != "sha256" or not isinstance(stored, str):
        return (
            SealReport(ok=False, stored=None, computed=None, reason="seal is not sha256"),
            None,
        )
    body = {k: v for k, v in doc.items() if k != "seal"}
    try:
        computed = hashlib.sha256(canonical_json(body)).hexdigest()
        canonical = canonical_json(doc) + b"\n"
    except (TypeError, ValueError) as err:
        return SealReport(ok=False, stored=stored, computed=None, reason=str(err)), None
    if computed != stored:
        reason = "content does not match the seal (changed after sealing)"
        return SealReport(ok=False, stored=stored, computed=computed, reason=reason), None
    if raw != canonical:
        reason = "bytes are not the canonical serialisation (edited after sealing)"
        return SealReport(ok=False, stored=stored, computed=computed, reason=reason), None
    return SealReport(ok=True, stored=stored, computed=computed, reason="seal intact"), doc


def verify_seal(path: str | Path) -> SealReport:
    """Check a command file's seal without interpreting its content."""
    return _check_seal(Path(path).read_bytes())[0]


def command_file_from_bytes(raw: bytes, *, where: str = "command file") -> CommandFile:
    """Parse a command file's bytes: the seal first, then the schema.

    Raises:
        SealError: the seal is missing or broken (nothing else is looked at).
        CommandFileError: the seal holds but the content does not follow the schema.
    """
    report, doc = _check_seal(raw)
    if doc is None:
        raise SealError(f"{where}: seal broken: {report.reason}; refusing the file")
    if doc.get("format") != FORMAT:
        raise CommandFileError(f"{where}: format {doc.get('format')!r}, expected {FORMAT!r}")
    header = CommandHeader.from_dict(doc["header"])
    traj = doc["trajectory"]
    if sorted(traj) != sorted(TRAJECTORY_FIELDS):
        raise CommandFileError(
            f"{where}: trajectory fields {sorted(traj)}, expected {list(TRAJECTORY_FIELDS)}"
        )
    cmd = make_command_file(header, **traj)
    if cmd.sha256 != report.stored:  # the values were not already canonical (rounded)
        raise CommandFileError(
            f"{where}: content is not canonical: values must be rounded to {DECIMALS} decimals "
            "and t_s must be k * control_period_s"
        )
    return cmd


def load_command_file(path: str | Path) -> CommandFile:
    """Read a command file, refusing it if its seal is broken (see
    :func:`command_file_from_bytes`)."""
    return command_file_from_bytes(Path(path).read_bytes(), where=str(path))


def save_command_file(cmd: CommandFile, path: str | Path) -> Path:
    """Write a command file (atomically: a temporary file renamed into place)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(cmd.to_bytes())
    tmp.replace(path)
    return path


# --- building from an executed strategy -----------------------------------------------------


def _minjerk(q0: np.ndarray, q1: np.ndarray, t_s: np.ndarray, T_s: float) -> tuple:
    s = np.clip(t_s / T_s, 0.0, 1.0)[:, None]
    pos = 10 * s**3 - 15 * s**4 + 6 * s**5
    vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / T_s
    return q0 + pos * (q1 - q0), vel * (q1 - q0)


def _ramp_duration_s(
    dq_rad: np.ndarray, v_max_radps: np.ndarray, min_s: float, speed_share: float
) -> float:
    # minimum-jerk peak speed is 1.875 |dq| / T: keep it below speed_share * v_max
    return max(min_s, float(np.max(1.875 * np.abs(dq_rad) / (speed_share * v_max_radps))))


@dataclass(frozen=True, kw_only=True)
class RampCfg:
    """Ramp-in and ramp-out shape.

    Attributes:
        hold_s: time held at the home pose before the ramp-in and after the ramp-out [s].
        ramp_min_s: shortest ramp [s].
        speed_share: ramps are lengthened until their peak joint speed is at most this share
            of each joint's velocity limit [-].
    """

    hold_s: float = 0.5
    ramp_min_s: float = 1.0
    speed_share: float = 0.2


def build_command_file(
    robot: Robot,
    t_s: np.ndarray,
    q: np.ndarray,
    *,
    source_episode: str,
    source_strategy: str,
    source_kind: SourceKind,
    v: np.ndarray | None = None,
    tau_ff_nm: np.ndarray | None = None,
    control_period_s: float | None = None,
    ramp: RampCfg | None = None,
    notes: str = "",
) -> CommandFile:
    """A sealed command file from an executed joint trajectory.

    Args:
        robot: the robot (joint order, home pose, gains from its config).
        t_s: times (N,) [s] of the executed trajectory.
        q: configurations (N, 31) in pinocchio layout (the base is ignored) or joints (N, 24).
        source_episode: the episode the strategy was executed on.
        source_strategy: which strategy of the episode.
        source_kind: what produced the trajectory.
        v: velocities (N, 30) pinocchio layout or (N, 24); default: central differences of q.
        tau_ff_nm: feed-forward torques (N, 24) [N m], config order; default none.
        control_period_s: sample period of the file [s]; default the median step of ``t_s``.
            The trajectory is resampled linearly onto it.
        ramp: ramp-in/out shape.
        notes: free text for the header.
    """
    ramp = ramp or RampCfg()
    idx = robot.index
    t = np.asarray(t_s, dtype=float)
    q = np.asarray(q, dtype=float)
    n_j = len(idx.joint_names)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise CommandFileError(f"build: t_s must be increasing (N,), N >= 2; got {t.shape}")
    if q.shape == (len(t), robot.nq):
        qj = q[:, idx.pin_q]
    elif q.shape == (len(t), n_j):
        qj = q
    else:
        raise CommandFileError(
            f"build: q must be (N, {robot.nq}) pinocchio layout or (N, {n_j}); got {q.shape}"
        )
    if v is None:
        dqj = np.gradient(qj, t, axis=0)
    elif v.shape == (len(t), robot.nv):
        dqj = np.asarray(v)[:, idx.pin_v]
    elif v.shape == (len(t), n_j):
        dqj = np.asarray(v)
    else:
        raise CommandFileError(f"build: v must be (N, {robot.nv}) or (N, {n_j}); got {v.shape}")
    if tau_ff_nm is not None and np.shape(tau_ff_nm) != (len(t), n_j):
        raise CommandFileError(f"build: tau_ff_nm must be (N, {n_j}); got {np.shape(tau_ff_nm)}")
    period = float(np.median(np.diff(t))) if control_period_s is None else control_period_s
    period = round(period, 9)  # 0.010000000000000009 -> 0.01
    if period <= 0:
        raise CommandFileError(f"build: control_period_s must be > 0, got {period}")

    # the planned motion, resampled onto the file's grid
    n_plan = int(np.floor((t[-1] - t[0]) / period + 1e-9)) + 1
    t_plan = t[0] + period * np.arange(n_plan)

    def resample(x: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(t_plan, t, x[:, j]) for j in range(x.shape[1])], axis=1)

    q_plan, dq_plan = resample(qj), resample(dqj)
    tau_plan = None if tau_ff_nm is None else resample(np.asarray(tau_ff_nm, dtype=float))

    q_home = robot.q_home[idx.pin_q]
    v_max = np.array([j.v_max_radps for j in robot.cfg.joints])
    n_hold = round(ramp.hold_s / period)

    def ramp_segment(q0: np.ndarray, q1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        T = _ramp_duration_s(q1 - q0, v_max, ramp.ramp_min_s, ramp.speed_share)
        n_r = int(np.ceil(T / period))
        T = n_r * period
        return _minjerk(q0, q1, period * np.arange(1, n_r + 1), T)

    q_in, dq_in = ramp_segment(q_home, q_plan[0])
    q_out, dq_out = ramp_segment(q_plan[-1], q_home)
    hold_q = np.repeat(q_home[None], n_hold, axis=0)
    hold_dq = np.zeros_like(hold_q)
    # hold, ramp-in (ends exactly on the first planned sample, which it then replaces)
    q_all = np.concatenate([hold_q, q_in[:-1], q_plan, q_out, hold_q])
    dq_all = np.concatenate([hold_dq, dq_in[:-1], dq_plan, dq_out, hold_dq])
    start = n_hold + len(q_in) - 1
    end = start + n_plan - 1
    tau_all = None
    if tau_plan is not None:
        tau_all = np.zeros_like(q_all)
        tau_all[start : end + 1] = tau_plan
    header = CommandHeader(
        robot=robot.name,
        joint_names=tuple(idx.joint_names),
        control_period_s=period,
        source_episode=source_episode,
        source_strategy=source_strategy,
        source_kind=source_kind,
        created_utc=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        project_version=ambit_lab.__version__,
        git_revision=git_revision(),
        trajectory_start_s=round(start * period, 9),
        trajectory_end_s=round(end * period, 9),
        notes=notes,
    )
    return make_command_file(
        header,
        t_s=period * np.arange(len(q_all)),
        q_rad=q_all,
        dq_radps=dq_all,
        tau_ff_nm=tau_all,
        kp_nm_per_rad=[j.kp for j in robot.cfg.joints],
        kd_nms_per_rad=[j.kd for j in robot.cfg.joints],
    )


def command_file_from_run(
    robot: Robot,
    run: KinematicRun | RolloutRecord,
    *,
    source_episode: str,
    source_strategy: str,
    control_period_s: float | None = None,
    ramp: RampCfg | None = None,
    notes: str = "",
) -> CommandFile:
    """A sealed command file from an executed strategy: a full-dynamics rollout record, or a
    kinematic diff-IK run (its q).

    From a rollout the file holds the joint reference that was executed and validated (the
    diff-IK output ``q_ref``, ``v_ref``: smooth, what a position-controlled robot should be
    commanded), not the simulated robot's measured state (which carries the torque loop's
    small high-frequency motion)."""
    kind: SourceKind
    q = run.q
    if isinstance(run, RolloutRecord):
        kind, v, q = "rollout", run.v_ref, run.q_ref
        what = f"full-dynamics rollout, mode {run.meta.get('mode')}, "
        what += f"executor {run.meta.get('executor')}"
    else:
        kind, v, what = "kinematic_run", None, f"kinematic diff-IK run, mode {run.mode}"
    return build_command_file(
        robot,
        run.t_s,
        q,
        v=v,
        source_episode=source_episode,
        source_strategy=source_strategy,
        source_kind=kind,
        control_period_s=control_period_s,
        ramp=ramp,
        notes=notes or what,
    )
