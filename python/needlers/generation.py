"""Dataset generation: one simulated insertion per trajectory, one Parquet shard each, resumable.

Each trajectory's noise seed is derived from ``(seed, trajectory_id)`` alone, so the rows do not depend
on the number of workers or on the order in which trajectories finish. With a
:class:`~needlers.dataset.randomisation.Randomisation` each trajectory also draws its own scene
parameters from the seed, simulates with them and records them in its shard and the manifest. Workers
are separate processes started with the ``spawn`` method (safe with the native core's threads);
``workers=1`` runs inline; a :class:`~needlers.backend.Backend` runs them on Ray instead. Workers simulate
and return the rows; this process writes every shard and the manifest (:mod:`needlers.batch`), so the
dataset folder needs to be on this machine only. Progress is reported through ``on_progress``; the CLI
draws it.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import polars as pl

from needlers import __version__
from needlers._arrays import flag, integer, positive, shown
from needlers.backend import Backend, as_backend
from needlers.batch import run_batch
from needlers.dataset.lock import LOCK_NAME, writer_lock
from needlers.dataset.manifest import (
    CONTROLLER,
    MANIFEST_NAME,
    Configuration,
    configuration_differences,
    load_manifest,
    new_manifest,
    shard_records,
    write_manifest,
)
from needlers.dataset.randomisation import Randomisation, scene_with
from needlers.dataset.schema import conform
from needlers.dataset.shards import (
    SHARD_PATTERN,
    ShardRecord,
    recover_shard,
    shard_files,
    shard_problem,
    temp_files,
    write_shard,
)
from needlers.errors import DatasetError, InvalidParameterError
from needlers.rollout import run_insertion
from needlers.scenes import resolve_scene
from needlers.trajectories import Trajectory, training_grid

DATASETS_DIR = Path("datasets")


class Runner(Protocol):
    """Simulates one insertion and returns its rows (the signature of ``needlers.rollout.run_insertion``)."""

    def __call__(
        self, trajectory: Trajectory, *, scene_toml: str | None, noise_m: float, seed: int
    ) -> pl.DataFrame: ...


@dataclass(frozen=True)
class GenerateSummary:
    """What a :func:`generate` call produced."""

    folder: Path
    rows: int
    trajectories: int
    generated: int
    reused: int
    failures: tuple[tuple[int, str], ...]
    wall_time_s: float

    def describe(self) -> str:
        """One line: rows, trajectories simulated and kept, failures, wall time."""
        return (
            f"{self.folder}: {self.rows} rows from {self.trajectories - len(self.failures)}"
            f"/{self.trajectories} trajectories ({self.generated} simulated, {self.reused} kept), "
            f"{len(self.failures)} failed, wall time {self.wall_time_s:.1f} s"
        )


_DATASET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


def dataset_folder(name_or_folder: str | os.PathLike[str]) -> Path:
    """A name (a ``str``) means ``datasets/<name>``; a path (``os.PathLike``) is the folder itself.

    A name is letters, digits, ``.``, ``_`` and ``-``, not starting with ``.``: it cannot leave
    ``datasets/`` (``../x``, an absolute path or ``""`` are refused, naming ``name``); pass a ``Path`` (CLI:
    ``--out``) for a folder anywhere else.
    """
    if isinstance(name_or_folder, os.PathLike):
        return Path(name_or_folder)
    if not isinstance(name_or_folder, str) or not _DATASET_NAME.fullmatch(name_or_folder):
        raise InvalidParameterError(
            f"`name` {name_or_folder!r} is not a dataset name: expected letters, digits, '.', '_' or '-', "
            "not starting with '.', for a folder under datasets/ (a path, CLI --out, for a folder elsewhere)"
        )
    return DATASETS_DIR / name_or_folder


def trajectory_seed(seed: int, trajectory_id: int) -> int:
    """The noise seed of one trajectory: a ``SeedSequence`` child keyed by the trajectory id."""
    sequence = np.random.SeedSequence(entropy=seed, spawn_key=(trajectory_id,))
    return int(sequence.generate_state(1, np.uint64)[0])


def resolve_scene_toml(scene_toml: str | None) -> str:
    """The complete scene configuration (defaults merged with ``scene_toml``) as TOML text."""
    return resolve_scene(scene_toml).scene_toml


def default_trajectories(
    scene_text: str, *, depth_m: float | None = None, counts: tuple[int, int] | None = None
) -> list[Trajectory]:
    """The training grid of the scene's ``[trajectory]`` section; ``depth_m``/``counts`` override it."""
    scene = resolve_scene(scene_text)
    section = scene.trajectory
    return training_grid(
        depth_m=section.depth_m if depth_m is None else depth_m,
        x_range_m=section.grid_x_m,
        y_range_m=section.grid_y_m,
        counts=section.grid_counts if counts is None else counts,
        foam_size_m=scene.foam_size_m,
    )


