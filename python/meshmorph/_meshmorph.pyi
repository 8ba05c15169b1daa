"""Type stubs of meshmorph's extension module."""
from os import PathLike
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

class MeshmorphError(Exception): ...

class FormatError(MeshmorphError):
    path: Optional[str]
    line: Optional[int]

class MorphError(MeshmorphError):
    """A morph that could not be done. ``kind`` is ``"input"``, ``"ill_posed"``,
    ``"singular"`` or ``"spec"`` (absent for an unsound result); ``group`` the
    motion spec's group (1-based) and ``step`` the failing ``(step, steps)``, when
    known."""

    kind: str
    group: Optional[int]
    step: Optional[tuple[int, int]]

class OptionError(MeshmorphError):
    option: str

class Mesh:
    def __init__(
        self,
        points: npt.ArrayLike,
        cells: Sequence[tuple[str, npt.ArrayLike]],
        point_data: Optional[dict[str, npt.ArrayLike]] = None,
        cell_data: Optional[dict[str, npt.ArrayLike]] = None,
        point_ids: Optional[Sequence[int]] = None,
        cell_ids: Optional[Sequence[int]] = None,
    ) -> None: ...
    @property
    def points(self) -> npt.NDArray[np.float64]:
        """The (n, 3) points: a read-only view of the mesh's own (`.copy()` to change
        them, `with_points` for a mesh with other points)."""
        ...
    @property
    def cells(self) -> list[tuple[str, Union[npt.NDArray[np.int64], list[npt.NDArray[np.int64]]]]]:
        """(type, (k, nodes) int64 array) per block, read-only views of the mesh's
        own; polygons and polyhedra as lists of 1D arrays."""
        ...
    @property
    def point_data(self) -> dict[str, np.ndarray]: ...
    @property
    def cell_data(self) -> dict[str, np.ndarray]: ...
    @property
    def point_sets(self) -> dict[str, npt.NDArray[np.int64]]: ...
    @property
    def cell_sets(self) -> dict[str, npt.NDArray[np.int64]]: ...
    @property
    def point_ids(self) -> Optional[npt.NDArray[np.uint64]]: ...
    @property
    def cell_ids(self) -> Optional[npt.NDArray[np.uint64]]: ...
    @property
    def n_points(self) -> int: ...
    @property
    def n_cells(self) -> int: ...
    def with_points(self, points: npt.ArrayLike) -> "Mesh": ...
    def write(self, path: Union[str, PathLike[str]], format: Optional[str] = None, **options: Any) -> None: ...

class Morpher:
    def __init__(self, mesh: Mesh, sources: Sequence[int], method: str = "rbf", **options: Any) -> None: ...
    def morph(self, displacements: npt.ArrayLike) -> Mesh: ...

def read(path: Union[str, PathLike[str]], format: Optional[str] = None, **options: Any) -> Mesh: ...
def quality(mesh: Mesh, metrics: Optional[Sequence[str]] = None) -> dict[str, npt.NDArray[np.float64]]: ...
def measures() -> list[str]: ...
def methods() -> list[str]: ...
def cell_types() -> list[str]: ...
def _morph(
    mesh: Mesh,
    spec_json: Optional[str],
    spec_path: Optional[str],
    sources: Optional[list[int]],
    displacements: Optional[npt.NDArray[np.float64]],
    method: str,
    steps: Optional[int],
    **options: Any,
) -> tuple[Mesh, str]: ...

def _audit(
    paths: Sequence[str],
    metrics: Optional[Sequence[str]] = None,
    fail_if: Optional[Sequence[str]] = None,
    cells: str = "volume",
    format: Optional[str] = None,
    strict: bool = False,
    **read_options: str,
) -> str: ...

def _format_extensions(name: str) -> list[str]: ...
