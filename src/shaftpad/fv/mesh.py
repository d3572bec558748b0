"""The radial finite-volume mesh of the shaft, r ∈ [0, 1], refined toward the surface r = 1.

Faces are r_{j} = sin(π j / (2N)), j = 0 … N: the cell width shrinks toward r = 1, where the
frictional heat enters and the temperature gradient is steepest (eq. 11). Cell centres are
the midpoints of their faces; the volumes (per radian and unit length) are
V_i = (r²_{i+1/2} − r²_{i−1/2}) / 2, so Σ V_i = 1/2 = ∫₀¹ r dr exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RadialMesh"]


@dataclass(frozen=True, eq=False)
class RadialMesh:
    """Faces, centres and volumes of the cell-centred radial mesh."""

    faces: np.ndarray
    centres: np.ndarray
    volumes: np.ndarray

    @classmethod
    def graded(cls, n_cells: int) -> RadialMesh:
        """The sin-mapped mesh of ``n_cells`` cells (n_cells ≥ 3)."""
        if n_cells < 3:
            raise ValueError(f"n_cells = {n_cells} is out of range: must be >= 3")
        faces = np.sin(0.5 * np.pi * np.arange(n_cells + 1) / n_cells)
        faces[0], faces[-1] = 0.0, 1.0
        return cls.from_faces(faces)

    @classmethod
    def uniform(cls, n_cells: int) -> RadialMesh:
        """Equal cell widths 1/n_cells (for comparison and tests)."""
        return cls.from_faces(np.linspace(0.0, 1.0, n_cells + 1))

    @classmethod
    def from_faces(cls, faces: np.ndarray) -> RadialMesh:
        faces = np.asarray(faces, dtype=float)
        if faces[0] != 0.0 or faces[-1] != 1.0 or np.any(np.diff(faces) <= 0):
            raise ValueError("faces must increase strictly from 0 to 1")
        centres = 0.5 * (faces[1:] + faces[:-1])
        volumes = 0.5 * (faces[1:] ** 2 - faces[:-1] ** 2)
        return cls(faces=faces, centres=centres, volumes=volumes)

    @property
    def n_cells(self) -> int:
        return self.centres.size
