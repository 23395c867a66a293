"""``ambit robots``: list, describe, check and fetch the robot models."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.table import Table

from ambit_lab.cli.common import JsonFlag, console, err_console, fail, print_json
from ambit_lab.model import (
    ModelError,
    fetch_assets,
    load_robot,
    load_robot_cfg,
    resolve_asset_dir,
    robot_names,
)
from ambit_lab.model.assets import cache_root

app = typer.Typer(
    help="Robot models: list, info, consistency checks, asset download.", no_args_is_help=True
)


@app.command("list")
def list_robots(as_json: JsonFlag = False) -> None:
    """List the robots that have a config, and whether their upstream files are found."""
    rows = []
    for name in robot_names():
        cfg = load_robot_cfg(name)
        try:
            where = str(resolve_asset_dir(cfg))
        except ModelError:
            where = None
        rows.append({"name": name, "description": cfg.description, "assets": where})
    if as_json:
        print_json(rows)
        return
    table = Table("robot", "description", "upstream files")
    for row in rows:
        table.add_row(row["name"], row["description"], row["assets"] or "[red]not found[/red]")
    console.print(table)


def robot_info(name: str) -> dict[str, Any]:
    """Everything ``ambit robots info`` prints, as a JSON-ready dict."""
    robot = load_robot(name)
    lo, hi = robot.joint_limits()
    q = robot.q_home
    T_pelvis = robot.T_world_frame(q, robot.mj_model.body(1).name)
    joints = [
        {
            "name": j.name,
            "group": j.group,
            "lower_rad": float(lo[i]),
            "upper_rad": float(hi[i]),
            "v_max_radps": j.v_max_radps,
            "tau_max_nm": j.tau_max_nm,
            "tau_source": j.tau_source,
            "kp": j.kp,
            "kd": j.kd,
            "gain_source": j.gain_source,
            "home_rad": j.home_rad,
        }
        for i, j in enumerate(robot.cfg.joints)
    ]
    hands = {
        h.frame: {
            "parent": h.parent,
            "offset_m": list(h.offset_m),
            "p_world_home_m": robot.T_world_frame(q, h.frame)[:3, 3].tolist(),
        }
        for h in robot.cfg.hands
    }
    feet = {
        f.side: {"body": f.body, "sole_corners_m": [list(c) for c in f.sole_corners_m]}
        for f in robot.cfg.feet
    }
    return {
        "name": robot.name,
        "description": robot.cfg.description,
        "assets": str(robot.asset_dir),
        "n_joints": len(joints),
        "mass_kg": robot.mass_kg,
        "pelvis_height_home_m": float(T_pelvis[2, 3]),
        "p_world_com_home_m": robot.p_world_com(q).tolist(),
        "support_polygon_home_m": np.round(robot.support_polygon(q), 6).tolist(),
        "joints": joints,
        "removed_bodies": list(robot.cfg.removed_bodies),
        "locked_joints": list(robot.cfg.locked_joints) + list(robot.cfg.urdf_only_locked_joints),
        "hands": hands,
        "feet": feet,
        "torque_limit_source": robot.cfg.torque_limit_source,
        "velocity_limit_source": robot.cfg.velocity_limit_source,
        "pd_gain_source": robot.cfg.pd_gain_source,
        "timestep_s": float(robot.mj_model.opt.timestep),
    }


@app.command("info")
def info(
    name: Annotated[str, typer.Argument(help="Robot name (see `ambit robots list`).")],
    as_json: JsonFlag = False,
    out: Annotated[
        Path | None, typer.Option("--out", help="Also write the info, with provenance, as JSON.")
    ] = None,
) -> None:
    """Joints in order with limits and gains (each with its source), mass, pelvis height at
    home, hand frames, sole corners."""
    try:
        data = robot_info(name)
    except ModelError as err:
        fail(err)
    if out is not None:
        from ambit_lab.provenance import write_json_with_provenance

        write_json_with_provenance(out, data)
    if as_json:
        print_json(data)
        return
    console.print(f"[bold]{data['name']}[/bold]: {data['description']}")
    console.print(f"assets: {data['assets']}")
    console.print(
        f"mass {data['mass_kg']:.3f} kg, "
        f"pelvis height at home {data['pelvis_height_home_m']:.3f} m, "
        f"physics step {data['timestep_s'] * 1e3:.0f} ms"
    )
    table = Table(
        "#",
        "joint",
        "group",
        "range [rad]",
        "v max [rad/s]",
        "tau max [N m]",
        "kp",
        "kd",
        "home [rad]",
    )
    for i, j in enumerate(data["joints"]):
        table.add_row(
            str(i),
            j["name"],
            j["group"],
            f"{j['lower_rad']:+.3f} .. {j['upper_rad']:+.3f}",
            f"{j['v_max_radps']:.1f}",
            f"{j['tau_max_nm']:.0f}",
            f"{j['kp']:g}",
            f"{j['kd']:g}",
            f"{j['home_rad']:+.4f}",
        )
    console.print(table)
    for frame, h in data["hands"].items():
        console.print(
            f"{frame}: {h['parent']} + {h['offset_m']} m, at home "
            f"{np.round(h['p_world_home_m'], 3).tolist()} m"
        )
    for side, f in data["feet"].items():
        console.print(f"{side} sole corners in {f['body']}: {f['sole_corners_m']}")
    console.print(f"torque limits: {data['torque_limit_source']}")
    console.print(f"PD gains: {data['pd_gain_source']}")
    for source in sorted(
        {j["tau_source"] for j in data["joints"]} | {j["gain_source"] for j in data["joints"]}
    ):
        console.print(f"  - {source}")


@app.command("check")
def check(
    name: Annotated[str, typer.Argument(help="Robot name (see `ambit robots list`).")],
    as_json: JsonFlag = False,
    seed: Annotated[int, typer.Option(help="Seed of the random configurations.")] = 0,
    out: Annotated[
        Path | None, typer.Option("--out", help="Also write the figures, with provenance, as JSON.")
    ] = None,
) -> None:
    """MuJoCo vs pinocchio consistency: FK, masses, inverse dynamics, Jacobian ranks, null space.

    Exits 1 when a check fails.
    """
    from ambit_lab.model.checks import consistency_report

    try:
        report = consistency_report(load_robot(name), seed=seed)
    except ModelError as err:
        fail(err)
    if out is not None:
        from ambit_lab.provenance import write_json_with_provenance

        write_json_with_provenance(out, report, seed=seed)
    if as_json:
        print_json(report)
    else:
        table = Table("figure", "value")
        for key, value in report.items():
            table.add_row(key, f"{value:.3e}" if isinstance(value, float) else str(value))
        console.print(table)
    if not report["ok"]:
        raise typer.Exit(code=1)


@app.command("fetch")
def fetch(
    name: Annotated[str, typer.Argument(help="Robot name (see `ambit robots list`).")],
    from_url: Annotated[
        str | None,
        typer.Option(
            "--from",
            help="Mirror base URL laid out like the asset root "
            "(<url>/<asset_dir>/<file>); default: the pinned upstream repositories.",
        ),
    ] = None,
) -> None:
    """Download the robot's pinned upstream files into the user cache, checking each sha256."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    try:
        cfg = load_robot_cfg(name)
        with Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeRemainingColumn(),
            console=err_console,
        ) as bar:
            task = bar.add_task(f"fetch {name}", total=len(cfg.assets))
            folder = fetch_assets(
                cfg,
                base_url=from_url,
                progress=lambda done, total, path: bar.update(task, completed=done),
            )
    except (ModelError, OSError) as err:
        fail(err)
    console.print(f"installed {len(cfg.assets)} files, sha256 verified, in {folder}")
    console.print(f"(user cache: {cache_root()})")
