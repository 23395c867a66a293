"""Test-time constraints: checks on constructed strategies, QP bounds, JSON, validation, speed."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.control import STRATEGY_DT_S, Strategy
from ambit_lab.planner import (
    CONSTRAINT_TYPES,
    Constraint,
    ConstraintError,
    ConstraintSet,
    ForbiddenLean,
    PelvisKeepOutBox,
    TorsoObstacle,
    UnknownConstraintError,
    WaistRange,
    WristPayload,
    body_samples,
    constraint_from_dict,
    exp_so3,
)

P_HOME = np.array([0.0, 0.0, 0.70])  # home pelvis position [m]


def _strategy(
    dp_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rot_rad: tuple[float, float, float] = (0.0, 0.0, 0.0),
    waist_rad: tuple[float, float] = (0.0, 0.0),
    n: int = 41,
    R_home: np.ndarray | None = None,
) -> Strategy:
    """A strategy that ramps linearly from home to the given deviation at its last sample."""
    t = STRATEGY_DT_S * np.arange(n)
    ramp = np.linspace(0.0, 1.0, n)[:, None]
    z = ramp * np.array([*dp_m, *rot_rad, *waist_rad])
    return Strategy(t, z, P_HOME, np.eye(3) if R_home is None else R_home, np.zeros(2))


def _fan(k: int = 41, n: int = 100, seed: int = 0) -> list[Strategy]:
    rng = np.random.default_rng(seed)
    t = STRATEGY_DT_S * np.arange(n)
    out = []
    for _ in range(k):
        z = np.cumsum(rng.normal(0.0, 0.004, (n, 8)), axis=0)
        z[0] = 0.0
        out.append(Strategy(t, z, P_HOME, pin.exp3(np.array([0.0, 0.03, 0.1])), np.zeros(2)))
    return out


EXAMPLES: list[Constraint] = [
    PelvisKeepOutBox(center_m=(0.35, 0.0, 0.7), size_m=(0.2, 0.6, 0.6), yaw_deg=10.0),
    TorsoObstacle(z_max_m=0.72),
    WaistRange(lo_rad=(-0.2, -0.1), hi_rad=(0.2, 0.1)),
    ForbiddenLean(max_deg=5.0, direction_xy=(0.0, 2.0)),
    WristPayload(mass_kg=0.75, side="left"),
]


def test_box_rejects_a_strategy_inside_and_keeps_one_outside() -> None:
    """A pelvis that moves into the keep-out box in front is rejected; one that lowers, or moves
    backwards, is kept."""
    box = PelvisKeepOutBox(center_m=(0.25, 0.0, 0.70), size_m=(0.2, 0.6, 0.6))
    into = _strategy(dp_m=(0.2, 0.0, 0.0))  # ends 5 cm deep inside the box
    assert not box.check(into)
    assert box.violation(into) == pytest.approx(0.05, abs=1e-9)
    for ok in (_strategy(dp_m=(0.0, 0.0, -0.1)), _strategy(dp_m=(-0.1, 0.0, 0.0))):
        assert box.check(ok)
        assert box.violation(ok) == 0.0


def test_yawed_box_uses_its_own_axes() -> None:
    """A box yawed by 45 deg covers a point on its diagonal that the unyawed box misses."""
    p = np.array([[[0.14, 0.14, 0.0]]])  # (1, 1, 3) [m]
    R, w = np.eye(3)[None, None], np.zeros((1, 1, 2))
    straight = PelvisKeepOutBox(center_m=(0.0, 0.0, 0.0), size_m=(0.4, 0.05, 1.0))
    yawed = PelvisKeepOutBox(center_m=(0.0, 0.0, 0.0), size_m=(0.4, 0.05, 1.0), yaw_deg=45.0)
    assert straight.check_samples(p, R, w).tolist() == [True]
    assert yawed.check_samples(p, R, w).tolist() == [False]


def test_torso_obstacle_caps_the_pelvis_height() -> None:
    """Rising above the cap is rejected by the excess height; lowering is kept."""
    cap = TorsoObstacle(z_max_m=0.72)
    assert cap.check(_strategy(dp_m=(0.0, 0.0, -0.05)))
    assert not cap.check(_strategy(dp_m=(0.0, 0.0, 0.05)))
    assert cap.violation(_strategy(dp_m=(0.0, 0.0, 0.05))) == pytest.approx(0.03)


def test_waist_range_on_constructed_strategies() -> None:
    """A waist inside the reduced range is kept, one beyond either limit is rejected and the
    violation is its excursion beyond the limit [rad]."""
    rng_ = WaistRange(lo_rad=(-0.2, -0.1), hi_rad=(0.2, 0.1))
    assert rng_.check(_strategy(waist_rad=(0.15, -0.05)))
    assert not rng_.check(_strategy(waist_rad=(0.25, 0.0)))
    assert rng_.violation(_strategy(waist_rad=(0.0, -0.3))) == pytest.approx(0.2)


def test_forbidden_lean_rejects_forward_lean_only() -> None:
    """With forward lean forbidden past 5 deg: pitching 10 deg forward is rejected, 3 deg
    forward, 10 deg backward, or a 20 deg roll are kept. Forward lean = the pelvis z-axis tilting
    toward +x, a positive rotation about +y."""
    lean = ForbiddenLean(max_deg=5.0)
    d = math.radians
    assert not lean.check(_strategy(rot_rad=(0.0, d(10.0), 0.0)))
    assert lean.violation(_strategy(rot_rad=(0.0, d(10.0), 0.0))) == pytest.approx(d(5.0))
    assert lean.check(_strategy(rot_rad=(0.0, d(3.0), 0.0)))
    assert lean.check(_strategy(rot_rad=(0.0, -d(10.0), 0.0)))
    assert lean.check(_strategy(rot_rad=(d(20.0), 0.0, 0.0)))


def test_forbidden_lean_is_in_the_world_frame() -> None:
    """The lean is measured on the absolute pelvis orientation: a home pitched 4 deg forward
    plus a 2 deg deviation exceeds a 5 deg limit."""
    lean = ForbiddenLean(max_deg=5.0)
    R_home = pin.exp3(np.array([0.0, math.radians(4.0), 0.0]))
    s = _strategy(rot_rad=(0.0, math.radians(2.0), 0.0), R_home=R_home)
    assert not lean.check(s)
    assert lean.violation(s) == pytest.approx(math.radians(1.0), abs=1e-9)


def test_lean_half_space_bound_agrees_with_the_check() -> None:
    """For upright pelvis orientations the QP bound n . z_p <= 0 holds exactly where the check
    passes, and the rotation-vector input gives the same answer as rotation matrices."""
    lean = ForbiddenLean(max_deg=8.0, direction_xy=(1.0, 1.0))
    (bound,) = lean.qp_bounds() or ()
    rv = np.random.default_rng(1).uniform(-0.4, 0.4, (500, 1, 3))  # (K, 1, 3) [rad]
    R = exp_so3(rv)
    p, w = np.zeros((500, 1, 3)), np.zeros((500, 1, 2))
    ok = lean.check_samples(p, R, w)
    assert bound.quantity == "z_world_pelvis"
    np.testing.assert_array_equal(ok, R[:, 0, :, 2] @ bound.a <= bound.b)
    np.testing.assert_array_equal(ok, lean.check_samples(p, rv, w))
    assert 0 < ok.sum() < 500


def test_wrist_payload_has_no_strategy_space_check() -> None:
    """A payload passes every strategy, has no penalty and marks the model as changed."""
    payload = WristPayload(mass_kg=0.75)
    s = _strategy(dp_m=(0.3, 0.0, -0.2), waist_rad=(1.0, 1.0))
    assert payload.check(s) and payload.violation(s) == 0.0
    assert payload.changes_model and payload.side == "both"
    assert ConstraintSet((payload,)).changes_model
    assert not ConstraintSet((TorsoObstacle(z_max_m=1.0),)).changes_model


def test_qp_bounds_where_expressible() -> None:
    """TorsoObstacle gives z <= z_max, WaistRange four bounds, the box the face that separates
    it from the reference (None without one or from inside), the payload None."""
    (z,) = TorsoObstacle(z_max_m=0.6).qp_bounds() or ()
    assert z.quantity == "p_world_pelvis" and z.a.tolist() == [0, 0, 1] and z.b == 0.6
    waist = WaistRange(lo_rad=(-0.2, -0.1), hi_rad=(0.3, 0.1)).qp_bounds() or ()
    assert len(waist) == 4
    assert max(b.a @ [0.29, 0.0] - b.b for b in waist) <= 0.0
    assert max(b.a @ [0.31, 0.0] - b.b for b in waist) > 0.0
    box = PelvisKeepOutBox(center_m=(0.35, 0.0, 0.7), size_m=(0.2, 0.6, 0.6))
    assert box.qp_bounds() is None
    assert box.qp_bounds(np.array([0.35, 0.0, 0.7])) is None
    (face,) = box.qp_bounds(P_HOME) or ()
    np.testing.assert_allclose(face.a, [1.0, 0.0, 0.0])  # x <= 0.25: the near face
    assert face.b == pytest.approx(0.25)
    assert WristPayload().qp_bounds() is None
    assert len(ConstraintSet(tuple(EXAMPLES)).qp_bounds(P_HOME)) == 1 + 1 + 4 + 1


@pytest.mark.parametrize("c", EXAMPLES, ids=lambda c: c.type_name)
def test_json_round_trip_of_every_type(c: Constraint) -> None:
    """Each constraint type survives to_dict -> JSON -> constraint_from_dict unchanged."""
    d = json.loads(json.dumps(c.to_dict()))
    assert d["type"] == c.type_name
    back = constraint_from_dict(d)
    assert back == c and back.to_dict() == c.to_dict()


def test_every_type_has_an_example() -> None:
    """The round trip above covers every registered type."""
    assert {c.type_name for c in EXAMPLES} == set(CONSTRAINT_TYPES)


def test_constraint_set_json_round_trip(tmp_path: Path) -> None:
    """A set of all five types saves to JSON and loads back equal, filtering identically."""
    cs = ConstraintSet(tuple(EXAMPLES))
    path = tmp_path / "shift.json"
    cs.save(path)
    back = ConstraintSet.load(path)
    assert back == cs and len(back) == 5
    fan = _fan(k=8, n=30)
    np.testing.assert_array_equal(back.filter(fan), cs.filter(fan))


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: PelvisKeepOutBox(center_m=(0, 0, 0), size_m=(0.2, -0.1, 0.3)), "size_m"),
        (lambda: PelvisKeepOutBox(center_m=(0, 0, 0), size_m=(0.2, 0.0, 0.3)), "size_m"),
        (lambda: PelvisKeepOutBox(center_m=(0, math.nan, 0), size_m=(1, 1, 1)), "center_m"),
        (lambda: PelvisKeepOutBox(center_m=(0, 0), size_m=(1, 1, 1)), "center_m"),
        (lambda: TorsoObstacle(z_max_m=math.nan), "z_max_m"),
        (lambda: WaistRange(lo_rad=(0.1, 0.0), hi_rad=(0.0, 0.1)), "lo_rad"),
        (lambda: WaistRange(lo_rad=(0.0, 0.0), hi_rad=(math.inf, 0.1)), "hi_rad"),
        (lambda: ForbiddenLean(max_deg=95.0), "max_deg"),
        (lambda: ForbiddenLean(max_deg=5.0, direction_xy=(0.0, 0.0)), "direction_xy"),
        (lambda: WristPayload(mass_kg=-0.5), "mass_kg"),
        (lambda: WristPayload(mass_kg=0.5, side="middle"), "side"),  # type: ignore[arg-type]
    ],
)
def test_bad_values_are_refused_naming_the_field(make: Callable[[], object], field: str) -> None:
    """Zero or negative box sizes, NaN or inf, lo > hi, out-of-range angles, zero directions,
    negative masses and unknown sides raise ConstraintError naming the field."""
    with pytest.raises(ConstraintError) as err:
        make()
    assert err.value.field == field
    assert str(err.value).startswith(f"{field}:")


def test_bad_dicts_are_refused_naming_the_problem() -> None:
    """An unknown type lists the valid ones; missing and unexpected fields are named; errors in
    a set name the constraint's index."""
    with pytest.raises(UnknownConstraintError) as unknown:
        constraint_from_dict({"type": "pelvis_box"})
    for name in CONSTRAINT_TYPES:
        assert name in str(unknown.value)
    with pytest.raises(ConstraintError, match="type: missing; valid types"):
        constraint_from_dict({"z_max_m": 0.5})
    with pytest.raises(ConstraintError) as missing:
        constraint_from_dict({"type": "pelvis_keep_out_box", "size_m": [1, 1, 1]})
    assert missing.value.field == "center_m"
    with pytest.raises(ConstraintError) as both:
        constraint_from_dict({"type": "waist_range"})
    assert both.value.field == "lo_rad, hi_rad"
    with pytest.raises(ConstraintError) as extra:
        constraint_from_dict({"type": "torso_obstacle", "z_max_m": 0.5, "zmax": 1})
    assert extra.value.field == "zmax"
    bad_set = {"constraints": [{"type": "torso_obstacle", "z_max_m": 0.5}, {"type": "nope"}]}
    with pytest.raises(UnknownConstraintError) as in_set:
        ConstraintSet.from_dict(bad_set)
    assert in_set.value.field == "constraints[1].type"
    nan_set = {"constraints": [{"type": "torso_obstacle", "z_max_m": float("nan")}]}
    with pytest.raises(ConstraintError, match=r"constraints\[0\]\.z_max_m: must be finite"):
        ConstraintSet.from_dict(json.loads(json.dumps(nan_set)))


