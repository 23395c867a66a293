"""Entry point of the ``ambit`` command: one sub-command group per layer."""

from __future__ import annotations

import typer

from ambit_lab.cli import control, experiments, hardware, learn, oracle, robots, tasks
from ambit_lab.cli.app import app_cmd

app = typer.Typer(
    name="ambit",
    help="ambit-lab: anticipatory, multimodal body recruitment on humanoids.",
    no_args_is_help=True,
    add_completion=False,
)
app.add_typer(robots.app, name="robots")
app.add_typer(tasks.app, name="tasks")
app.add_typer(oracle.app, name="oracle")
app.add_typer(hardware.app, name="hw")
app.add_typer(experiments.app, name="exp")
app.command("app")(app_cmd)
app.command("track")(control.track_cmd)
app.command("rollout")(control.rollout_cmd)
app.command("train-b3")(control.train_b3_cmd)
app.command("train")(learn.train_cmd)
app.command("sample")(learn.sample_cmd)


if __name__ == "__main__":
    app()
