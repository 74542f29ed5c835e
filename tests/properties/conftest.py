"""The hypothesis profile of the property suite: few examples, fixed seeds, a per-example deadline.

``derandomize=True`` makes every run draw the same examples (CI is reproducible); set
``HYPOTHESIS_PROFILE=explore`` to draw new random examples, more of them, while hunting for defects.
"""

from __future__ import annotations

import os
from datetime import timedelta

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
