"""A small closed-loop table of the planner against B1 and B4 (full dynamics, R1): success at
the mild and strict tolerances, switches and fallbacks per episode, plan latency.

Default: the 9 tasks of the shipped demo data (mostly the demo CVAE's own training episodes)
and fresh tasks sampled from the suite's distribution (unseen). With ``--data DATA --ckpt C
--heldout N``: the first N solvable episodes (at least one oracle candidate valid at mild) of
the checkpoint's held-out test split of DATA, which the model never saw.

    .venv/bin/python benchmarks/table_planner_demo.py [--fresh 6] [--out PATH.json]
    .venv/bin/python benchmarks/table_planner_demo.py --data DATA --ckpt C --heldout 20 --out P
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from ambit_lab.control.tolerance import tolerance_column
from ambit_lab.model import load_robot
from ambit_lab.oracle.dataset import load_dataset
from ambit_lab.planner.latency import LatencyCfg
from ambit_lab.planner.methods import MethodCfg, run_method
from ambit_lab.provenance import REPO, write_json_with_provenance
from ambit_lab.tasks import FAMILY_NAMES, TaskSuiteCfg, sample_task, task_from_dict

CKPT = REPO / "data" / "models" / "r1_cvae_demo.pt"


def methods(ckpt: Path) -> dict[str, MethodCfg]:
    return {
        "ambit (zero latency)": MethodCfg(method="ambit", ckpt=ckpt),
        "ambit (measured latency)": MethodCfg(
            method="ambit", ckpt=ckpt, latency=LatencyCfg(mode="measured")
        ),
        "B1": MethodCfg(method="b1"),
        "B4": MethodCfg(method="b4"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--fresh", type=int, default=6, help="fresh tasks (unseen)")
    parser.add_argument(
        "--out", type=Path, default=REPO / "results" / "planner" / "demo_table.json"
    )
    parser.add_argument("--data", type=Path, default=None, help="an oracle dataset")
    parser.add_argument("--ckpt", type=Path, default=CKPT, help="the sampler's checkpoint")
    parser.add_argument("--heldout", type=int, default=20, help="held-out episodes (--data)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    robot = load_robot("r1")
    METHODS = methods(args.ckpt)
    if args.data is not None:
        from ambit_lab.learn.checkpoint import load_checkpoint

        test = load_checkpoint(args.ckpt).split.test
        _, episodes = load_dataset(args.data)
        solvable = [
            i
            for i in test
            if i in episodes and episodes[i].valid[:, tolerance_column("mild")].any()
        ]
        tasks = [
            ("heldout", task_from_dict(episodes[i].meta["task"])) for i in solvable[: args.heldout]
        ]
    else:
        _, episodes = load_dataset(REPO / "data" / "r1_demo")
        tasks = [("demo", task_from_dict(ep.meta["task"])) for ep in episodes.values()]
        rng = np.random.default_rng(2026)
        tasks += [
            ("fresh", sample_task(TaskSuiteCfg(), FAMILY_NAMES[i % 5], rng))
            for i in range(args.fresh)
        ]
    rows = []
    for split, task in tasks:
        for name, cfg in METHODS.items():
            _, s = run_method(robot, task, cfg)
            rows.append(
                {
                    "split": split,
                    "task_id": task.task_id,
                    "family": task.family,
                    "method": name,
                    "success_mild": s["success_mild"],
                    "success_strict": s["success_strict"],
                    "switches": s.get("switches"),
                    "fallbacks": s.get("fallbacks"),
                    "plans": s.get("plans"),
                    "plan_latency_ms_median": s.get("plan_latency_ms_median"),
                    "worst_pos_err_m": s["worst_pos_err_m"],
                }
            )
            print(rows[-1], flush=True)
    table = {}
    for split in ("demo", "fresh", "heldout", "all"):
        for name in METHODS:
            sel = [r for r in rows if r["method"] == name and split in (r["split"], "all")]
            if not sel:
                continue
            lat = [r["plan_latency_ms_median"] for r in sel if r["plan_latency_ms_median"]]
            table[f"{split} / {name}"] = {
                "episodes": len(sel),
                "success_mild": float(np.mean([r["success_mild"] for r in sel])),
                "success_strict": float(np.mean([r["success_strict"] for r in sel])),
                "switches_per_episode": float(np.mean([r["switches"] or 0 for r in sel])),
                "fallbacks_per_episode": float(np.mean([r["fallbacks"] or 0 for r in sel])),
                "plan_latency_ms_median": float(np.median(lat)) if lat else None,
            }
    for k, v in table.items():
        print(k, v)
    write_json_with_provenance(args.out, {"table": table, "rows": rows}, torch_threads=1)


if __name__ == "__main__":
    main()
