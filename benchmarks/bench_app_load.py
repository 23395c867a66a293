"""Load check of the workbench (issue 14): one server, six users, five editing constraints while
the sixth runs closed loops. Two modes:

- ``--mode wire`` (default): each user is a process of its own holding a
  :class:`~ambit_lab.viz.wire_client.WireClient` tab (``wire_users.py``), timing from the moment
  its edit leaves until the window of messages holding the answer has arrived: what the server
  makes six users wait for, with their six renderers on their own machines, as they would be.
- ``--mode browser``: six headless Chromium pages (each its own browser), timing to the painted
  page as ``bench_app_browser.py`` does. On this 2-core machine the six pages' software WebGL
  takes the cores, so this mode measures the machine as much as the server.

1. Single tab: one user alone adds a keep-out box until "survive: N" shows, clears it,
   ``reps`` times; then edits the box's x size back and forth ``reps`` times until the count
   changes; ``rounds`` rounds (wire users pause ``wire_users.THINK_S`` between actions).
2. Under load: six users; five (each on its own demo episode) run the same rounds at once,
   while the sixth clicks "Run closed loop" again and again (ours and B1 in full dynamics, in
   the server's closed-loop worker process) until they are done.

Where the time goes: the cores used during each phase by the server (this process: GUI answers,
scene updates), by the closed-loop worker, by the users (wire) or the browsers' processes
(browser: ``gpu-process`` is software WebGL) and by the rest of the machine.

Reported: per editing tab the median of each edit, its ratio to the single-tab median, and the
share of edits answered within twice the single-tab median (the issue's bar: every edit), and
the same bar applied to the single tab's own edits (``single_tab_edits_within_2x_median``: what
the machine alone allows, with no other tab running). Then
the leak check: each tab's surviving count (its state and the text its user sees) is the
library's count for its own constraints, the tabs' states differ where their edits do (own
episode, own box), and the closed-loop tab kept no constraints.

Run: ``.venv/bin/python benchmarks/bench_app_load.py [--mode wire|browser] [--json] [--write]
[--reps 4] [--rounds 3] [--viewport 1200x760] [--face-ratio 0.07] [--switch-interval-s S]
[--loop-nice N] [--no-loop-idle] [--no-answers-first]
[--ab-period-s S [--ab-what affinity|answers_first|loop_idle|loop_user_idle|heartbeat|on_loop|
reuse_editors|send_first|slice|split|switch_interval|users_idle]]
[--trace PATH] [--interleave] [--no-closed-loops]``;
``--no-closed-loops`` leaves the sixth tab open and idle (a diagnostic: what the five editors
cost each other, without the closed loops);
``--interleave`` (wire mode) alternates one round alone and one round under load, ``rounds``
times, and one round alone at the end; each load round is held to the single-tab median of the
rounds alone around it (the bar then moves with the machine's minutes, not across them);
``--trace PATH`` (wire mode) writes each edit slower than twice its single-tab time with what
overlapped it in the server (``load_trace.py``), and where the callbacks' time went (their own
CPU, queued for a core, the server's CPU: all callbacks against those of the slow edits);
``--no-loop-idle`` leaves the closed-loop workers niced only, not under ``SCHED_IDLE``
(``WorkbenchCfg.loop_idle``);
``--no-answers-first`` lets the tabs' background work compete with the answers
(``WorkbenchCfg.answers_first``); ``--ab-period-s S`` turns the gate on and off every S seconds
of the load phase and reports both arms (``answers_first_ab``; the bar's counts are then those
of both arms together); with ``--ab-what loop_idle``, the closed-loop workers' main threads
under ``SCHED_IDLE`` against their niceness instead (``loop_idle_ab``); with ``--ab-what
heartbeat``, a 1 ms heartbeat thread in the server (``heartbeat_ab``); with ``--ab-what
reuse_editors``, a removed constraint's fields kept hidden for the next against removed
(``TabGui.reuse_editors``, ``reuse_editors_ab``); with ``--ab-what send_first``, a
callback that waits for viser to send its flushed answer before its scene work against one
that goes on (``Foreground.send_first``, ``send_first_ab``); with ``--ab-what
switch_interval``, the server's interpreter switch interval at 1 ms against the one it had
(5 ms unless ``--switch-interval-s``; ``switch_interval_ab``); with ``--ab-what on_loop``,
the quick answers on viser's event loop against on its thread pool (``Foreground.on_loop``,
``on_loop_ab``); with ``--ab-what slice``, the server's threads asking the scheduler for a
0.1 ms slice and the workers' for 100 ms (EEVDF, Linux 6.12+: a waking thread with the shorter
slice preempts at once; ``sched_slice.py``) against the default slice (``slice_ab``); with
``--ab-what affinity``, the closed-loop workers pinned to the last core against free on all
(``affinity_ab``); with ``--ab-what users_idle``, the wire users' processes under
``SCHED_IDLE`` (a real user's browser is on a machine of its own: idle, the rig's users take a
core only when the server leaves one) against the default policy (``users_idle_ab``); with
``--ab-what split``, the server's threads on the first core and the wire users' on the last
(the closed-loop workers free: a core the users never take, as users on machines of their own
would leave it) against all free (``split_ab``); with ``--ab-what loop_user_idle``, the
sixth user's process alone (the closed-loop user, whose times are not the bar's: it decodes
each closed loop's large windows) under ``SCHED_IDLE`` against the default policy
(``loop_user_idle_ab``);
``--write`` writes ``results/app/bench_load_wire.json`` or ``bench_load.json`` (by default
nothing is written: ``make bench`` runs it).
"""

from __future__ import annotations

import contextlib
import json as json_lib
import multiprocessing as mp
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import load_trace
import numpy as np
import tyro
import wire_users
from bench_app_browser import VIEWPORT, median, open_tab, serve_workbench, time_edits, two_sizes
from sched_slice import set_process_slice, set_slice, slice_s, threads_of
from scipy.stats import fisher_exact

