"""Properties of ``box_mesh`` and ``graded_box_mesh``: the node and tet count formulas, positive volumes,
nodes on the box, and typed refusals of every bad size or cell count."""

from __future__ import annotations

from typing import Any

import numpy as np
from hostile import (
    HUGE_INTEGERS,
    NON_FINITE,
    NOT_A_NUMBER,
    NOT_AN_INTEGER,
    bad_vectors3,
    positive_reals,
    refused,
)
from hypothesis import given
from hypothesis import strategies as st

import needlers

SIZES = st.tuples(positive_reals(1e-3, 1.0), positive_reals(1e-3, 1.0), positive_reals(1e-3, 1.0))
CELLS = st.tuples(*(st.integers(1, 4) for _ in range(3)))


def tet_volumes(mesh: needlers.Mesh) -> np.ndarray[Any, np.dtype[np.float64]]:
    a, b, c, d = (mesh.nodes[mesh.tets[:, k]] for k in range(4))
    volumes: np.ndarray[Any, np.dtype[np.float64]] = np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6
    return volumes


@given(SIZES, CELLS)
def test_a_box_mesh_has_the_counted_nodes_and_positive_tets_filling_the_box(
    size_m: tuple[float, float, float], cells: tuple[int, int, int]
) -> None:
    mesh = needlers.box_mesh(size_m, cells)
    nx, ny, nz = cells
    assert mesh.node_count == (nx + 1) * (ny + 1) * (nz + 1)
    assert mesh.tet_count == 6 * nx * ny * nz
    volumes = tet_volumes(mesh)
    assert np.all(volumes > 0.0)
    assert np.isclose(volumes.sum(), np.prod(size_m), rtol=1e-9)
    assert np.allclose(mesh.nodes.min(axis=0), [-size_m[0] / 2, -size_m[1] / 2, 0.0])
    assert np.allclose(mesh.nodes.max(axis=0), [size_m[0] / 2, size_m[1] / 2, size_m[2]])


@given(bad_vectors3())
def test_a_bad_box_size_is_refused(size_m: Any) -> None:
    refused(lambda: needlers.box_mesh(size_m, (1, 1, 1)), "size_m")


@given(st.floats(max_value=0.0), st.integers(0, 2))
def test_a_non_positive_box_size_is_refused(bad: float, axis: int) -> None:
    size = [0.01, 0.01, 0.01]
    size[axis] = bad
    refused(lambda: needlers.box_mesh(tuple(size), (1, 1, 1)), "size_m")


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=0), HUGE_INTEGERS), st.integers(0, 2))
def test_a_bad_cell_count_is_refused(bad: Any, axis: int) -> None:
    cells: list[Any] = [1, 1, 1]
    cells[axis] = bad
    refused(lambda: needlers.box_mesh((0.01, 0.01, 0.01), tuple(cells)), "cells")


def test_the_node_limit_is_stated() -> None:
    error = refused(lambda: needlers.box_mesh((0.1, 0.1, 0.1), (100, 100, 100)), "cells")
    assert "200000" in str(error).replace(" ", "").replace("_", "")


GRADING = st.fixed_dictionaries(
    {
        "fine_spacing_m": positive_reals(0.004, 0.01),
        "fine_half_width_m": positive_reals(0.004, 0.02),
        "fine_depth_m": positive_reals(0.004, 0.05),
        "growth_ratio": st.floats(1.05, 1.5),
        "coarse_spacing_m": positive_reals(0.01, 0.02),
    }
)


@given(GRADING)
def test_a_graded_mesh_is_refused_or_has_positive_tets_filling_the_box(grading: dict[str, float]) -> None:
    size_m = (0.06, 0.06, 0.06)
    try:
        mesh = needlers.graded_box_mesh(size_m, **grading)
    except needlers.errors.InvalidParameterError as error:
        assert any(key in str(error) for key in grading), str(error)
        return
    volumes = tet_volumes(mesh)
    assert np.all(volumes > 0.0)
    assert np.isclose(volumes.sum(), np.prod(size_m), rtol=1e-9)


VALID_GRADING = {
    "fine_spacing_m": 0.005,
    "fine_half_width_m": 0.01,
    "fine_depth_m": 0.02,
    "growth_ratio": 1.2,
    "coarse_spacing_m": 0.01,
}


@given(st.sampled_from(sorted(VALID_GRADING)), st.one_of(NOT_A_NUMBER, NON_FINITE, st.just(-0.01)))
def test_a_bad_grading_value_is_refused(key: str, bad: Any) -> None:
    grading: dict[str, Any] = {**VALID_GRADING, key: bad}
    refused(lambda: needlers.graded_box_mesh((0.06, 0.06, 0.06), **grading), key, bad)
