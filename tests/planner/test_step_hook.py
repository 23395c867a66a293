"""The step hook of the execution loops (``on_step``): called after every control step with
(steps done, steps of the run), and whatever it raises stops the run there (a cancel button)."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.control.rollout import rollout
from ambit_lab.model import Robot
from ambit_lab.planner import PlannerError
from ambit_lab.planner.methods import MethodCfg, run_method
from tests.planner.conftest import CKPT, reach_task


class StopError(Exception):
    """Raised by the test's hook."""


def test_rollout_hook_sees_every_step_and_changes_nothing(r1: Robot) -> None:
    """A B1 rollout calls the hook once per control step, (1, n) .. (n, n) with n the run's
    steps (len(t) - 1), and records the same trajectory as a rollout without a hook."""
    task = reach_task()
    calls: list[tuple[int, int]] = []
    rec = rollout(
        r1, task, "b1", measure_bare_physics=False, on_step=lambda k, n: calls.append((k, n))
    )
    n = len(rec) - 1
    assert calls == [(k, n) for k in range(1, n + 1)]
    plain = rollout(r1, task, "b1", measure_bare_physics=False)
    np.testing.assert_array_equal(rec.q, plain.q)


@pytest.mark.parametrize("method", ["ambit", "b1"])
def test_a_raising_hook_stops_run_method_at_that_step(r1: Robot, method: str) -> None:
    """The planner's closed loop and B1 stop at the step where the hook raises: the exception
    reaches the caller after exactly that many steps (of about 300)."""
    seen: list[int] = []

    def hook(k: int, n: int) -> None:
        seen.append(k)
        if k == 40:
            raise StopError(f"stopped at {k} of {n}")

    cfg = MethodCfg(method=method, ckpt=CKPT if method == "ambit" else None)  # type: ignore[arg-type]
    with pytest.raises(StopError, match="stopped at 40 of 300"):
        run_method(r1, reach_task(), cfg, on_step=hook)
    assert seen == list(range(1, 41))


def test_hook_refused_where_no_loop_calls_it(r1: Robot) -> None:
    """B4 has no step hook: asking for one is an error, not a silently ignored cancel."""
    with pytest.raises(PlannerError, match="on_step"):
        run_method(r1, reach_task(), MethodCfg(method="b4"), on_step=lambda k, n: None)