from ambit_lab.planner import ConstraintSet
from ambit_lab.planner.fan import default_keep_out_box
from ambit_lab.provenance import RESULTS, write_json_with_provenance
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, center, wait_for_text_js
from ambit_lab.viz.workbench import survivors
from ambit_lab.viz.workbench.loop_process import WORKER_IDLE, WORKER_NICE

#: ``--ab-what slice``: the server's threads' and the workers' slice [s]
SLICE_SERVER_S, SLICE_WORKER_S = 1e-4, 0.1

#: the levers ``--ab-what`` turns on and off
AbWhat = Literal[
    "answers_first",
    "heartbeat",
    "loop_idle",
    "loop_user_idle",
    "on_loop",
    "reuse_editors",
    "send_first",
    "affinity",
    "slice",
    "split",
    "switch_interval",
    "users_idle",
]

OUT = {
    "browser": RESULTS / "app" / "bench_load.json",
    "wire": RESULTS / "app" / "bench_load_wire.json",
}
EDITOR_EPISODES = (18, 7, 11, 16, 19)  # one demo episode per editing tab (fans valid at mild)
EDITS = ("add_box", "edit_box")
#: the times of an edit until its answer was on the user's socket: ``e + ON_SOCKET`` [ms]
ON_SOCKET = "_on_socket"
#: Under load a page may take long to answer: waits give up after this long [s] (an answer that
#: slow is still a result, the bar's failure, not the benchmark's).
TIMEOUT_S = 300.0


class Browsers:
    """One headless Chromium per page, each driven from its own thread (Playwright's sync API
    is bound to the thread that started it): :meth:`call` runs a function on a page's thread."""

    def __init__(self) -> None:
        self._threads: list[threading.Thread] = []
        self._inbox: list[list[tuple[Callable[[Any], Any] | None, list[Any], threading.Event]]]
        self._inbox = []
        self._cv = threading.Condition()

    def add(self) -> int:
        """Start a browser on a thread of its own; its index."""
        i = len(self._threads)
        self._inbox.append([])
        ready = threading.Event()
        t = threading.Thread(target=self._loop, args=(i, ready), daemon=True, name=f"browser{i}")
        self._threads.append(t)
        t.start()
        ready.wait()
        return i

    def _loop(self, i: int, ready: threading.Event) -> None:
        from playwright.sync_api import sync_playwright

        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
            ready.set()
            while True:
                with self._cv:
                    self._cv.wait_for(lambda: bool(self._inbox[i]))
                    fn, box, done = self._inbox[i].pop(0)
                if fn is None:  # close
                    browser.close()
                    box.append(None)
                    done.set()
                    return
                try:
                    box.append(fn(browser))
                except Exception as err:  # handed to the caller
                    box.append(err)
                done.set()

    def submit(self, i: int, fn: Callable[[Any], Any] | None) -> Callable[[], Any]:
        """Run ``fn(browser)`` on browser i's thread (None: close it); a function that waits
        for its result (and raises what ``fn`` raised)."""
        box: list[Any] = []
        done = threading.Event()
        with self._cv:
            self._inbox[i].append((fn, box, done))
            self._cv.notify_all()

        def result() -> Any:
            done.wait()
            if isinstance(box[0], Exception):
                raise box[0]
            return box[0]

        return result

    def call(self, i: int, fn: Callable[[Any], Any]) -> Any:
        return self.submit(i, fn)()

    def close(self) -> None:
        """Close every browser (their threads end)."""
        for wait in [self.submit(i, None) for i in range(len(self._threads))]:
            wait()


def renice_browsers() -> int:
    """Give every thread of the browsers this process started our own niceness (Chromium raises
    its GPU and compositor threads to -8 where it may, as root here: then six pages' WebGL
    starve the workbench's server and the machine's other work); the threads changed."""
    import psutil

    ours = os.getpriority(os.PRIO_PROCESS, 0)
    changed = 0
    for proc in psutil.Process().children(recursive=True):
        try:
            for th in proc.threads():
                if os.getpriority(os.PRIO_PROCESS, th.id) < ours:
                    os.setpriority(os.PRIO_PROCESS, th.id, ours)
                    changed += 1
        except (psutil.Error, OSError):  # a thread or process that ended meanwhile
            continue
    return changed


def cpu_snapshot(kinds: dict[int, str] | None = None) -> dict[str, float]:
    """CPU seconds used so far: by this process (the server: GUI answers, scene updates, the
    closed loops) and by its browsers' processes per kind (``gpu-process``: software WebGL,
    ``renderer``: the pages' JavaScript, ``browser`` and the rest), and busy on the whole
    machine (``machine``; the rest of the machine = machine - ours). ``kinds``: pid -> kind
    of child processes to name (the wire users, the closed-loop workers)."""
    import psutil

    me = psutil.Process()
    out = {"server": sum(me.cpu_times()[:2])}
    for proc in me.children(recursive=True):
        try:
            args = proc.cmdline()
            cpu = sum(proc.cpu_times()[:2])
        except psutil.Error:
            continue
        kind = (kinds or {}).get(proc.pid) or next(
            (a[7:] for a in args if a.startswith("--type=")), proc.name()
        )
        out[kind] = out.get(kind, 0.0) + cpu
    t = psutil.cpu_times()
    out["machine"] = sum(t) - t.idle - getattr(t, "iowait", 0.0)
    out["steal"] = getattr(t, "steal", 0.0)  # the hypervisor's: our vCPUs given to others
    return out


def cpu_used(before: dict[str, float], after: dict[str, float], wall_s: float) -> dict[str, Any]:
    """Cores used [CPU s / s] per kind between two :func:`cpu_snapshot` (processes that ended
    meanwhile are not counted), stolen by the hypervisor, and by the rest of the machine."""
    used = {k: (after[k] - before.get(k, 0.0)) / wall_s for k in after}
    ours = sum(v for k, v in used.items() if k not in ("machine", "steal"))
    used["rest_of_machine"] = used["machine"] - ours - used["steal"]
    return {k: round(v, 3) for k, v in used.items()}


