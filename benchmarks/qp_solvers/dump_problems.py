"""Dump the QPs of the control step (the torque QP and the diff-IK
of a B1 rollout of the R1), as the
Python path hands them to DAQP, with DAQP's solutions: input of ``solvers.cpp``.

Format, per problem: int32 (n, m, ms, mA), float64 H (n, n), f (n,), A (mA, n), bupper (m,),
blower (m,), int32 sense (m,), float64 x (n,). Usage: ``python dump_problems.py OUT_DIR``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import daqp
import numpy as np

from ambit_lab.control.rollout import rollout
from ambit_lab.model import load_robot
from ambit_lab.tasks import TaskSuiteCfg, make_shard


def main() -> None:
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    robot = load_robot("r1")
    task = make_shard("r1", TaskSuiteCfg(), seed=0, count=1).task(0)
    original = daqp.solve
    chunks: dict[int, list[bytes]] = {}

    def spy(H: Any, f: Any, A: Any, bu: Any, bl: Any, sense: Any, **kw: Any) -> Any:
        s0 = np.array(sense, dtype=np.int32)
        res = original(H, f, A, bu, bl, sense, **kw)
        n, m, mA = H.shape[0], len(bu), A.shape[0]
        head = np.array([n, m, m - mA, mA], dtype=np.int32).tobytes()
        body = b"".join(np.ascontiguousarray(a, dtype=float).tobytes() for a in (H, f, A, bu, bl))
        x = np.asarray(res[0], dtype=float).tobytes()
        chunks.setdefault(n, []).append(head + body + s0.tobytes() + x)
        return res

    daqp.solve = spy  # the module object that wbik and torque_qp call
    try:
        rollout(robot, task, "b1", measure_bare_physics=False)
    finally:
        daqp.solve = original
    for n, name in ((62, "torque"), (18, "wbik")):
        (out / f"{name}.bin").write_bytes(b"".join(chunks[n]))
        print(name, len(chunks[n]), "problems")


if __name__ == "__main__":
    main()
