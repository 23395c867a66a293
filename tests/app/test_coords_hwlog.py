"""The strategy-coordinate panel, the waist curves, the plots' time cursor and the hardware-log
viewer, driven through real tabs (headless viser clients) with the shipped demo data and a log
simulated from an E5 command file."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

from ambit_lab.hardware import (
    EncoderLog,
    HardwareError,
    LogImportError,
    LogSchemaError,
    SealError,
    analyze,
    load_command_file,
    read_log,
    simulate_supported,
    verify_seal,
    write_csv,
    write_log,
    write_mcap,
)
from ambit_lab.model import Robot
from ambit_lab.planner.fan import tolerance_index
from ambit_lab.provenance import REPO
from ambit_lab.viz.fan import SELECTED_RGB, fan_styles
from ambit_lab.viz.workbench.hwlog import read_encoder_log

COMMAND = REPO / "results" / "e5" / "commands" / "ep5_b1.json"
STALE_LOG = REPO / "results" / "e5" / "logs" / "ep5_b1_pd.parquet"  # an older E5 run's log


@pytest.fixture(scope="module")
def sim_log(r1: Robot, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, EncoderLog]:
    """The E5 demo log: ep 5 ``b1`` on the supported robot, position control (about 1 s)."""
    log = simulate_supported(r1, load_command_file(COMMAND))
    return write_log(log, tmp_path_factory.mktemp("hw") / "ep5_b1_pd.parquet"), log


def _lines(s: Any, kind: str = "oracle") -> dict[tuple[int, int], dict]:
    """(coordinate, line) -> the trace that draws it, in the figure the panel sent (lines of
    one style share a trace); each line in exactly one trace."""
    out: dict[tuple[int, int], dict] = {}
    for tr in s.coords.plot.figure["data"]:
        m = tr["meta"]
        if m["kind"] == kind:
            for k in m["k"]:
                assert (m["coord"], k) not in out
                out[m["coord"], k] = tr
    return out


def _rgb(c: Any) -> str:
    return "rgb({},{},{})".format(*(int(v) for v in c))


def test_coordinate_panel_styles_candidates_and_samples(open_tab: Callable[[], Any]) -> None:
    """The panel draws every candidate once per coordinate in its validity colour; a keep-out
    box strikes out (dotted) exactly the candidates ConstraintSet.filter removes, the count of
    the state and of the fan's counts; a draw of 16 samples adds their 8 x 16 lines, dashed."""
    s = open_tab()
    s.load_episode(18)
    assert s.wait_idle()
    K = len(s.fan)
    oracle = _lines(s)
    assert set(oracle) == {(c, k) for c in range(8) for k in range(K)}
    valid = s.fan.valid[:, tolerance_index(s.state.tolerance)]
    rgb, _ = fan_styles(valid, np.ones(K, bool), s.state.selected)
    assert all(tr["line"]["color"] == _rgb(rgb[k]) for (_, k), tr in oracle.items())
    assert {tr["line"]["dash"] for tr in oracle.values()} == {"solid"}
    print(f"coordinate plot: {len(s.coords.plot.figure['data'])} traces for {8 * K} lines")

    s.gui.add_box_btn.value = True  # a click
    assert s.wait_idle()
    removed = set(np.flatnonzero(~s.state.constraints.filter(s.fan.strategies)).tolist())
    assert 0 < len(removed) < K
    oracle = _lines(s)
    dotted = {(c, k) for (c, k), tr in oracle.items() if tr["line"]["dash"] == "dot"}
    assert dotted == {(c, k) for c in range(8) for k in removed}
    assert int(s.state.coords.struck.sum()) == len(removed) == s.state.counts.struck_out

    s.sample()
    assert s.wait_idle(60.0)
    samples = _lines(s, "sample")
    assert set(samples) == {(c, k) for c in range(8) for k in range(16)}
    assert s.state.coords.n_samples == 16
    assert {tr["line"]["dash"] for tr in samples.values()} <= {"dash", "dot"}


def test_picker_and_waist_curve_select(open_tab: Callable[[], Any]) -> None:
    """The panel's picker (plotly lines cannot be clicked in viser 1.1) selects candidate 7 as
    a click does: state, the fan's dropdown, the panel's highlight; a click on candidate 4's
    waist curve selects candidate 4 and the picker follows."""
    s = open_tab()
    s.load_episode(18)
    assert s.wait_idle()
    s.coords.pick(7)
    assert s.state.selected == 7
    assert s.gui.candidate_dd.value == s.fan.label(7)
    assert s.wait_idle()
    mine = [tr for (_, k), tr in _lines(s).items() if k == 7]
    assert len(mine) == 8
    assert {(tr["line"]["color"], tr["line"]["width"]) for tr in mine} == {
        (_rgb(SELECTED_RGB), 2.5)
    }
    assert s.state.coords.selected == 7
    for entry in s.scene.waist.view.tubes[4]._impl.click_cb:  # what viser runs on a click
        entry.callback(None)
    assert s.state.selected == 4 and s.coords.picker.value == s.fan.label(4)