def _log(msg: str) -> None:
    """Progress on stderr (the results go to stdout)."""
    print(f"[bench_app_load] {msg}", file=sys.stderr, flush=True)


def _viewport(text: str) -> dict[str, int]:
    w, h = (int(x) for x in text.lower().split("x"))
    return {"width": w, "height": h}


def _wait_episode(b: Browsers, i: int, page: Any, episode: int) -> None:
    """Wait until page i shows the task of demo episode ``episode``."""
    js = wait_for_text_js(f"main-s0-{episode:06d}")
    b.call(i, lambda _: page.wait_for_function(js))


def _closed_loops(page: Any, tab: Any, stop: threading.Event) -> list[float]:
    """Click "Run closed loop" until ``stop``; the page time of each run [s] (click to
    "closed loop n: done")."""
    xy = center(page.get_by_role("button", name="Run closed loop"))
    times = []
    while not stop.is_set():
        n = tab.state.closed_loop.runs + 1
        t0 = time.perf_counter()
        page.mouse.click(*xy)
        page.wait_for_function(wait_for_text_js(f"closed loop {n}: done"), timeout=300_000)
        times.append(time.perf_counter() - t0)
        while tab.state.job.running:  # the job ends just after the page says done
            time.sleep(0.01)
    return times


def _edit_rounds(page: Any, tab: Any, rounds: int, reps: int) -> dict[str, list[float]]:
    """``rounds`` rounds of :func:`time_edits` (cleared in between); ends with one box."""
    out: dict[str, list[float]] = {e: [] for e in EDITS}
    clear = page.get_by_role("button", name="Clear constraints")
    for _ in range(rounds):
        if len(tab.state.constraints):
            page.mouse.click(*center(clear))
            page.wait_for_function(wait_for_text_js("no constraints: survive:"))
        try:
            for e, xs in time_edits(page, tab, reps, TIMEOUT_S).items():
                out[e] += [a.painted_ms for a in xs]
        except Exception as err:
            text = page.inner_text("body")
            i = text.find("survive")
            raise RuntimeError(
                f"tab {tab.state.episode_index}: state has {len(tab.state.constraints)} "
                f"constraint(s), counts {tab.state.counts}; the page shows "
                f"{text[max(0, i - 80) : i + 60]!r}"
            ) from err
    return out


def _leaks(tabs: list[Any], texts: list[str]) -> dict[str, Any]:
    """Each tab's count is the library's for its own constraints (its state and the text its
    user sees, ``texts``); tabs differ where their edits do."""
    own = []
    for tab, text in zip(tabs, texts, strict=True):
        st = tab.state
        n = survivors(tab.fan, st.tolerance, st.constraints)
        own.append(st.counts.surviving == n and f"survive: {n}" in text)
    keys = [
        (t.state.episode_index, json_lib.dumps(t.state.constraints.to_dict())) for t in tabs[:-1]
    ]
    return {
        "counts_are_own": all(own),
        "editor_states_distinct": len(set(keys)) == len(keys),
        "editors_with_one_box": sum(len(t.state.constraints) == 1 for t in tabs[:-1]),
        "closed_loop_tab_constraints": len(tabs[-1].state.constraints),
        "closed_loop_runs_used_no_constraints": tabs[-1].state.closed_loop.n_constraints == 0,
    }


@dataclass
class Run:
    """What one mode's run measured (times [ms], CPU in cores, the leak check)."""

    single: dict[str, list[float]]
    loaded: list[dict[str, Any]]  # per user: times [ms] per edit (and their bases, send times)
    loops: list[float]
    cpu_single: dict[str, Any]
    cpu_load: dict[str, Any]
    load_s: float
    leaks: dict[str, Any]
    extra: dict[str, Any]


def _user(ctx: Any, wb: Any) -> tuple[Any, Any, Any]:
    """Start one wire user's process; (process, its pipe end, its tab) once it is connected."""
    before = set(wb.sessions)
    conn, child = ctx.Pipe()
    proc = ctx.Process(
        target=wire_users.user, args=(wb.server.get_port(), child, TIMEOUT_S), daemon=True
    )
    proc.start()
    if not conn.poll(120.0):
        raise TimeoutError("a wire user did not connect in 120 s")
    if (msg := conn.recv()) != "connected":
        raise RuntimeError(f"a wire user failed to connect: {msg}")
    return proc, conn, wb.new_session(before)


def _edit_plan(tab: Any, episode: int, rounds: int, reps: int, think_s: float) -> dict[str, Any]:
    """Show demo episode ``episode`` in ``tab``; the plan of its user, with the counts the
    library gives for the default box and its two x sizes."""
    tab.load_episode(episode)
    fan, tol = tab.fan, tab.state.tolerance
    box = default_keep_out_box(fan, tol)
    n = survivors(fan, tol, ConstraintSet((box,)))
    return {
        "kind": "edit",
        "episode": f"main-s0-{episode:06d}",
        "add_text": f"constraints (1): survive: {n} valid",
        "sizes": [(x, f"constraints (1): survive: {k} valid") for x, k in two_sizes(fan, tol, box)],
        "rounds": rounds,
        "reps": reps,
        "think_s": think_s,
    }


def _result(conn: Any) -> dict[str, Any]:
    res = conn.recv()
    if isinstance(res, Exception):
        raise res
    return res


def _accumulate(acc: dict[str, float], before: dict[str, float], after: dict[str, float]) -> None:
    """Add the CPU seconds used between two :func:`cpu_snapshot` to ``acc`` (per kind)."""
    for k, v in after.items():
        acc[k] = acc.get(k, 0.0) + v - before.get(k, 0.0)


def _pooled(blocks: list[dict[str, Any]]) -> dict[str, list[float]]:
    """A user's results of several blocks, one list per series (times [ms], send times [s];
    not the final text), in block order."""
    return {k: [x for b in blocks for x in b[k]] for k in blocks[0] if k != "text"}


