"""The dataset manifest (``_manifest.json``): configuration, column table, shards and failures.

The leading underscore keeps it out of Parquet dataset discovery: pyarrow (and so
``pandas.read_parquet(folder)``) skips files starting with ``_`` or ``.``, and a ``*.parquet`` glob never
matches it.

The manifest is rewritten atomically after every finished trajectory, so an interrupted run leaves a
manifest that lists exactly the shards that were completed and verified.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from needlers._arrays import shown
from needlers.batch import write_atomically
from needlers.dataset.schema import SCHEMA_VERSION, columns_json
from needlers.dataset.shards import ShardRecord, shard_name
from needlers.errors import DatasetError, InvalidParameterError, NeedlersError
from needlers.trajectories import Trajectory

MANIFEST_NAME = "_manifest.json"
FORMAT_NAME = "needlers-dataset"
# The controller whose commands label the rows (the only one datasets are generated with).
CONTROLLER = "inverse"


def dataset_root(folder: Any) -> Path:
    """``folder`` as a ``Path``; anything but a ``str`` or an ``os.PathLike`` is refused, naming it."""
    if not isinstance(folder, (str, os.PathLike)):
        raise InvalidParameterError(f"`folder` must be a path to a dataset folder, got {shown(folder)}")
    return Path(folder)


@dataclass(frozen=True)
class Configuration:
    """Everything that determines a dataset's rows: a folder is only resumed with an equal configuration."""

    scene_toml: str
    seed: int
    noise_m: float
    controller: str
    trajectories: tuple[dict[str, Any], ...]
    # Tissue-parameter randomisation (``needlers.dataset.randomisation.Randomisation.record``: ranges and
    # every trajectory's values); None, and absent from the manifest, for a dataset on the scene alone.
    randomisation: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        record = {
            "scene_toml": self.scene_toml,
            "seed": self.seed,
            "noise_m": self.noise_m,
            "controller": self.controller,
            "trajectories": [dict(t) for t in self.trajectories],
        }
        if self.randomisation is not None:
            record["randomisation"] = self.randomisation
        return record


_OPTIONAL_KEYS = ("randomisation",)
_CONFIGURATION_KEYS = tuple(f.name for f in fields(Configuration) if f.name not in _OPTIONAL_KEYS)


def new_manifest(configuration: Configuration, package_version: str) -> dict[str, Any]:
    """A manifest for a fresh folder: no shards or failures yet."""
    return {
        "format": FORMAT_NAME,
        "schema_version": SCHEMA_VERSION,
        "package_version": package_version,
        "configuration": configuration.to_dict(),
        "columns": columns_json(_randomised_names(configuration)),
        "shards": [],
        "failures": [],
    }


def _randomised_names(configuration: Configuration) -> tuple[str, ...]:
    ranges = (configuration.randomisation or {}).get("ranges") or {}
    return tuple(ranges)


def write_manifest(folder: Path, manifest: dict[str, Any]) -> None:
    """Write the manifest through a temporary file and an atomic rename."""
    text = json.dumps(manifest, indent=2) + "\n"
    write_atomically(
        folder / MANIFEST_NAME, lambda path: path.write_text(text, encoding="utf-8"), durable=False
    )


