"""The run plot: axes that do not magnify round-off, and an error axis scaled to the punctured steps."""

from __future__ import annotations

import polars as pl
import pytest

from needlers.plots import MIN_ERROR_SPAN_UM, MIN_LATERAL_SPAN_MM, tip_path_figure
from needlers.rollout import run_insertion
from needlers.trajectories import straight
from small_case import SMALL_SCENE


def test_a_straight_run_is_drawn_straight_and_its_error_on_the_punctured_scale() -> None:
    log = run_insertion(straight((0.0, 0.0, 0.012)), scene_toml=SMALL_SCENE)
    assert float(log["tip_x_mm"].abs().max()) < 1e-6  # the lateral motion is round-off only
    assert not log["punctured"][0]
    # A 2 mm error spike before puncture (the tip after step 0 moved sideways, as a dimple might).
    spiked = log.with_columns(
        pl.when(pl.col("step") == 1).then(2.0).otherwise(pl.col("tip_x_mm")).alias("tip_x_mm")
    )
    for frame in (log, spiked):
        views = tip_path_figure(frame).axes
        for view in views[:2]:
            low, high = view.get_xlim()
            assert high - low >= MIN_LATERAL_SPAN_MM - 1e-12
        error_axis = views[2]
        low, high = error_axis.get_ylim()
        lines = {line.get_label(): line.get_ydata() for line in error_axis.get_lines()}
        assert low == 0.0
        assert high == pytest.approx(max(1.1 * max(lines["punctured"]), MIN_ERROR_SPAN_UM))
    assert max(lines["before puncture"]) > 1000.0 > high  # the spike runs off the punctured scale