def run_wire(
    reps: int,
    rounds: int,
    face_ratio: float | None,
    switch_s: float | None,
    think_s: float,
    loop_processes: bool,
    gc_freeze: bool = True,
    loop_nice: int | None = None,
    loop_idle: bool = WORKER_IDLE,
    trace: Path | None = None,
    answers_first: bool = True,
    ab_period_s: float = 0.0,
    ab_what: AbWhat = "answers_first",
    interleave: bool = False,
    closed_loops: bool = True,
) -> Run:
    """The load check with six wire users (:mod:`wire_users`, one process each): the server's
    answers as six users' tabs receive them, without six renderers on this machine's cores.

    The first user's tab alone makes the single-tab edits (the other five tabs connected and
    idle), then all five edit while the sixth runs closed loops. ``interleave``: one round
    alone, one round under load, ``rounds`` times, and one round alone at the end; each load
    round's edits are compared with the single-tab median of the rounds alone just before and
    after it (the same minutes of the machine)."""
    ctx = mp.get_context("spawn")
    cfg = {
        "face_ratio": face_ratio,
        "switch_interval_s": switch_s,
        "gc_freeze": gc_freeze,
        "loop_nice": loop_nice,
        "loop_idle": loop_idle,
        "answers_first": answers_first,
    }
    blocks, per_block = (rounds, 1) if interleave else (1, rounds)
    with serve_workbench(**cfg, closed_loop_processes=loop_processes) as wb:
        if wb.loops is not None:  # the closed-loop worker spawned ahead (its start is not load)
            wb.loops.ready()
        users = [_user(ctx, wb) for _ in range(6)]
        _log("six users connected")
        editors = zip(users[:5], EDITOR_EPISODES, strict=True)
        plans = [_edit_plan(t, ep, per_block, reps, think_s) for (_, _, t), ep in editors]
        for _, _, t in users[:5]:  # a page shows its episode (fan, figures) before its user edits
            if not t.wait_idle(60.0):
                raise TimeoutError("a tab did not finish drawing its episode in 60 s")
        _, loop_conn, loop_tab = users[5]
        kinds = {p.pid: "wire_users" for p, _, _ in users}
        kinds |= {w.proc.pid: "closed_loop_worker" for w in (wb.loops._all if wb.loops else [])}
        acc_single: dict[str, float] = {}
        acc_load: dict[str, float] = {}
        single_s = load_s = 0.0

        def alone() -> dict[str, Any]:
            nonlocal single_s
            cpu0, t0 = cpu_snapshot(kinds), time.perf_counter()
            users[0][1].send(plans[0])
            res = _result(users[0][1])
            single_s += time.perf_counter() - t0
            _accumulate(acc_single, cpu0, cpu_snapshot(kinds))
            _log(f"single tab: { {e: res[e] for e in EDITS} }")
            return res

        singles: list[dict[str, Any]] = []
        block_results: list[list[dict[str, Any]]] = []
        loops: list[float] = []
        tracer = ab = None
        for b in range(blocks):
            singles.append(alone())
            first = loop_tab.state.closed_loop.runs + 1
            if closed_loops:
                loop_conn.send({"kind": "closed_loop", "first_run": first, "think_s": think_s})
                while not loop_tab.state.job.running:  # the first closed loop has started
                    time.sleep(0.01)
            else:  # (a diagnostic: what the five editors cost each other, alone)
                loop_conn.send({"kind": "idle"})
            what = "closed loop running" if closed_loops else "sixth tab idle"
            _log(f"{what}; five users editing (block {b + 1} of {blocks})")
            if b == 0:
                tracer = load_trace.Trace().install(wb.server, wb.foreground) if trace else None
                pids = [p.pid for p, _, _ in users]
                ab = _alternation(wb, ab_what, ab_period_s, pids) if ab_period_s else None
            cpu0, t0 = cpu_snapshot(kinds), time.perf_counter()
            for i, ((_, c, _), plan) in enumerate(zip(users[:5], plans, strict=True)):
                c.send(plan | {"start_delay_s": i * think_s / 5})  # starts spread over one pause
            block_results.append([_result(c) for _, c, _ in users[:5]])
            load_s += time.perf_counter() - t0
            _accumulate(acc_load, cpu0, cpu_snapshot(kinds))
            loop_conn.send("stop")
            looped = _result(loop_conn)
            loops += [ms / 1e3 for ms in looped["closed_loop"]]
        if interleave:
            singles.append(alone())
        loaded: list[dict[str, Any]] = [
            _pooled([blk[i] for blk in block_results]) for i in range(5)
        ]
        if interleave:  # each load block against the rounds alone around it
            keys = _timed_keys(_pooled(singles))
            bases = [
                {k: median(_pooled(singles[b : b + 2])[k]) for k in keys} for b in range(blocks)
            ]
            for i, res in enumerate(loaded):
                res["base_ms"] = {
                    k: [bases[b][k] for b, blk in enumerate(block_results) for _ in blk[i][k]]
                    for k in keys
                }
        single = _pooled(singles)
        extra: dict[str, Any] = {} if ab is None else {f"{ab_what}_ab": ab.stop(single, loaded)}
        if tracer is not None and trace is not None:
            tracer.uninstall()
            _write_trace(trace, tracer, single, loaded, ab)
        texts = [res["text"] for res in block_results[-1]] + [looped["text"]]
        if interleave:  # the first tab's last edits were its last round alone
            texts[0] = singles[-1]["text"]
        leaks = _leaks([t for _, _, t in users], texts)
        for p, c, _ in users:
            c.send("bye")
            p.join(30.0)
    cpu_single = cpu_used({}, acc_single, single_s)
    cpu_load = cpu_used({}, acc_load, load_s)
    if interleave:
        extra["interleaved_single_ms_medians"] = [{e: median(s[e]) for e in EDITS} for s in singles]
    return Run(single, loaded, loops, cpu_single, cpu_load, load_s, leaks, extra)