@dataclass(frozen=True)
class _Task:
    runner: Runner
    trajectory: dict[str, Any]
    scene_toml: str
    noise_m: float
    seed: int
    # The trajectory's drawn scene parameters (already in ``scene_toml``), logged as columns.
    parameters: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class _Outcome:
    trajectory_id: int
    rows: pl.DataFrame | None
    error: str | None


def _check_rows(frame: pl.DataFrame, trajectory: Trajectory) -> None:
    if frame.height == 0:
        raise DatasetError("the rollout returned no rows")
    if frame["trajectory_id"].n_unique() != 1 or frame["trajectory_id"][0] != trajectory.trajectory_id:
        raise DatasetError(f"rows carry trajectory ids other than {trajectory.trajectory_id}")
    if frame["trajectory_kind"].n_unique() != 1 or frame["trajectory_kind"][0] != trajectory.kind:
        raise DatasetError(f"rows carry trajectory kinds other than {trajectory.kind!r}")
    if not frame["step"].equals(pl.Series("step", np.arange(frame.height, dtype=np.int32))):
        raise DatasetError("the step column is not 0, 1, 2, ... in order")


def _run_trajectory(task: _Task) -> _Outcome:
    """Worker body: simulate one trajectory and return its checked rows; errors become a recorded failure."""
    trajectory = Trajectory.from_dict(task.trajectory)
    try:
        frame = task.runner(trajectory, scene_toml=task.scene_toml, noise_m=task.noise_m, seed=task.seed)
        frame = conform(frame)
        if task.parameters:
            frame = conform(
                frame.with_columns(pl.lit(v, dtype=pl.Float64).alias(n) for n, v in task.parameters)
            )
        _check_rows(frame, trajectory)
    except Exception as error:  # one failing trajectory must not stop the others
        return _Outcome(trajectory.trajectory_id, None, f"{type(error).__name__}: {error}")
    return _Outcome(trajectory.trajectory_id, frame, None)


def _store(folder: Path, outcome: _Outcome) -> ShardRecord | str:
    """The outcome's shard written into ``folder`` (its record), or why there is none."""
    if outcome.rows is None:
        return str(outcome.error)
    try:
        return write_shard(folder, outcome.trajectory_id, outcome.rows)
    except Exception as error:  # a shard that cannot be written is that trajectory's failure
        return f"{type(error).__name__}: {error}"


def _remove_dataset_files(folder: Path) -> None:
    """What ``overwrite`` removes: the manifest, the shards it lists and this package's temporary files;
    nothing else, and nothing from a folder that is not a dataset."""
    if not (folder / MANIFEST_NAME).exists():
        if any(p.name != LOCK_NAME for p in folder.iterdir()):
            raise DatasetError(
                f"{str(folder)!r} is not empty and has no {MANIFEST_NAME}: overwrite replaces only a "
                "needlers dataset; expected an empty folder, a new one or a dataset folder"
            )
        return
    listed = [folder / r.file for r in shard_records(load_manifest(folder))]
    for path in [*listed, *temp_files(folder), folder / MANIFEST_NAME]:
        path.unlink(missing_ok=True)


