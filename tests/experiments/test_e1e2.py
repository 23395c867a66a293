"""E1/E2 at the tiny scale on the shipped demo data: the table, the resume, the model set."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ambit_lab.experiments.e1e2 import (
    FIGURE_E1,
    TABLE_JSON,
    TABLE_MD,
    E1E2Cfg,
    EpisodeEval,
    Job,
    models_in_dir,
    result_path,
    run_e1e2,
)
from ambit_lab.experiments.exceptions import ExperimentInputError, ResumeMismatchError
from ambit_lab.experiments.figures import e1_fan_figure
from ambit_lab.experiments.scale import TINY, get_scale, scale_from_env
from ambit_lab.experiments.train_models import MODEL_SET, train_model_set
from ambit_lab.provenance import REPO

DATA = REPO / "data" / "r1_demo"
DEMO_CVAE = REPO / "data" / "models" / "r1_cvae_demo.pt"
AMBIT = shutil.which("ambit") or str(Path(sys.executable).parent / "ambit")


def _cfg(**kw: object) -> E1E2Cfg:
    base: dict[str, object] = {
        "data": str(DATA),
        "models": (("cvae", str(DEMO_CVAE)),),
        "scale": "tiny",
        "episodes": (5, 19),
        "k": 2,
    }
    return E1E2Cfg(**{**base, **kw})  # type: ignore[arg-type]


def _figures(result: dict) -> dict:
    """The table without what differs between runs (provenance, timing)."""
    return {k: v for k, v in result.items() if k not in ("provenance", "timing")}


def test_scales(monkeypatch: pytest.MonkeyPatch) -> None:
    """The three scales exist, the paper's has 60 episodes and K = 16, AMBIT_SCALE picks one,
    an unknown name lists them."""
    assert get_scale("paper").e1e2_episodes == 60 and get_scale("paper").e1e2_k == 16
    assert get_scale("tiny") is TINY
    monkeypatch.setenv("AMBIT_SCALE", "tiny")
    assert scale_from_env() is TINY
    with pytest.raises(ExperimentInputError, match="tiny, small, paper"):
        get_scale("huge")


def test_tiny_run_is_resumable(tmp_path: Path) -> None:
    """A tiny run (2 episodes, K = 2, the demo CVAE) writes the table, its Markdown and the E1
    figure; a run interrupted after its first (model, episode) and then resumed gives the same
    table and does not redo the finished file."""
    cfg = _cfg()
    full = run_e1e2(tmp_path / "full", cfg, progress=False)
    for name in (TABLE_JSON, TABLE_MD, FIGURE_E1):
        assert (tmp_path / "full" / name).is_file()
    main = full["sets"]["main"]
    assert main["episodes"] == [5, 19]
    cvae = main["models"]["cvae"]
    assert cvae["k"] == 2 and cvae["episodes"] == 2
    for tol in ("strict", "mild", "loose"):
        p = cvae["precision"][tol]
        assert 0.0 <= p["mean"] <= 1.0 and p["n"] == 2
    assert json.loads((tmp_path / "full" / TABLE_JSON).read_text())["provenance"]["git_revision"]
    assert "| CVAE (ours) |" in (tmp_path / "full" / TABLE_MD).read_text()

    class InterruptError(Exception):
        pass

    def stop(job: Job) -> None:
        raise InterruptError(job.path)

    out = tmp_path / "resumed"
    with pytest.raises(InterruptError) as info:
        run_e1e2(out, cfg, progress=False, on_job_done=stop)
    first = Path(str(info.value))
    assert first.is_file() and not (out / TABLE_JSON).exists()
    stamp = first.stat().st_mtime_ns
    resumed = run_e1e2(out, cfg, progress=False)
    assert first.stat().st_mtime_ns == stamp  # not redone
    assert resumed["timing"]["jobs_this_run"] == 1
    assert _figures(resumed) == _figures(full)
    # the per-episode files hold the same labels and plans
    for e in (5, 19):
        a = EpisodeEval.load(result_path(tmp_path / "full", "main", "cvae", e))
        b = EpisodeEval.load(result_path(out, "main", "cvae", e))
        assert np.array_equal(a.valid, b.valid) and np.allclose(a.z_dev, b.z_dev)
    # a resume with another K is refused, naming what differs
    with pytest.raises(ResumeMismatchError, match="K, seed"):
        run_e1e2(out, _cfg(k=3), progress=False)


def test_config_is_checked() -> None:
    """No model, a checkpoint given twice or an unknown scale are refused."""
    with pytest.raises(ExperimentInputError, match="no checkpoint"):
        _cfg(models=())
    with pytest.raises(ExperimentInputError, match="duplicate"):
        _cfg(models=(("a", "x.pt"), ("a", "x.pt")))
    with pytest.raises(ExperimentInputError, match="unknown scale"):
        _cfg(scale="big")


@pytest.mark.slow
def test_model_set_and_every_model_with_a_narrow_set(tmp_path: Path) -> None:
    """`train_model_set` at the tiny scale writes the five checkpoints (kept on a second call);
    E1/E2 on them with a narrow set evaluates each model on both sets, the regressor with one
    sample and no MMD^2."""
    ckpt_dir = tmp_path / "models"
    seen: list[tuple[str, str]] = []
    train_model_set(DATA, ckpt_dir, seed=0, scale="tiny", on_model=lambda n, s: seen.append((n, s)))
    assert seen == [(n, "trained") for n in MODEL_SET]
    train_model_set(
        DATA, ckpt_dir, scale="tiny", models=("cvae",), on_model=lambda n, s: seen.append((n, s))
    )
    assert seen[-1] == ("cvae", "kept")
    models, missing = models_in_dir(ckpt_dir)
    assert [m for m, _ in models] == list(MODEL_SET) and not missing
    cfg = E1E2Cfg(
        data=str(DATA),
        narrow_data=str(DATA),
        narrow_episodes=(0,),
        models=models,
        scale="tiny",
        n_episodes=1,
    )
    result = run_e1e2(tmp_path / "out", cfg, progress=False)
    for set_name in ("main", "narrow"):
        models_out = result["sets"][set_name]["models"]
        assert set(models_out) == set(MODEL_SET)
        assert models_out["regressor"]["k"] == 1
        assert models_out["regressor"]["mmd2"]["mean"] is None
        assert models_out["cvae"]["k"] == TINY.e1e2_k
        assert models_out["cvae"]["mmd2"]["mean"] is not None
    assert result["sets"]["narrow"]["episodes"] == [0]
    # the checkpoints' common test split is the main set
    assert result["sets"]["main"]["episodes"] == result["checkpoints"]["cvae"][0]["test_split"][:1]
    # the E1 figure: the oracle fan, the regressor's one output and the CVAE's samples
    fig = e1_fan_figure(tmp_path / "out", result)
    assert fig is not None
    names = {str(t.name).split(":")[0] for t in fig.data}
    assert {"B2 regressor (K = 1)", "CVAE (ours)"} <= names
    assert any(n.startswith("oracle valid") for n in names)
    (ep,) = result["sets"]["main"]["episodes"]
    n_oracle = result["sets"]["main"]["models"]["cvae"]["per_episode"][str(ep)]["oracle_valid"]
    # two panels: oracle fan + 1 regressor output + K CVAE samples per panel
    assert len(fig.data) == 2 * (n_oracle + 1 + TINY.e1e2_k)


def test_cli_run_e1e2_skips_missing_checkpoints(tmp_path: Path) -> None:
    """`ambit exp run e1e2 --scale tiny` with only cvae.pt in the folder says which models it
    skips and writes the table."""
    ckpt_dir = tmp_path / "ckpts"
    ckpt_dir.mkdir()
    shutil.copy(DEMO_CVAE, ckpt_dir / "cvae.pt")
    out = tmp_path / "out"
    args = ["exp", "run", "e1e2", "--robot", "r1", "--scale", "tiny", "--data", str(DATA)]
    proc = subprocess.run(
        [AMBIT, *args, "--ckpt-dir", str(ckpt_dir), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "COLUMNS": "200"},
    )
    assert proc.returncode == 0, proc.stderr
    assert "no checkpoint for regressor, skipped" in proc.stderr
    assert "| CVAE (ours) |" in proc.stdout
    table = json.loads((out / TABLE_JSON).read_text())
    assert table["sets"]["main"]["episodes"] == [19]  # the demo CVAE's test split
    assert "exp run e1e2" in table["provenance"]["command"]


def test_seeds_of_one_model_are_averaged_per_episode(tmp_path: Path) -> None:
    """A model given with two checkpoints (two training seeds; here two copies of one) is
    evaluated on each, written to its own files, and an episode's figure is their mean."""
    copy = tmp_path / "cvae_seed1.pt"
    shutil.copy(DEMO_CVAE, copy)
    cfg = _cfg(models=(("cvae", str(DEMO_CVAE)), ("cvae", str(copy))), episodes=(19,))
    result = run_e1e2(tmp_path / "out", cfg, progress=False)
    cvae = result["sets"]["main"]["models"]["cvae"]
    assert cvae["replicates"] == 2 and cvae["per_episode"]["19"]["replicates"] == 2
    assert len(result["checkpoints"]["cvae"]) == 2
    for r in (0, 1):
        assert result_path(tmp_path / "out", "main", "cvae", 19, r).is_file()
    a = EpisodeEval.load(result_path(tmp_path / "out", "main", "cvae", 19, 0))
    assert cvae["precision"]["mild"]["mean"] == pytest.approx(a.valid[:, 1].mean())