def _stamped(single: dict[str, Any]) -> bool:
    """Whether the users' kernel stamped every answer's arrival on their sockets (Linux)."""
    return all(x is not None for e in EDITS for x in single.get(e + ON_SOCKET, [None]))


def _timed_keys(single: dict[str, Any]) -> list[str]:
    """The edits' time series the bar applies to: until shown, and until on the socket where
    :func:`_stamped`."""
    return [*EDITS, *(e + ON_SOCKET for e in EDITS)] if _stamped(single) else list(EDITS)


def _ratios(res: dict[str, Any], key: str, single_med: float) -> list[float]:
    """One tab's times ``res[key]`` [ms] over their single-tab median (the interleaved run's
    own median for each, ``res["base_ms"]``, where it has one)."""
    base = res.get("base_ms", {}).get(key) or [single_med] * len(res[key])
    return [x / b for x, b in zip(res[key], base, strict=True)]


def _bar(single: dict[str, Any], loaded: list[dict[str, Any]], until: str = "") -> dict[str, Any]:
    """The bar on the times until shown (``until=""``) or until on the users' sockets
    (``until=ON_SOCKET``): the single-tab medians [ms], the tab alone's own edits against them,
    and every edit under load against its single-tab median."""
    med = {e: median(single[e + until]) for e in EDITS}
    ratios = [r for res in loaded for e in EDITS for r in _ratios(res, e + until, med[e])]
    alone = [x / med[e] for e in EDITS for x in single[e + until]]  # the bar, on the tab alone
    return {
        "single_tab_ms_median": med,
        "single_tab_edits": len(alone),
        "single_tab_edits_within_2x_median": sum(r <= 2.0 for r in alone),
        "single_tab_worst_ratio": max(alone),
        "edits_under_load": len(ratios),
        "edits_within_2x_single": sum(r <= 2.0 for r in ratios),
        "worst_ratio": max(ratios),
        "median_ratio": median(ratios),
        "bar_every_edit_within_2x": all(r <= 2.0 for r in ratios),
    }


def _on_socket_bar(single: dict[str, Any], loaded: list[dict[str, Any]]) -> dict[str, Any]:
    """:func:`_bar` on the times until each answer was on its user's socket (the kernel's
    stamp: without the user process's own wait for a core and its interpreter, which a user on
    a machine of their own does not share with the server), and that wait itself [ms]."""

    def user(res: dict[str, Any]) -> list[float]:  # shown minus on the socket [ms]
        return [a - b for e in EDITS for a, b in zip(res[e], res[e + ON_SOCKET], strict=True)]

    user_load = [x for res in loaded for x in user(res)]
    return {
        **_bar(single, loaded, ON_SOCKET),
        # shown minus on the socket: the user process reading, decoding and applying it [ms]
        "user_process_ms": {
            "single_median": median(user(single)),
            "load_median": median(user_load),
            "load_p95": float(np.percentile(user_load, 95)),
            "load_max": max(user_load),
        },
    }


def _timed_edits(
    loaded: list[dict[str, Any]], until: str = ""
) -> Iterator[tuple[int, str, int, float, float]]:
    """Each timed edit of the editing users: (tab, edit, its number, when it left [s,
    perf_counter], how long its answer took [ms]: until shown, or until on the user's socket
    with ``until=ON_SOCKET``)."""
    for i, res in enumerate(loaded):
        for e in EDITS:
            for k, (at, ms) in enumerate(zip(res[f"{e}_at"], res[e + until], strict=True)):
                yield i, e, k, at, ms


class Heartbeat:
    """A thread of the server's process that sleeps 1 ms over and over while ``on`` (the
    tracer's heartbeat alone: does a process that never idles answer sooner on this VM?)."""

    def __init__(self) -> None:
        self.on = False
        threading.Thread(target=self._loop, daemon=True).start()

    def _loop(self) -> None:
        while True:
            time.sleep(0.001 if self.on else 0.05)


class Alternation:
    """A lever of the server turned on and off every ``period_s`` during the load phase, so
    that both arms meet the same machine (its noise varies from minute to minute here): each
    edit counts for the arm that was on when it left. ``set_on(bool)`` turns it; it is left
    in its default state, ``default_on``, at the end."""

    def __init__(
        self, set_on: Callable[[bool], None], period_s: float, default_on: bool = True
    ) -> None:
        self.set_on, self.period_s, self.default_on = set_on, period_s, default_on
        self.switches: list[tuple[float, bool]] = [(time.perf_counter(), True)]
        set_on(True)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        on = True
        while not self._stop.wait(self.period_s):
            on = not on
            self.set_on(on)
            self.switches.append((time.perf_counter(), on))

    def on_at(self, t: float) -> bool:
        """Whether the lever was on at ``t`` [s, perf_counter]."""
        on = self.switches[0][1]
        for at, state in self.switches:
            if at > t:
                break
            on = state
        return on

    def stop(self, single: dict[str, Any], loaded: list[dict[str, Any]]) -> dict[str, Any]:
        """Stop alternating; per arm: edits, within 2x, median and worst ratio to the
        single-tab median, and the times [ms]; the same until on the users' sockets
        (``on_socket``, where they were stamped)."""
        self._stop.set()
        self._thread.join()
        self.set_on(self.default_on)
        arms = self._arms(single, loaded, "")
        if _stamped(single):
            sock = self._arms(single, loaded, ON_SOCKET)
            for arm in arms:
                arms[arm]["on_socket"] = sock[arm]
        return {"period_s": self.period_s, "switches": len(self.switches), **arms}

    def _arms(
        self, single: dict[str, Any], loaded: list[dict[str, Any]], until: str
    ) -> dict[str, dict[str, Any]]:
        base = {e: median(single[e + until]) for e in EDITS}
        ratios: dict[str, list[float]] = {"on": [], "off": []}
        times: dict[str, list[float]] = {"on": [], "off": []}
        for _, e, _, at, ms in _timed_edits(loaded, until):
            arm = "on" if self.on_at(at) else "off"
            ratios[arm].append(ms / base[e])
            times[arm].append(ms)
        return {
            arm: {
                "edits": len(r),
                "within_2x": sum(x <= 2.0 for x in r),
                "median_ratio": median(r) if r else None,
                "worst_ratio": max(r) if r else None,
                "ms_median": median(times[arm]) if r else None,
                "ms_p95": float(np.percentile(times[arm], 95)) if r else None,
                "ms_max": max(times[arm]) if r else None,
            }
            for arm, r in ratios.items()
        }