def test_cursor_follows_seek_and_playback_throttled(open_tab: Callable[[], Any]) -> None:
    """A seek puts the cursor of the coordinate plot (one line per subplot) and of the execution
    plot at that time; during 1 s of playback (20 clock ticks) the cursor moves at most
    1 s / period + 2 times (the workbench's period: 0.5 s), and on pause it stands at the
    paused time."""
    s = open_tab()
    s.load_episode(7)
    s.seek(1.3)
    assert s.wait_idle()
    assert s.coords.plot.cursor_s == 1.3 and s.gui.exec_plot.cursor_s == 1.3
    shapes = s.coords.plot.figure["layout"]["shapes"]
    assert [sh["x0"] for sh in shapes if sh.get("name") == "cursor"] == [1.3] * 8
    s.seek(0.0)
    assert s.wait_idle()
    moves0 = s.coords.plot.stats.cursor_moves
    s.play()
    time.sleep(1.0)
    s.pause()
    assert s.wait_idle()
    moves = s.coords.plot.stats.cursor_moves - moves0
    print(
        f"cursor: {moves} moves in 1 s of playback; server side {s.coords.plot.stats.cursor_ms:.2f}"
        f" ms and {s.coords.plot.stats.message_bytes} bytes per move (coordinate plot)"
    )
    assert s.cursor.period_s == s.cfg.cursor_period_s == 0.5
    assert 2 <= moves <= 1.0 / s.cursor.period_s + 2
    assert s.state.playback_t_s > 0.5
    assert s.coords.plot.cursor_s == round(s.state.playback_t_s, 3)
    assert s.gui.exec_plot.cursor_s == round(s.state.playback_t_s, 3)


def test_magnification_scales_the_waist_curves(open_tab: Callable[[], Any]) -> None:
    """The magnification slider redraws the waist curves (chest paths) magnified about the
    home chest point: the widest curve's drawn extent grows 4 times (less the tube radius);
    the toggle hides and shows them."""
    s = open_tab()
    s.load_episode(18)
    assert s.wait_idle()
    waist = s.scene.waist
    assert waist.paths_m is not None and len(waist.view.tubes) == len(s.fan)
    r = waist.view.radius_m
    k = int(np.argmax([np.ptp(p, axis=0).sum() for p in waist.paths_m]))

    def extent() -> np.ndarray:
        v = np.asarray(waist.view.tubes[k].vertices)
        return v.max(axis=0) - v.min(axis=0)

    e1 = extent()
    s.gui.magnify_sl.value = 4.0
    assert s.wait_idle()
    np.testing.assert_allclose(extent() - 2 * r, 4.0 * (e1 - 2 * r), rtol=0.05, atol=2e-3)
    v, n = np.asarray(waist.view.tubes[k].vertices), waist.view.sides
    ends = np.stack([v[:n].mean(axis=0), v[-n:].mean(axis=0)])  # the end rings' centres
    np.testing.assert_allclose(ends, waist.magnify(waist.paths_m[k][[0, -1]]), atol=1e-4)
    s.gui.waist_cb.value = False
    assert s.wait_idle()
    assert not s.state.waist_curves and not waist.view.tubes
    s.gui.waist_cb.value = True
    assert s.wait_idle()
    assert len(waist.view.tubes) == len(s.fan)


