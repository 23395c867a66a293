"""The workbench web app as library pieces: per-tab state as data (:mod:`.state`), the GUI
(:mod:`.gui`), the scene (:mod:`.scene`), the playback clock (:mod:`.clock`), the Sample
panel's computation (:mod:`.sampling`), the workers that keep heavy and scene work off the GUI
thread (:mod:`.worker`), the tab that ties them (:mod:`.tab`) and the server setup
(:mod:`.app`). ``apps/workbench.py`` is the entry point."""

from ambit_lab.viz.workbench.app import Workbench, setup
from ambit_lab.viz.workbench.config import DEFAULT_CKPT, WorkbenchCfg
from ambit_lab.viz.workbench.state import Forms, SampleState, TabState
from ambit_lab.viz.workbench.tab import Tab, survivors

__all__ = [
    "DEFAULT_CKPT",
    "Forms",
    "SampleState",
    "Tab",
    "TabState",
    "Workbench",
    "WorkbenchCfg",
    "setup",
    "survivors",
]