def _worker_pids(wb: Any, what: AbWhat, required: bool = True) -> list[int]:
    """The process ids of the server's closed-loop workers (``--ab-what what`` needs them
    unless not ``required``: then none without workers)."""
    if wb.loops is None:
        if required:
            raise SystemExit(f"--ab-what {what} needs closed-loop worker processes")
        return []
    return [w.proc.pid for w in wb.loops._all]


def _default_slice_s() -> float:
    """The slice this thread runs with [s], once a short one asked for has been read back
    (else ``--ab-what slice`` cannot work here: ``SystemExit`` with the reason)."""
    try:
        default = slice_s()
    except OSError as err:
        raise SystemExit(f"--ab-what slice needs sched_getattr: {err}") from err
    took = set_slice(SLICE_SERVER_S) and abs(slice_s() - SLICE_SERVER_S) < 1e-9
    set_slice(default)
    if not took:
        raise SystemExit("--ab-what slice needs Linux 6.12+ (a fair thread's slice set)")
    return default


def _idle_switch(pids: Sequence[int], every_thread: bool) -> Callable[[bool], None]:
    """Put processes ``pids`` under ``SCHED_IDLE`` (on) or back under ``SCHED_OTHER`` (off):
    their main threads, or ``every_thread`` (a thread that has just ended is passed over)."""

    def switch(on: bool) -> None:
        policy = os.SCHED_IDLE if on else os.SCHED_OTHER
        for pid in pids:
            if not every_thread:
                os.sched_setscheduler(pid, policy, os.sched_param(0))
                continue
            for tid in threads_of(pid):
                with contextlib.suppress(OSError):
                    os.sched_setscheduler(tid, policy, os.sched_param(0))

    return switch


def _pin_switch(
    what: AbWhat, pins: Callable[[list[int]], list[tuple[Sequence[int], list[int]]]]
) -> Callable[[bool], None]:
    """Pin every thread of each group of processes to its cores (on), or free them on all
    (off): ``pins(cores)`` gives the groups, ``(pids, their cores)``, from this machine's
    cores (``--ab-what what`` needs two or more: ``SystemExit`` with the reason)."""
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        raise SystemExit(f"--ab-what {what} needs two cores or more, this has {cores}")
    groups = pins(cores)

    def pin(on: bool) -> None:
        for pids, mine in groups:
            for tid in (t for pid in pids for t in threads_of(pid)):
                with contextlib.suppress(OSError):  # a thread that has just ended
                    os.sched_setaffinity(tid, mine if on else cores)

    return pin


def _alternation(wb: Any, what: AbWhat, period_s: float, users: Sequence[int] = ()) -> Alternation:
    """The A/B of ``what``: the answers-first gate, the closed-loop workers under
    ``SCHED_IDLE`` (left as ``--loop-idle`` says), a heartbeat thread (off by default), the
    constraint fields kept for reuse, the answer sent before the callback goes on, a 1 ms
    switch interval (off by default: the interval the server had), short slices for the server
    and long ones for the workers, the workers pinned to one core, or the wire users (process
    ids ``users``) under ``SCHED_IDLE`` (the last three off by default)."""
    if what == "users_idle":  # every thread of the users' processes idle, or back to normal
        return Alternation(_idle_switch(users, every_thread=True), period_s, default_on=False)
    if what == "loop_user_idle":  # the same for the closed-loop user alone (the sixth)
        return Alternation(_idle_switch(users[5:], every_thread=True), period_s, default_on=False)
    if what == "loop_idle":  # the workers' main threads under SCHED_IDLE, or back at nice
        switch = _idle_switch(_worker_pids(wb, what), every_thread=False)
        return Alternation(switch, period_s, default_on=wb.cfg.loop_idle)
    if what == "slice":  # the server's threads on a short slice, the workers' on a long one
        workers = _worker_pids(wb, what, required=False)
        default = _default_slice_s()

        def slices(on: bool) -> None:
            set_process_slice(SLICE_SERVER_S if on else default, os.getpid())
            for pid in workers:
                set_process_slice(SLICE_WORKER_S if on else default, pid)

        return Alternation(slices, period_s, default_on=False)
    if what == "affinity":  # the workers pinned to the last core, or free on all of them
        workers = _worker_pids(wb, what)
        return Alternation(_pin_switch(what, lambda c: [(workers, c[-1:])]), period_s, False)
    if what == "split":  # the server on the first core, the users on the last, or all free
        split = _pin_switch(what, lambda c: [([os.getpid()], c[:1]), (users, c[-1:])])
        return Alternation(split, period_s, default_on=False)
    if what == "switch_interval":  # the interpreter's switch interval at 1 ms, or as it was
        was = sys.getswitchinterval()
        return Alternation(lambda on: sys.setswitchinterval(1e-3 if on else was), period_s, False)
    if what == "reuse_editors":  # kept constraint fields shown again, or new ones mounted

        def reuse(on: bool) -> None:
            for tab in list(wb.sessions.values()):
                tab.gui.reuse_editors = on

        return Alternation(reuse, period_s)
    if what == "send_first":  # a callback lets the loop send its flushed answer, or goes on
        return Alternation(lambda on: setattr(wb.foreground, "send_first", on), period_s)
    if what == "on_loop":  # quick answers on viser's event loop, or on its thread pool
        return Alternation(lambda on: setattr(wb.foreground, "on_loop", on), period_s)
    if what == "heartbeat":
        beat = Heartbeat()
        return Alternation(lambda on: setattr(beat, "on", on), period_s, default_on=False)
    return Alternation(lambda on: setattr(wb.foreground, "enabled", on), period_s)


