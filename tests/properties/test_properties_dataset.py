"""Properties of the dataset functions: ``generate`` refuses bad settings before simulating, and a damaged
manifest is never accepted: ``validate`` reports it, ``read_dataset`` and ``info`` raise ``DatasetError``
or read what is intact, never an untyped exception."""

from __future__ import annotations

import contextlib
import json
import shutil
import tempfile
from pathlib import Path
from typing import Any

import polars as pl
import pytest
from hostile import NON_FINITE, NOT_A_NUMBER, NOT_AN_INTEGER, refused
from hypothesis import given
from hypothesis import strategies as st

from needlers.dataset import info, read_dataset, validate
from needlers.dataset.manifest import MANIFEST_NAME
from needlers.errors import DatasetError
from needlers.generation import generate
from needlers.pipeline import QUICK_SCENE
from needlers.trajectories import straight

TRAJECTORIES = [
    straight((0.0005, 0.0, 0.002), trajectory_id=0),
    straight((-0.0005, 0.0, 0.002), trajectory_id=1),
]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("dataset") / "tiny"
    summary = generate(folder, trajectories=TRAJECTORIES, scene_toml=QUICK_SCENE, workers=1)
    assert summary.failures == ()
    assert validate(folder) == []
    return folder


def unused_folder() -> Path:
    return Path(tempfile.mkdtemp()) / "never-written"


def start(**overrides: Any) -> None:
    arguments: dict[str, Any] = {
        "trajectories": TRAJECTORIES,
        "scene_toml": QUICK_SCENE,
        "workers": 1,
        **overrides,
    }
    generate(arguments.pop("folder", unused_folder()), **arguments)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(max_value=-1e-300)))
def test_generate_refuses_a_bad_noise(bad: Any) -> None:
    refused(lambda: start(noise_m=bad), "noise_m", bad)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1)))
def test_generate_refuses_a_bad_seed(bad: Any) -> None:
    refused(lambda: start(seed=bad), "seed", bad)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=0)))
def test_generate_refuses_a_bad_worker_count(bad: Any) -> None:
    refused(lambda: start(workers=bad), "workers", bad)


@given(
    st.one_of(
        NOT_A_NUMBER.filter(lambda v: v is not None),  # None is the scene's training grid
        st.just([]),
        st.just([TRAJECTORIES[0], TRAJECTORIES[0]]),
        st.just(["x"]),
    )
)
def test_generate_refuses_bad_trajectories(bad: Any) -> None:
    refused(lambda: start(trajectories=bad), "trajectories")


@given(st.sampled_from(["", "../escape", "/abs", ".hidden", "a/b"]))
def test_generate_refuses_a_name_that_leaves_the_datasets_folder(bad: str) -> None:
    refused(lambda: start(folder=bad), "name", bad)


@given(st.sampled_from([None, 1, "yes", 0.0]))
def test_generate_refuses_a_flag_that_is_no_bool(bad: Any) -> None:
    refused(lambda: start(overwrite=bad), "overwrite", bad)


@given(st.sampled_from([1, "yes", 0.0, True, ["bar"]]))
def test_generate_refuses_a_progress_callback_that_is_no_function(bad: Any) -> None:
    refused(lambda: start(on_progress=bad), "on_progress", bad)


# JSON values that no field of a manifest may take in place of its own.
JSON_HOSTILE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=False),
    st.text(max_size=4),
    st.lists(st.integers(), max_size=2),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
)
# Where a hostile value goes: a path of keys (a shard or failure entry by index).
PLACES = st.sampled_from(
    [
        ("schema_version",),
        ("configuration",),
        ("configuration", "scene_toml"),
        ("configuration", "seed"),
        ("configuration", "noise_m"),
        ("configuration", "controller"),
        ("configuration", "trajectories"),
        ("configuration", "trajectories", 0),
        ("configuration", "trajectories", 0, "end_m"),
        ("shards",),
        ("shards", 0),
        ("shards", 0, "rows"),
        ("shards", 0, "sha256"),
        ("shards", 0, "trajectory_id"),
        ("failures",),
    ]
)


def _another_valid_setting(place: tuple[Any, ...], value: Any) -> bool:
    """Whether ``value`` is a setting generation could have written: another seed, noise or scene text
    (a scene text is checked for its type only; validate does not parse it)."""
    key = place[-1] if place[:1] == ("configuration",) and len(place) == 2 else None
    if key == "scene_toml":
        return isinstance(value, str) and bool(value)
    if key == "seed":
        return type(value) is int and value >= 0
    if key == "noise_m":
        return type(value) in (int, float) and 0.0 <= value < float("inf")
    return False


def damaged_copy(dataset: Path, place: tuple[Any, ...], value: Any) -> Path | None:
    """A copy of ``dataset`` with the manifest entry at ``place`` replaced by ``value`` (None: unchanged)."""
    manifest = json.loads((dataset / MANIFEST_NAME).read_text(encoding="utf-8"))
    parent: Any = manifest
    for key in place[:-1]:
        parent = parent[key]
    if parent[place[-1]] == value and type(parent[place[-1]]) is type(value):
        return None
    parent[place[-1]] = value
    folder = Path(tempfile.mkdtemp()) / "copy"
    shutil.copytree(dataset, folder)
    (folder / MANIFEST_NAME).write_text(json.dumps(manifest), encoding="utf-8")
    return folder


@given(place=PLACES, value=JSON_HOSTILE)
def test_a_damaged_manifest_is_reported_and_never_read_silently(
    dataset: Path, place: tuple[Any, ...], value: Any
) -> None:
    if _another_valid_setting(place, value):
        return  # undetectable without regenerating the shards
    folder = damaged_copy(dataset, place, value)
    if folder is None:
        return
    try:
        problems = validate(folder)
        assert problems, f"{place} = {value!r} passed validate"
        for reader in (read_dataset, info):
            with contextlib.suppress(DatasetError):
                assert isinstance(reader(folder), pl.DataFrame)
    finally:
        shutil.rmtree(folder.parent, ignore_errors=True)


@given(st.sampled_from([MANIFEST_NAME, "shard-00000.parquet"]), st.binary(max_size=64))
def test_a_corrupt_file_is_a_dataset_error(dataset: Path, name: str, content: bytes) -> None:
    folder = Path(tempfile.mkdtemp()) / "copy"
    shutil.copytree(dataset, folder)
    try:
        (folder / name).write_bytes(content)
        assert validate(folder)
        with pytest.raises(DatasetError):
            read_dataset(folder)
        with pytest.raises(DatasetError):
            info(folder)
    finally:
        shutil.rmtree(folder.parent, ignore_errors=True)


@given(st.one_of(st.none(), st.integers(), st.floats(), st.binary(max_size=4)))
def test_a_folder_that_is_no_path_is_refused(bad: Any) -> None:
    for function in (read_dataset, info, validate):
        refused(lambda function=function: function(bad), "folder", bad)


@given(st.text(st.characters(codec="ascii", categories=["L", "N"]), min_size=1, max_size=8))
def test_a_missing_folder_is_a_dataset_error_or_a_problem(name: str) -> None:
    folder = unused_folder().parent / name
    for reader in (read_dataset, info):
        refused(lambda reader=reader: reader(folder), str(folder))
    assert validate(folder)