def _prepare_folder(folder: Path, configuration: Configuration, overwrite: bool) -> dict[int, ShardRecord]:
    """Check the (existing, locked) folder; return the intact shards to keep, by trajectory id."""
    hint = "pass overwrite=True (CLI: --overwrite) to replace it"
    if overwrite:
        _remove_dataset_files(folder)
        return {}
    if not (folder / MANIFEST_NAME).exists():
        if any(p.name != LOCK_NAME for p in folder.iterdir()):
            raise DatasetError(f"{str(folder)!r} is not empty and has no {MANIFEST_NAME}; {hint}")
        return {}
    manifest = load_manifest(folder)
    differences = configuration_differences(manifest, configuration)
    if differences:
        raise DatasetError(
            f"{str(folder)!r} holds a dataset made with a different configuration "
            f"({', '.join(differences)} differ); {hint}"
        )
    wanted = {t["trajectory_id"] for t in configuration.trajectories}
    listed = shard_records(manifest)
    keep = {
        r.trajectory_id: r for r in listed if r.trajectory_id in wanted and shard_problem(folder, r) is None
    }
    listed_ids = {r.trajectory_id for r in listed}
    kept_files = {r.file for r in keep.values()}
    for path in shard_files(folder):
        if path.name in kept_files:
            continue
        match = SHARD_PATTERN.match(path.name)
        trajectory_id = int(match.group(1)) if match else -1
        adopted = None
        if trajectory_id in wanted and trajectory_id not in listed_ids:
            # Finished after the last manifest update (its parent was killed in between): adopt it.
            adopted = recover_shard(folder, path.name, trajectory_id)
        if adopted is None:
            path.unlink()
        else:
            keep[trajectory_id] = adopted
    for path in temp_files(folder):
        path.unlink()
    return keep


#: ``on_progress(done, total, rows)``: trajectories done (kept ones included) of ``total``, and the rows
#: this call has written so far.
ProgressCallback = Callable[[int, int, int], None]


def _check_settings(
    noise_m: float, seed: int, workers: int | Backend, overwrite: bool, on_progress: ProgressCallback | None
) -> None:
    positive("noise_m", noise_m, allow_zero=True)
    integer("seed", seed, minimum=0)
    as_backend(workers)
    flag("overwrite", overwrite)
    if on_progress is not None and not callable(on_progress):
        raise InvalidParameterError(
            f"`on_progress` must be a function (done, total, rows) or None, got {shown(on_progress)}"
        )


def _check_trajectories(trajectories: Iterable[Trajectory]) -> list[Trajectory]:
    if isinstance(trajectories, (str, bytes, Mapping)) or not isinstance(trajectories, Iterable):
        raise InvalidParameterError(
            f"`trajectories` must be a sequence of Trajectory objects, got {shown(trajectories)}"
        )
    chosen = list(trajectories)
    if not chosen:
        raise InvalidParameterError("`trajectories` must hold at least one trajectory, got none")
    for item in chosen:
        if not isinstance(item, Trajectory):
            raise InvalidParameterError(f"`trajectories` must hold Trajectory objects, got {item!r}")
    ids = [t.trajectory_id for t in chosen]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise InvalidParameterError(
            f"`trajectories` must have distinct trajectory ids, repeated: {duplicates}"
        )
    return sorted(chosen, key=lambda t: t.trajectory_id)