def _write_trace(
    dest: Path,
    tracer: load_trace.Trace,
    single: dict[str, Any],
    loaded: list[dict[str, Any]],
    ab: Alternation | None = None,
) -> None:
    """The slow edits under load, each with what overlapped it in the server (to ``dest``;
    with an A/B ``ab``, the heartbeats' lateness per arm)."""
    lines = []
    slow: list[tuple[float, float]] = []
    stamped = _stamped(single)
    for e in EDITS:
        edits = []
        for i, x, k, at, ms in _timed_edits(loaded):
            if x == e:
                sock = f" (on the socket {loaded[i][e + ON_SOCKET][k]:.1f} ms)" if stamped else ""
                edits.append((f"tab {i} {e} {k}{sock}", at, ms))
        base = median(single[e])
        lines += load_trace.explain(tracer, edits, base)
        slow += [(at, at + ms / 1e3) for _, at, ms in edits if ms > 2.0 * base]
    lines += ["", "heartbeats held over 10 ms, with what ran meanwhile:", *load_trace.holds(tracer)]
    arm_on = None if ab is None else ab.on_at
    lines += ["", *load_trace.costs(tracer, slow), *load_trace.lateness(tracer, arm_on)]
    kinds = sorted({k for k, *_ in tracer.spans})
    for kind in kinds:
        spans = sorted(1e3 * (b - a) for k, _, a, b in tracer.spans if k == kind)
        lines.append(
            f"{kind}: {len(spans)} spans, median {median(spans):.1f} ms, max {spans[-1]:.1f} ms"
        )
    dest.write_text("\n".join(lines) + "\n")
    _log(f"trace: {dest}")


def run_browser(
    reps: int, rounds: int, vp: dict[str, int], face_ratio: float | None, answers_first: bool
) -> Run:
    """The load check with six headless Chromium pages (each its own browser)."""
    b = Browsers()
    stop = threading.Event()  # ends the closed-loop runner
    reniced = [0]
    with serve_workbench(face_ratio=face_ratio, answers_first=answers_first) as wb:
        try:
            pages: list[Any] = []
            tabs: list[Any] = []

            def open_one() -> None:
                i = b.add()
                page, tab = b.call(i, lambda br: open_tab(br, wb, vp))
                b.call(i, lambda _: page.set_default_timeout(1e3 * TIMEOUT_S))
                renice_browsers()
                pages.append(page)
                tabs.append(tab)

            open_one()  # the single-tab phase: this page alone
            _log("page 1 open; single-tab edits")
            ep0 = EDITOR_EPISODES[0]
            tabs[0].load_episode(ep0)
            _wait_episode(b, 0, pages[0], ep0)
            cpu0 = cpu_snapshot()
            t0 = time.perf_counter()
            single = b.call(0, lambda _: _edit_rounds(pages[0], tabs[0], rounds, reps))
            cpu_single = cpu_used(cpu0, cpu_snapshot(), time.perf_counter() - t0)
            _log(f"single tab: {single}")
            for _ in range(5):
                open_one()
                _log(f"page {len(pages)} open")
            for i, ep in enumerate(EDITOR_EPISODES):
                tabs[i].load_episode(ep)
            for i, ep in enumerate(EDITOR_EPISODES):
                _wait_episode(b, i, pages[i], ep)
            runner = b.submit(5, lambda _: _closed_loops(pages[5], tabs[5], stop))

            def renice_now_and_then() -> None:  # Chromium starts threads as it goes
                while not stop.wait(5.0):
                    reniced[0] += renice_browsers()

            threading.Thread(target=renice_now_and_then, daemon=True).start()
            while not tabs[5].state.job.running:  # the first closed loop has started
                time.sleep(0.01)
            _log(f"closed loop running; five tabs editing ({renice_browsers()} threads reniced)")
            cpu0 = cpu_snapshot()
            t0 = time.perf_counter()
            waits = [
                b.submit(i, lambda _, i=i: _edit_rounds(pages[i], tabs[i], rounds, reps))  # type: ignore[misc]
                for i in range(5)
            ]
            try:
                loaded = [w() for w in waits]
            finally:
                load_s = time.perf_counter() - t0
                cpu_load = cpu_used(cpu0, cpu_snapshot(), load_s)
                stop.set()
                loops = runner()
            texts = [b.call(i, lambda _, p=p: p.inner_text("body")) for i, p in enumerate(pages)]  # type: ignore[misc]
            leaks = _leaks(tabs, texts)
        finally:
            stop.set()
            b.close()
    return Run(
        single,
        loaded,
        loops,
        cpu_single,
        cpu_load,
        load_s,
        leaks,
        {"threads_reniced_during_load": reniced[0]},
    )


