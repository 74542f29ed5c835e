"""Sensitivity study of the learned controller (``needlers study``): a grid of network, data and tissue
settings declared in a TOML file, each cell trained, scored on held-out trajectories and rolled out in
closed loop, resumable cell by cell (``docs/study.md``).

- :mod:`needlers.study.grid`: the TOML file and its checks;
- :mod:`needlers.study.cells`: the cells it expands to and their keys;
- :mod:`needlers.study.run`: datasets, training, scoring and rollouts, resumable;
- :mod:`needlers.study.report`: the table, figures and summary.
"""

from __future__ import annotations

from pathlib import Path

from needlers.study.grid import StudyGrid, load_grid, parse_grid
from needlers.study.run import CellOutcome, StudySummary, run_study

__all__ = [
    "DEFAULT_STUDY",
    "QUICK_STUDY",
    "CellOutcome",
    "StudyGrid",
    "StudySummary",
    "load_grid",
    "parse_grid",
    "run_study",
]

_STUDIES = Path(__file__).resolve().parent.parent / "studies"
# The shipped studies: the full grid on the default scene, and its few-minute version on the quick scene.
DEFAULT_STUDY = _STUDIES / "default.toml"
QUICK_STUDY = _STUDIES / "quick.toml"
