"""One way to run independent jobs: in this process, a local process pool, or Ray (DESIGN
"Scale"). The oracle and every experiment runner stream their results through :func:`stream`
as they finish, so a runner writes each one to disk at once (an interrupted run loses at most
the jobs in flight).
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Literal, TypeVar

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

Executor = Literal["local", "ray"]
EXECUTORS: tuple[str, ...] = ("local", "ray")
R = TypeVar("R")


def _local(fn: Callable[..., R], jobs: Sequence[tuple[Any, ...]], workers: int) -> Iterator[R]:
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            yield fn(*job)
        return
    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=mp.get_context("spawn")) as pool:
        futures = [pool.submit(fn, *job) for job in jobs]
        for fut in as_completed(futures):
            yield fut.result()


def _ray(fn: Callable[..., R], jobs: Sequence[tuple[Any, ...]], address: str | None) -> Iterator[R]:
    try:
        import ray
    except ImportError as err:
        raise RuntimeError("the ray executor needs ray: pip install -e '.[cluster]'") from err
    started = not ray.is_initialized()
    if started:
        ray.init(
            address=address, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True
        )
    try:
        remote = ray.remote(fn)
        pending = [remote.remote(*job) for job in jobs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        if started:
            ray.shutdown()


def stream(
    fn: Callable[..., R],
    jobs: Sequence[tuple[Any, ...]],
    *,
    executor: Executor = "local",
    workers: int = 1,
    address: str | None = None,
) -> Iterator[R]:
    """``fn(*job)`` for every job, yielded in completion order.

    Args:
        fn: a module-level function (it is pickled to the workers).
        jobs: argument tuples, plain data.
        executor: ``local`` (this process when ``workers`` is 1, else a spawn process pool) or
            ``ray`` (a Ray cluster at ``address``; a local instance when None).
        workers: local worker processes.
        address: the Ray cluster address.
    """
    if executor not in EXECUTORS:
        raise ValueError(f"executor: {executor!r} is not one of {', '.join(EXECUTORS)}")
    if executor == "ray":
        return _ray(fn, jobs, address)
    return _local(fn, jobs, workers)


def job_progress(
    label: str, unit: str, console: Console, *, enabled: bool = True, extra: Sequence[str] = ()
) -> Progress:
    """The rich progress bar of a job stream: ``label``, bar, done/total, the rate field
    (``{rate} <unit>/min``), each of ``extra`` (a field name, shown as ``<name> {value}``),
    elapsed, ETA. Add the job with ``rate="-"`` and each extra field set."""
    columns = [
        TextColumn(label),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(f"{{task.fields[rate]}} {unit}/min"),
        *(TextColumn(f"{name} {{task.fields[{name}]}}") for name in extra),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    ]
    return Progress(*columns, console=console, disable=not enabled)


__all__ = ["EXECUTORS", "Executor", "job_progress", "stream"]