def load_manifest(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The manifest of a dataset folder as a dict; ``DatasetError`` if it is missing or unreadable."""
    path = dataset_root(folder) / MANIFEST_NAME
    if not path.is_file():
        raise DatasetError(f"no {MANIFEST_NAME} in {str(Path(folder))!r}: not a needlers dataset folder")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise DatasetError(f"cannot read {str(path)!r}: {error}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT_NAME:
        raise DatasetError(f"{str(path)!r} is not a needlers dataset manifest (format {FORMAT_NAME!r})")
    for key in ("schema_version", "configuration", "shards", "failures"):
        if key not in manifest:
            raise DatasetError(f"{str(path)!r} lacks the key {key!r}")
    return manifest


def shard_records(manifest: dict[str, Any]) -> list[ShardRecord]:
    """The manifest's finished shards, sorted by trajectory id.

    Every entry must name a shard file of the folder itself by its trajectory's name
    (``shard-00042.parquet``: no path, so nothing outside the folder is ever read) and each trajectory may be
    listed once; otherwise ``DatasetError`` names the entry.
    """
    entries = manifest["shards"]
    if not isinstance(entries, list):
        raise DatasetError(f"the manifest's shards must be a list, got {type(entries).__name__}")
    records: list[ShardRecord] = []
    seen: dict[int, int] = {}
    for index, entry in enumerate(entries):
        try:
            record = ShardRecord(
                trajectory_id=int(entry["trajectory_id"]),
                file=str(entry["file"]),
                rows=int(entry["rows"]),
                sha256=str(entry["sha256"]),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise DatasetError(f"malformed shard entry {index} in the manifest: {error!r}") from None
        if record.file != shard_name(record.trajectory_id):
            raise DatasetError(
                f"shard entry {index} of the manifest names {record.file!r}; expected the file "
                f"{shard_name(record.trajectory_id)!r} of trajectory {record.trajectory_id} "
                "in the dataset folder"
            )
        if record.trajectory_id in seen:
            raise DatasetError(
                f"shard entries {seen[record.trajectory_id]} and {index} of the manifest both list "
                f"trajectory {record.trajectory_id}; expected each trajectory once"
            )
        seen[record.trajectory_id] = index
        records.append(record)
    return sorted(records, key=lambda r: r.trajectory_id)


def failure_records(manifest: dict[str, Any]) -> dict[int, str]:
    """The manifest's failed trajectories, ``{trajectory_id: error}``; ``DatasetError`` names a malformed
    entry."""
    entries = manifest["failures"]
    if not isinstance(entries, list):
        raise DatasetError(f"the manifest's failures must be a list, got {shown(entries)}")
    failures: dict[int, str] = {}
    for index, entry in enumerate(entries):
        if not (
            isinstance(entry, dict)
            and _is_count(entry.get("trajectory_id"))
            and isinstance(entry.get("error"), str)
        ):
            raise DatasetError(
                f"malformed failure entry {index} in the manifest: expected "
                f'{{"trajectory_id": integer >= 0, "error": text}}, got {shown(entry)}'
            )
        failures[entry["trajectory_id"]] = entry["error"]
    return failures


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _is_text(value: Any) -> bool:
    return isinstance(value, str) and bool(value)


def _is_length(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and 0.0 <= value < math.inf


def _is_controller(value: Any) -> bool:
    return isinstance(value, str) and value == CONTROLLER


def _setting_problems(stored: dict[str, Any]) -> list[str]:
    """Values of the configuration's settings that generation could not have written."""
    checks: dict[str, tuple[Callable[[Any], bool], str]] = {
        "scene_toml": (_is_text, "scene TOML text"),
        "seed": (_is_count, "an integer >= 0"),
        "noise_m": (_is_length, "a finite number >= 0"),
        "controller": (_is_controller, repr(CONTROLLER)),
    }
    return [
        f"configuration.{key} must be {expected}, got {shown(stored[key])}"
        for key, (valid, expected) in checks.items()
        if key in stored and not valid(stored[key])
    ]


def _trajectory_problems(trajectories: Any) -> list[str]:
    if not (isinstance(trajectories, list) and trajectories):
        return ["configuration lists no trajectories"]
    problems: list[str] = []
    ids: list[int] = []
    for index, entry in enumerate(trajectories):
        try:
            ids.append(Trajectory.from_dict(entry).trajectory_id)
        except NeedlersError as error:
            problems.append(f"configuration.trajectories[{index}] is not a trajectory: {error}")
    if len(set(ids)) != len(ids):
        problems.append("configuration lists a trajectory id twice")
    return problems


def configuration_problems(manifest: dict[str, Any]) -> list[str]:
    """What is missing or malformed in the manifest's configuration (empty when it is complete).

    The settings' types and the trajectories are checked; the scene text is not parsed here (training
    and data aggregation read it, and refuse it then if it is no scene).
    """
    stored = manifest.get("configuration")
    if not isinstance(stored, dict):
        return [f"configuration must be a table, got {shown(stored)}"]
    problems = [f"configuration lacks {key!r}" for key in _CONFIGURATION_KEYS if key not in stored]
    problems += _setting_problems(stored)
    if "trajectories" in stored:
        problems += _trajectory_problems(stored["trajectories"])
    return problems


def configuration_differences(manifest: dict[str, Any], configuration: Configuration) -> list[str]:
    """Names of the settings where the folder's configuration differs from ``configuration``."""
    differences: list[str] = []
    if manifest.get("schema_version") != SCHEMA_VERSION:
        differences.append(f"schema_version ({manifest.get('schema_version')} vs {SCHEMA_VERSION})")
    stored = manifest.get("configuration", {})
    # A JSON round trip makes tuples lists and keeps floats exact, so the comparison is like for like.
    wanted = json.loads(json.dumps(configuration.to_dict()))
    for key in (*_CONFIGURATION_KEYS, *_OPTIONAL_KEYS):
        if stored.get(key) != wanted.get(key):
            differences.append("scene" if key == "scene_toml" else key)
    return differences


__all__ = [
    "MANIFEST_NAME",
    "Configuration",
    "configuration_differences",
    "configuration_problems",
    "load_manifest",
    "new_manifest",
    "shard_records",
    "write_manifest",
]