def generate(
    name_or_folder: str | os.PathLike[str],
    *,
    trajectories: Iterable[Trajectory] | None = None,
    noise_m: float = 0.00025,
    seed: int = 0,
    scene_toml: str | None = None,
    workers: int | Backend = 2,
    overwrite: bool = False,
    runner: Runner | None = None,
    on_progress: ProgressCallback | None = None,
    randomisation: Randomisation | None = None,
) -> GenerateSummary:
    """Simulate every trajectory and write its rows as a Parquet shard in the dataset folder.

    ``name_or_folder``: a name (``str``) means ``datasets/<name>``, a path the folder itself
    (:func:`dataset_folder`). ``trajectories`` defaults to the training
    grid of the scene's ``[trajectory]`` section. ``noise_m`` is the half-width [m] of the uniform noise
    on the target per axis and step; ``seed`` the base seed; ``scene_toml`` overrides the built-in scene.
    Rerunning with the same configuration keeps intact shards and redoes missing or damaged ones; a
    folder made with another configuration is refused unless ``overwrite=True``. ``runner`` defaults to
    ``needlers.rollout.run_insertion``; it must be picklable (a module-level function) when ``workers > 1``
    (and importable on every node with a Ray backend). ``workers``: processes on this machine, or a
    :class:`~needlers.backend.Backend` (Ray); the shards are written here either way.
    ``randomisation``: per-trajectory scene parameters drawn from ``seed`` (module notes).
    ``on_progress(done, total, rows)`` is called before the first trajectory and after each one.
    """
    started = time.perf_counter()
    _check_settings(noise_m, seed, workers, overwrite, on_progress)
    if randomisation is not None and not isinstance(randomisation, Randomisation):
        raise InvalidParameterError(
            "`randomisation` must be a Randomisation (Randomisation.from_mapping) or None, "
            f"got {shown(randomisation)}"
        )
    folder = dataset_folder(name_or_folder)
    scene_text = resolve_scene_toml(scene_toml)
    chosen = _check_trajectories(default_trajectories(scene_text) if trajectories is None else trajectories)
    if runner is None:
        runner = run_insertion
    configuration = Configuration(
        scene_toml=scene_text,
        seed=seed,
        noise_m=float(noise_m),
        controller=CONTROLLER,
        trajectories=tuple(t.to_dict() for t in chosen),
        randomisation=None
        if randomisation is None
        else randomisation.record(seed, [t.trajectory_id for t in chosen]),
    )
    if folder.exists() and not folder.is_dir():
        raise DatasetError(f"{str(folder)!r} exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    with writer_lock(folder):
        return _generate_locked(
            folder, chosen, configuration, runner, workers, overwrite, on_progress, started
        )


def _generate_locked(
    folder: Path,
    chosen: Sequence[Trajectory],
    configuration: Configuration,
    runner: Runner,
    workers: int | Backend,
    overwrite: bool,
    on_progress: ProgressCallback | None,
    started: float,
) -> GenerateSummary:
    """The body of :func:`generate`, run while this process holds the folder's writer lock."""
    scene_text, noise_m, seed = configuration.scene_toml, configuration.noise_m, configuration.seed
    shards = _prepare_folder(folder, configuration, overwrite)
    failures: dict[int, str] = {}
    manifest = new_manifest(configuration, __version__)

    def save() -> None:
        manifest["shards"] = [shards[i].to_dict() for i in sorted(shards)]
        manifest["failures"] = [{"trajectory_id": i, "error": failures[i]} for i in sorted(failures)]
        write_manifest(folder, manifest)

    save()
    reused = len(shards)
    drawn = {
        int(entry["trajectory_id"]): {k: float(v) for k, v in entry.items() if k != "trajectory_id"}
        for entry in (configuration.randomisation or {}).get("values", [])
    }
    tasks = [
        _Task(
            runner,
            t.to_dict(),
            scene_with(scene_text, drawn[t.trajectory_id]) if t.trajectory_id in drawn else scene_text,
            float(noise_m),
            trajectory_seed(seed, t.trajectory_id),
            tuple(drawn.get(t.trajectory_id, {}).items()),
        )
        for t in chosen
        if t.trajectory_id not in shards
    ]
    new_rows = 0

    def store(outcome: _Outcome) -> None:
        nonlocal new_rows
        stored = _store(folder, outcome)
        if isinstance(stored, ShardRecord):
            shards[outcome.trajectory_id] = stored
            new_rows += stored.rows
        else:
            failures[outcome.trajectory_id] = stored
        save()

    def report(done: int, total: int) -> None:
        if on_progress is not None:
            on_progress(done, total, new_rows)

    run_batch(
        _run_trajectory,
        tasks,
        workers,
        store=store,
        kept=reused,
        on_progress=report,
        on_loss="finished shards are kept in the manifest, so rerunning resumes",
    )
    return GenerateSummary(
        folder=folder,
        rows=sum(r.rows for r in shards.values()),
        trajectories=len(chosen),
        generated=len(tasks) - len(failures),
        reused=reused,
        failures=tuple(sorted(failures.items())),
        wall_time_s=time.perf_counter() - started,
    )


__all__ = [
    "GenerateSummary",
    "ProgressCallback",
    "Runner",
    "dataset_folder",
    "default_trajectories",
    "generate",
    "resolve_scene_toml",
    "trajectory_seed",
]