def main(
    mode: Literal["wire", "browser"] = "wire",
    json: bool = False,
    write: bool = False,
    reps: int = 4,
    rounds: int = 3,
    viewport: str = f"{VIEWPORT['width']}x{VIEWPORT['height']}",
    face_ratio: float | None = None,
    switch_interval_s: float | None = None,
    think_s: float = wire_users.THINK_S,
    closed_loop_processes: bool = True,
    gc_freeze: bool = True,
    loop_nice: int | None = None,
    loop_idle: bool = WORKER_IDLE,
    out: Path | None = None,
    trace: Path | None = None,
    answers_first: bool = True,
    ab_period_s: float = 0.0,
    ab_what: AbWhat = "answers_first",
    interleave: bool = False,
    closed_loops: bool = True,
) -> None:
    """Single-tab edit times, then five tabs editing while a sixth runs closed loops; print
    the medians, ratios and the leak check (``--write``: also to ``out``, default
    ``OUT[mode]``, with provenance)."""
    vp = _viewport(viewport)
    if interleave and (mode != "wire" or ab_period_s):
        raise SystemExit("--interleave is a wire-mode run of its own: drop --ab-period-s / --mode")
    t_start = time.perf_counter()
    if mode == "wire":
        r = run_wire(
            reps,
            rounds,
            face_ratio,
            switch_interval_s,
            think_s,
            closed_loop_processes,
            gc_freeze,
            loop_nice,
            loop_idle,
            trace,
            answers_first,
            ab_period_s,
            ab_what,
            interleave,
            closed_loops,
        )
    else:
        r = run_browser(reps, rounds, vp, face_ratio, answers_first)
    single, loaded, loops, leaks = r.single, r.loaded, r.loops, r.leaks
    cpu_single, cpu_load, load_s = r.cpu_single, r.cpu_load, r.load_s
    bar = _bar(single, loaded)
    single_med = bar["single_tab_ms_median"]
    per_tab = []
    for i, res in enumerate(loaded):
        row: dict[str, Any] = {"episode": EDITOR_EPISODES[i]}
        for e in EDITS:
            row[f"{e}_ms_median"] = median(res[e])
            row[f"{e}_ratio"] = median(_ratios(res, e, single_med[e]))
            row[f"{e}_ms_max"] = max(res[e])
        per_tab.append(row)
    edits, within = bar["edits_under_load"], bar["edits_within_2x_single"]
    alone, alone_within = bar["single_tab_edits"], bar["single_tab_edits_within_2x_median"]
    res_out: dict[str, Any] = {
        "single_tab_ms_median": single_med,
        "single_tab_edits": alone,
        "single_tab_edits_within_2x_median": alone_within,
        "single_tab_worst_ratio": bar["single_tab_worst_ratio"],
        # is the load's tail heavier than the tab's alone? (one-sided Fisher's exact test on the
        # edits over 2x: a small p says the load adds misses the machine alone does not make)
        "misses_load_vs_alone_fisher_p": float(
            fisher_exact(
                [[edits - within, within], [alone - alone_within, alone_within]],
                alternative="greater",
            ).pvalue
        ),
        "cores_used_single_tab": cpu_single,
        "per_tab": per_tab,
        "edits_under_load": edits,
        "edits_within_2x_single": within,
        "worst_ratio": bar["worst_ratio"],
        "median_ratio": bar["median_ratio"],
        "bar_every_edit_within_2x": bar["bar_every_edit_within_2x"],
        "bar_every_tab_median_within_2x": all(
            r[f"{e}_ratio"] <= 2.0 for r in per_tab for e in EDITS
        ),
        "closed_loops_during_load": len(loops),
        "closed_loop_page_s_median": median(loops) if loops else None,
        "load_phase_s": load_s,
        "cores_used_during_load": cpu_load,
        "leaks": leaks,
        "no_leaks": leaks["counts_are_own"]
        and leaks["editor_states_distinct"]
        and leaks["closed_loop_tab_constraints"] == 0,
        # the same bar until each answer was on its user's socket (wire mode, on Linux)
        "on_socket": _on_socket_bar(single, loaded) if _stamped(single) else None,
        **r.extra,
        "config": {
            "mode": mode,
            "reps": reps,
            "rounds": rounds,
            "interleave": interleave,
            "viewport": vp if mode == "browser" else None,
            "think_s": think_s if mode == "wire" else None,
            "closed_loop_processes": closed_loop_processes,
            "closed_loops_during_load": closed_loops,
            "gc_freeze": gc_freeze,
            "answers_first": answers_first,
            "loop_nice": WORKER_NICE if loop_nice is None else loop_nice,
            "loop_idle": loop_idle,
            "face_ratio": face_ratio,
            "switch_interval_s": sys.getswitchinterval(),
            "cpus": os.cpu_count(),
            "loadavg_at_end": os.getloadavg(),
        },
        "wall_s": time.perf_counter() - t_start,
        "samples_ms": {"single": single, "loaded": loaded},
    }
    if write:
        dest = out or OUT[mode]
        if mode == "browser":
            write_json_with_provenance(dest, res_out, browser=str(CHROMIUM))
        else:
            write_json_with_provenance(dest, res_out)
    if json:
        print(json_lib.dumps({k: v for k, v in res_out.items() if k != "samples_ms"}, indent=1))
        return
    for e in EDITS:
        print(f"single tab {e:9s} {single_med[e]:8.1f} ms")
    for row in per_tab:
        cells = "  ".join(
            f"{e} {row[f'{e}_ms_median']:7.1f} ms (x{row[f'{e}_ratio']:.2f})" for e in EDITS
        )
        print(f"tab ep {row['episode']:2d}: {cells}")
    print(
        f"{within}/{edits} edits within 2x single-tab; worst x{bar['worst_ratio']:.2f}; "
        f"{len(loops)} closed loops meanwhile; no leaks: {res_out['no_leaks']}"
    )
    if (sock := res_out["on_socket"]) is not None:
        print(
            f"on the users' sockets: {sock['edits_within_2x_single']}/{sock['edits_under_load']}"
            f" edits within 2x single-tab ({sock['single_tab_ms_median']} ms); worst "
            f"x{sock['worst_ratio']:.2f}; the user processes' own share {sock['user_process_ms']}"
        )
    print(f"cores used, single tab: {cpu_single}")
    print(f"cores used, under load: {cpu_load}")
    for name, ab in r.extra.items():
        if not name.endswith("_ab"):
            print(f"{name}: {ab}")
            continue
        for arm in ("on", "off"):
            a = ab[arm]
            print(
                f"{name} {arm:3s}: {a['within_2x']}/{a['edits']} within 2x, median "
                f"x{a['median_ratio'] or 0:.2f}, worst x{a['worst_ratio'] or 0:.2f}; "
                f"{a['ms_median'] or 0:.1f} ms median, p95 {a['ms_p95'] or 0:.1f}, "
                f"max {a['ms_max'] or 0:.1f}"
            )


if __name__ == "__main__":
    tyro.cli(main)