def test_filter_matches_per_strategy_checks_and_mixed_lengths() -> None:
    """The vectorised filter agrees with one-at-a-time checks, also when strategies differ in
    length; body samples equal Strategy.sample at the sample times."""
    cs = ConstraintSet(tuple(EXAMPLES[:4]))
    fan = _fan(k=10, n=40) + _fan(k=5, n=25, seed=3)
    mask = cs.filter(fan)
    expected = [all(c.check(s) for c in cs) for s in fan]
    assert mask.tolist() == expected and 0 < mask.sum() < len(fan)
    viol = cs.violations(fan)
    assert np.all((viol > 0) == ~mask)
    bs = body_samples(fan[:3])
    ref = fan[1].sample(fan[1].t_s)
    np.testing.assert_allclose(bs.R_world_pelvis[1], ref.T_world_pelvis[:, :3, :3], atol=1e-12)
    np.testing.assert_allclose(bs.p_world_pelvis[1], ref.T_world_pelvis[:, :3, 3])
    np.testing.assert_allclose(bs.waist_rad[1], ref.waist_rad)


def test_fan_of_41_is_filtered_fast() -> None:
    """Filtering 41 strategies x 100 samples against four constraints takes well under 50 ms
    (target < 5 ms; the median is printed)."""
    cs = ConstraintSet(tuple(EXAMPLES[:4]))
    fan = _fan()
    cs.filter(fan)
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        cs.filter(fan)
        times.append(time.perf_counter() - t0)
    median_ms = 1e3 * float(np.median(times))
    print(f"filter 41 x 100 samples, 4 constraints: median {median_ms:.3f} ms")
    assert median_ms < 50.0
