"""The Ray backend against a local Ray instance of 2 CPUs (started once for the module, stopped after it):
the same rows as the local pool for generate, evaluate and DAgger (all but the measured command time), a
lost worker, cancellation, and the command line's refusals."""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner

import needlers._ray as ray_backend
from needlers._pool import as_finished
from needlers.backend import INSTALL_RAY, Backend, as_backend, shutdown_ray
from needlers.cli import app
from needlers.dataset import read_dataset
from needlers.elm import ELMRegressor
from needlers.errors import BackendError, DatasetError, InvalidParameterError
from small_case import train_tiny_model, write_scene

runner = CliRunner()
# The backend every test here runs on: one Ray instance for the whole module.
RAY = Backend.ray(workers=2)
RAY_FLAGS = ["--backend", "ray", "--workers", "2"]
# Measured, so different on every run.
TIMING = "command_time_s"


@pytest.fixture(scope="module", autouse=True)
def _ray_instance() -> Iterator[None]:
    yield
    shutdown_ray()


def _ok(args: list[str]) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output


def test_backend_values_are_checked() -> None:
    assert as_backend(3) == Backend.local(3)
    assert as_backend(RAY) is RAY
    with pytest.raises(InvalidParameterError, match="`workers` must be an integer >= 1, got 0"):
        as_backend(0)
    with pytest.raises(InvalidParameterError, match="`workers` must be an integer >= 1 or a needlers"):
        as_backend("ray")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="`address` 'auto' applies to the ray backend only"):
        Backend("local", 2, "auto")
    with pytest.raises(InvalidParameterError, match="`backend` must be one of"):
        Backend("dask")  # type: ignore[arg-type]
    assert Backend.ray(address="auto").describe() == "Ray cluster at auto (one task per CPU)"


def test_results_come_back_as_tasks_finish_and_a_task_error_is_raised() -> None:
    assert sorted(as_finished(math.factorial, list(range(6)), RAY, on_loss="-")) == [1, 1, 2, 6, 24, 120]
    with pytest.raises(ValueError, match="invalid literal for int"):
        list(as_finished(int, ["1", "x"], RAY, on_loss="-"))


def test_a_lost_worker_is_a_dataset_error_naming_what_is_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ray_backend, "RETRIES", 0)  # each retry would start (and kill) another worker
    with pytest.raises(DatasetError, match=r"a Ray worker or node was lost .*; finished shards are kept"):
        list(as_finished(os._exit, [1], RAY, on_loss="finished shards are kept"))


def test_closing_the_iterator_cancels_the_tasks_not_returned() -> None:
    started = time.monotonic()
    results = as_finished(time.sleep, [0.0, 60.0, 60.0, 60.0], RAY, on_loss="-")
    next(results)
    results.close()
    assert time.monotonic() - started < 30.0
    assert sorted(as_finished(abs, [-1, -2], RAY, on_loss="-")) == [1, 2]  # the instance still serves


def test_generate_gives_the_pool_s_rows_on_ray(tmp_path: Path) -> None:
    scene = write_scene(tmp_path)
    args = ["generate", "--scene", str(scene), "--grid", "2x1", "--depth-mm", "8", "--seed", "3"]
    _ok([*args, "--out", str(tmp_path / "pool"), "--workers", "2"])
    _ok([*args, "--out", str(tmp_path / "ray"), *RAY_FLAGS])
    pool, ray = read_dataset(tmp_path / "pool"), read_dataset(tmp_path / "ray")
    assert pool.height > 50 and pool["trajectory_id"].n_unique() == 2
    assert pool.drop(TIMING).equals(ray.drop(TIMING))


def test_evaluate_and_dagger_give_the_pool_s_results_on_ray(tmp_path: Path) -> None:
    model = train_tiny_model(tmp_path)
    scene = write_scene(tmp_path)
    args = ["evaluate", "--model", str(model), "--scene", str(scene), "--limit", "1", "--curved-count", "2"]
    _ok([*args, "--out", str(tmp_path / "pool"), "--workers", "2"])
    _ok([*args, "--out", str(tmp_path / "ray"), *RAY_FLAGS])
    runs = sorted(p.name for p in (tmp_path / "pool" / "runs").glob("*.parquet"))
    assert len(runs) == 4 and runs == sorted(p.name for p in (tmp_path / "ray" / "runs").glob("*.parquet"))
    for name in runs:
        pool, ray = (pl.read_parquet(tmp_path / side / "runs" / name) for side in ("pool", "ray"))
        assert pool.drop(TIMING).equals(ray.drop(TIMING)), name
    pool_metrics, ray_metrics = (
        pl.read_parquet(tmp_path / side / "results.parquet").drop("median_command_ms")
        for side in ("pool", "ray")
    )
    assert pool_metrics.equals(ray_metrics)

    dataset = tmp_path / "tiny-dataset"
    train = ["train", str(dataset), "--dagger-rounds", "1", "--dagger-curves", "1", "--test-fraction", "0.2"]
    _ok([*train, "--out", str(tmp_path / "pool-model"), "--workers", "2"])
    _ok([*train, "--out", str(tmp_path / "ray-model"), *RAY_FLAGS])
    pool_model, ray_model = (ELMRegressor.load(tmp_path / name) for name in ("pool-model", "ray-model"))
    np.testing.assert_array_equal(pool_model.output_weights, ray_model.output_weights)


def test_an_address_nothing_answers_at_fails_at_once(tmp_path: Path) -> None:
    started = time.monotonic()
    args = ["generate", "--out", str(tmp_path / "d"), "--backend", "ray", "--address", "127.0.0.1:1"]
    result = runner.invoke(app, args)  # port 1 of this machine: nothing listens there
    assert result.exit_code == 1, result.output
    assert "could not join the Ray cluster at --address '127.0.0.1:1': nothing answers" in result.output
    assert time.monotonic() - started < 30.0


@pytest.mark.parametrize("command", ["generate", "evaluate", "reproduce", "study", "train"])
def test_address_without_the_ray_backend_is_refused(command: str, tmp_path: Path) -> None:
    before = {"evaluate": ["--model", str(tmp_path / "m")], "train": [str(tmp_path)]}.get(command, [])
    rounds = ["--dagger-rounds", "1"] if command == "train" else []
    result = runner.invoke(app, [command, *before, *rounds, "--address", "auto"])
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: --address does not apply without --backend ray"), result.output


def test_train_refuses_the_backend_without_dagger_rounds(tmp_path: Path) -> None:
    result = runner.invoke(app, ["train", str(tmp_path), "--backend", "ray"])
    assert result.exit_code == 2
    assert result.output.startswith("error: --backend does not apply without --dagger-rounds"), result.output


def test_without_ray_the_backend_is_refused_naming_the_extra(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now fails, as without the package
    result = runner.invoke(app, ["generate", "--out", str(tmp_path / "d"), "--backend", "ray"])
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: --backend ray: Ray is not installed"), result.output
    assert INSTALL_RAY in result.output and not (tmp_path / "d").exists()
    with pytest.raises(BackendError, match="the ray backend needs Ray, which is not installed"):
        list(as_finished(abs, [1], Backend.ray(), on_loss="-"))
