"""The residuals' sparse matrix–vector product, written into IDA's own output array.

``A @ x`` on a SciPy CSR matrix spends about 3.5 µs per call in Python-level checks and a
new result array, against about 1 µs for the product itself at a few hundred unknowns; the
residual runs it more than once per IDA step. SciPy's compiled kernel ``csr_matvec``
(accumulating y += A x) skips both, but it lives in a private module, so it is used only
where it imports, and the public product is the fallback with the same result.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["CSRProduct", "COMPILED_KERNEL"]  # noqa: F822 (COMPILED_KERNEL: module __getattr__)


@functools.cache
def _kernel() -> Any:
    """SciPy's ``csr_matvec``, None where it does not import; imported on first use, as a
    run on a dense grid needs no scipy.sparse (a quarter second to import)."""
    try:  # a private SciPy module: the fallback below keeps working without it
        from scipy.sparse._sparsetools import csr_matvec
    except ImportError:  # pragma: no cover - depends on the SciPy release
        return None
    return csr_matvec


def __getattr__(name: str) -> Any:
    if name == "COMPILED_KERNEL":  # whether SciPy's compiled CSR kernel is used
        return _kernel() is not None
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class CSRProduct:
    """out = A x for one fixed CSR matrix A, writing into ``out`` (no new array)."""

    def __init__(self, matrix: sp.spmatrix, compiled: bool = True) -> None:
        import scipy.sparse as sp

        A = sp.csr_matrix(matrix)
        A.sum_duplicates()
        self.matrix = A
        self._args = (A.shape[0], A.shape[1], A.indptr, A.indices, A.data)
        self._kernel = _kernel() if compiled else None

    def __call__(self, x: np.ndarray, out: np.ndarray) -> None:
        # the kernel would write a strided or non-float ``out`` into a copy, silently
        if self._kernel is not None and out.flags.c_contiguous and out.dtype == np.float64:
            out.fill(0.0)
            self._kernel(*self._args, x, out)
        else:
            out[:] = self.matrix @ x