def test_hardware_log_opens_and_replays(
    open_tab: Callable[[], Any], sim_log: tuple[Path, EncoderLog], r1: Robot
) -> None:
    """Opening the simulated E5 log with its command file replays it: the time range is the
    log's, the robot at a log sample time has that sample's encoder joints, the ghost the
    command file's; the plots hold the library analysis' series on the log's cursor (the task's
    plots keep theirs); play advances; closing returns to the task."""
    path, log = sim_log
    s = open_tab()
    assert s.wait_idle(60.0)  # the tab's first episode loaded (a load resets its clock to 0)
    task_T = s.state.duration_s
    s.seek(1.0)
    s.hwlog.open(str(path), str(COMMAND))
    assert s.wait_idle(60.0)
    hs = s.state.hwlog
    assert hs.status == "open" and hs.active, hs.reason
    assert "SIMULATED" in s.hwlog.note_md.content
    assert s.state.duration_s == pytest.approx(log.t_s[-1])
    assert s.gui.time_slider.max == pytest.approx(round(log.t_s[-1], 2))

    i = 1200
    t = float(log.t_s[i])
    s.seek(t)
    assert s.wait_idle()
    q_drawn = r1.q_from_qpos(s.scene._mj.qpos)
    np.testing.assert_allclose(q_drawn[r1.index.pin_q], log.q_rad[i], atol=1e-9)
    ghost = s.hwlog.ghost_qpos
    assert ghost is not None
    cmd = load_command_file(COMMAND)
    q_plan = cmd.interpolate(np.array([t]))[0][0]
    np.testing.assert_allclose(r1.q_from_qpos(ghost)[r1.index.pin_q], q_plan, atol=1e-9)

    a = analyze(r1, log, cmd)
    traces = {tr["name"]: tr for tr in s.hwlog.plot.figure["data"]}
    step = slice(None, None, 5)
    np.testing.assert_allclose(
        traces["pelvis measured"]["y"], 100 * a.series.pelvis_meas_m[step], atol=6e-4
    )
    np.testing.assert_allclose(
        traces["pelvis commanded"]["y"], 100 * a.series.pelvis_cmd_m[step], atol=6e-4
    )
    np.testing.assert_allclose(
        traces["right hand"]["y"], 1e3 * a.series.hand_err_m[step, 1], atol=6e-4
    )
    arm = s.hwlog.arm_joints
    pred = 1e3 * np.median(np.abs(a.series.offset_pred_rad[step][:, arm]), axis=1)
    np.testing.assert_allclose(traces["predicted tau/kp"]["y"], pred, atol=6e-4)
    worst = 1e3 * np.abs(a.series.joint_err_rad[step]).max(axis=1)
    np.testing.assert_allclose(traces["worst joint"]["y"], worst, atol=6e-4)
    assert hs.analysis is not None and hs.analysis.hand_err_mean_m == pytest.approx(
        a.hand_err_mean_m
    )
    assert s.hwlog.plot.cursor_s == round(t, 3)
    assert s.coords.plot.cursor_s == 1.0  # the task's plots keep theirs: another clock

    s.play()
    time.sleep(0.5)
    s.pause()
    assert s.state.playback_t_s > t + 0.2 and hs.active
    s.hwlog.close()
    assert s.wait_idle()
    assert hs.status == "closed" and s.state.duration_s == pytest.approx(task_T)
    assert s.hwlog.ghost_qpos is None
    s.seek(0.5)
    assert s.wait_idle()
    assert s.coords.plot.cursor_s == 0.5 and s.gui.exec_plot.cursor_s == 0.5


def test_bad_pairs_are_refused_with_the_library_reason(
    open_tab: Callable[[], Any], sim_log: tuple[Path, EncoderLog], tmp_path: Path
) -> None:
    """A command file with one byte flipped, a log missing a column, and a log recorded with
    another command file are each refused, the panel showing the library's own reason."""
    path, _ = sim_log
    raw = bytearray(COMMAND.read_bytes())
    at = raw.index(b'"q_rad":[[') + 12
    while not chr(raw[at]).isdigit():
        at += 1
    raw[at] ^= 1  # a digit stays a digit: the content, not the syntax, changes
    tampered = tmp_path / "tampered.json"
    tampered.write_bytes(bytes(raw))
    assert not verify_seal(tampered).ok
    with pytest.raises(SealError) as seal_err:
        load_command_file(tampered)

    table = pq.read_table(path)
    no_column = tmp_path / "no_column.parquet"
    pq.write_table(table.drop_columns(["q_rad.waist_yaw_joint"]), no_column)
    with pytest.raises(LogSchemaError) as schema_err:
        read_log(no_column)

    s = open_tab()
    cases = [(path, tampered, seal_err.value), (no_column, COMMAND, schema_err.value)]
    if STALE_LOG.exists():  # a log of an older E5 run, whose command file was since re-sealed
        with pytest.raises(HardwareError) as pair_err:
            analyze(s.data.robot, read_log(STALE_LOG), load_command_file(COMMAND))
        cases.append((STALE_LOG, COMMAND, pair_err.value))
    for log_path, cmd_path, err in cases:
        s.hwlog.open(str(log_path), str(cmd_path))
        assert s.wait_idle(60.0)
        hs = s.state.hwlog
        assert hs.status == "refused" and not hs.active
        assert hs.reason == str(err)
        assert s.hwlog.note_md.content == f"**refused**: {err}"
        assert s.state.duration_s == pytest.approx(s.state.task.duration_s)
    assert "does not match the seal" in str(seal_err.value)
    assert "missing column" in str(schema_err.value)


def test_logs_open_in_every_format(sim_log: tuple[Path, EncoderLog], tmp_path: Path) -> None:
    """The viewer reads a log by its suffix: parquet, CSV and MCAP give the same log; another
    suffix is refused with the formats it takes."""
    _, log = sim_log
    cut = {name: getattr(log, name)[:50] for name in log.__dataclass_fields__ if name != "header"}
    small = EncoderLog(header=log.header, **cut)
    paths = [
        write_log(small, tmp_path / "a.parquet"),
        write_csv(small, tmp_path / "a.csv"),
        write_mcap(small, tmp_path / "a.mcap"),
    ]
    for p in paths:
        assert read_encoder_log(p).equals(small), p
    with pytest.raises(LogImportError, match=r"\.parquet, \.csv, \.mcap"):
        read_encoder_log(tmp_path / "a.txt")
