"""ParaView snapshots of a simulation: VTK XML unstructured grids (``.vtu``) and a ``.pvd`` collection.

Each snapshot is two ASCII ``.vtu`` files, positions in m, world frame:

- ``tissue_<step>.vtu``: the tissue mesh, one tetrahedron cell (VTK type 10) per element, point data
  ``displacement_m`` (from the rest positions);
- ``needle_<step>.vtu``: the needle's nodes, base first, tip last, one line cell (VTK type 3) per beam
  element, point data ``displacement_m`` (from the needle's nodes in the first snapshot, the state before
  the first step), ``internal_force_n`` and ``internal_moment_n_m`` (the beams' elastic load on each
  node; at the base, minus the robot's reaction).

``<step>`` is the number of steps done (``000000``: the initial state). The collection ``snapshots.pvd``
lists them by simulated time, tissue as part 0 and needle as part 1; it is rewritten after every snapshot
so an interrupted run still opens.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from needlers.errors import InvalidParameterError

__all__ = ["VTK_LINE", "VTK_TETRA", "SnapshotWriter", "unstructured_grid_xml"]

VTK_TETRA = 10
VTK_LINE = 3
COLLECTION_NAME = "snapshots.pvd"


def _numbers(values: Iterable[Any], per_line: int) -> str:
    flat = list(values)
    lines = (" ".join(flat[i : i + per_line]) for i in range(0, len(flat), per_line))
    return "\n".join(lines)


def _float_text(array: np.ndarray[Any, Any]) -> str:
    return _numbers((f"{v:.9g}" for v in np.asarray(array, dtype=np.float64).ravel()), 3)


def _int_text(array: np.ndarray[Any, Any], per_line: int) -> str:
    return _numbers((str(int(v)) for v in np.asarray(array).ravel()), per_line)


def _data_array(kind: str, name: str | None, components: int, text: str) -> str:
    name_attr = f" Name={quoteattr(name)}" if name is not None else ""
    components_attr = f' NumberOfComponents="{components}"' if components > 1 else ""
    return f'<DataArray type="{kind}"{name_attr}{components_attr} format="ascii">\n{text}\n</DataArray>'


def unstructured_grid_xml(
    points: np.ndarray[Any, Any],
    cells: list[list[int]] | np.ndarray[Any, Any],
    cell_type: int,
    point_vectors: dict[str, np.ndarray[Any, Any]] | None = None,
) -> str:
    """A VTK XML UnstructuredGrid document: ``points`` (N, 3), ``cells`` (one node list each, all of
    type ``cell_type``) and optional (N, 3) point vectors by name."""
    xyz = np.asarray(points, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise InvalidParameterError(f"`points` must have shape (N, 3), got {xyz.shape}")
    cell_lists = [list(map(int, c)) for c in cells]
    for cell in cell_lists:
        if not cell or min(cell) < 0 or max(cell) >= xyz.shape[0]:
            raise InvalidParameterError(f"cell {cell} refers to points outside 0..{xyz.shape[0] - 1}")
    connectivity = np.array([i for c in cell_lists for i in c], dtype=np.int64)
    offsets = np.cumsum([len(c) for c in cell_lists], dtype=np.int64)
    types = np.full(len(cell_lists), cell_type, dtype=np.int64)
    vectors = point_vectors or {}
    point_data = ""
    if vectors:
        arrays = []
        for name, value in vectors.items():
            data = np.asarray(value, dtype=np.float64)
            if data.shape != xyz.shape:
                raise InvalidParameterError(
                    f"point data {name!r} must have shape {xyz.shape}, got {data.shape}"
                )
            arrays.append(_data_array("Float64", name, 3, _float_text(data)))
        first = next(iter(vectors))
        point_data = f"<PointData Vectors={quoteattr(first)}>\n" + "\n".join(arrays) + "\n</PointData>\n"
    connectivity_per_line = len(cell_lists[0]) if cell_lists and len(cell_lists[0]) <= 8 else 8
    return (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
        "<UnstructuredGrid>\n"
        f'<Piece NumberOfPoints="{xyz.shape[0]}" NumberOfCells="{len(cell_lists)}">\n'
        f"{point_data}"
        f"<Points>\n{_data_array('Float64', 'position_m', 3, _float_text(xyz))}\n</Points>\n"
        "<Cells>\n"
        f"{_data_array('Int64', 'connectivity', 1, _int_text(connectivity, connectivity_per_line))}\n"
        f"{_data_array('Int64', 'offsets', 1, _int_text(offsets, 12))}\n"
        f"{_data_array('UInt8', 'types', 1, _int_text(types, 24))}\n"
        "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n"
    )


class SnapshotWriter:
    """Writes tissue and needle snapshots into ``folder`` and keeps ``snapshots.pvd`` up to date.

    ``rest_positions_m`` (N, 3) are the tissue's rest node positions and ``tets`` (M, 4) its tetrahedra.
    """

    def __init__(
        self, folder: str | Path, rest_positions_m: np.ndarray[Any, Any], tets: np.ndarray[Any, Any]
    ) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self._rest = np.asarray(rest_positions_m, dtype=np.float64)
        self._tets = np.asarray(tets, dtype=np.int64)
        self._entries: list[tuple[float, int, str]] = []
        self._needle_start: np.ndarray[Any, Any] | None = None

    @property
    def files(self) -> list[Path]:
        """The ``.vtu`` files written so far, in order."""
        return [self.folder / name for _, _, name in self._entries]

    def write(
        self,
        step: int,
        time_s: float,
        tissue_positions_m: np.ndarray[Any, Any],
        needle_positions_m: np.ndarray[Any, Any],
        needle_internal_forces: np.ndarray[Any, Any],
    ) -> None:
        """Write the state after ``step`` steps (simulated time ``time_s``): tissue node positions (N, 3),
        needle node positions (n, 3) and the needle's internal loads (n, 6: force [N], moment [N m])."""
        tissue = np.asarray(tissue_positions_m, dtype=np.float64)
        if tissue.shape != self._rest.shape:
            raise InvalidParameterError(
                f"`tissue_positions_m` must have shape {self._rest.shape}, got {tissue.shape}"
            )
        needle = np.asarray(needle_positions_m, dtype=np.float64)
        loads = np.asarray(needle_internal_forces, dtype=np.float64)
        if needle.ndim != 2 or needle.shape[0] < 2 or needle.shape[1] != 3:
            raise InvalidParameterError(
                f"`needle_positions_m` must have shape (n >= 2, 3), got {needle.shape}"
            )
        if loads.shape != (needle.shape[0], 6):
            raise InvalidParameterError(
                f"`needle_internal_forces` must have shape {(needle.shape[0], 6)}, got {loads.shape}"
            )
        if self._needle_start is None:
            self._needle_start = needle.copy()
        tissue_name, needle_name = f"tissue_{step:06d}.vtu", f"needle_{step:06d}.vtu"
        tissue_xml = unstructured_grid_xml(
            tissue, self._tets, VTK_TETRA, {"displacement_m": tissue - self._rest}
        )
        segments = [[i, i + 1] for i in range(needle.shape[0] - 1)]
        needle_xml = unstructured_grid_xml(
            needle,
            segments,
            VTK_LINE,
            {
                "displacement_m": needle - self._needle_start,
                "internal_force_n": loads[:, :3],
                "internal_moment_n_m": loads[:, 3:],
            },
        )
        (self.folder / tissue_name).write_text(tissue_xml, encoding="utf-8")
        (self.folder / needle_name).write_text(needle_xml, encoding="utf-8")
        self._entries += [(time_s, 0, tissue_name), (time_s, 1, needle_name)]
        self._write_collection()

    def _write_collection(self) -> None:
        rows = "\n".join(
            f'<DataSet timestep="{t:.9g}" group="" part="{part}" file={quoteattr(name)}/>'
            for t, part, name in self._entries
        )
        text = (
            '<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0" byte_order="LittleEndian">\n'
            f"<Collection>\n{rows}\n</Collection>\n</VTKFile>\n"
        )
        (self.folder / COLLECTION_NAME).write_text(text, encoding="utf-8")
