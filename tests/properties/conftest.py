"""The hypothesis profile of the property suite: few examples, fixed seeds, a per-example deadline.

``derandomize=True`` makes every run draw the same examples (CI is reproducible); set
``HYPOTHESIS_PROFILE=explore`` to draw new random examples, more of them, while hunting for defects.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from datetime import timedelta

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "needlers",
    max_examples=40,
    deadline=timedelta(seconds=5),
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.register_profile(
    "explore",
    max_examples=400,
    deadline=timedelta(seconds=5),
    derandomize=False,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "needlers"))


@pytest.fixture(autouse=True, scope="session")
def _scratch_folders_under_pytest(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Examples make their scratch folders with ``tempfile.mkdtemp`` (a function-scoped ``tmp_path`` would be
    shared by every example of a property): they go under pytest's temporary folder, which pytest prunes,
    instead of piling up in the system's."""
    previous = tempfile.tempdir
    tempfile.tempdir = str(tmp_path_factory.mktemp("examples"))
    yield
    tempfile.tempdir = previous
