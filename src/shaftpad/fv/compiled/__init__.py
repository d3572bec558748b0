"""The compiled FV backend: the DAE as numba kernels, called by IDA without Python.

SUNDIALS IDA is driven through ctypes on scikit-sundae's bundled libraries, with
numba-compiled residual, root and Jacobian callbacks and step loop. Importing this package
points numba's cache at a user cache directory (:mod:`shaftpad.fv.compiled.cache`) before
anything imports numba, and imports nothing heavy itself: numba and the libraries are loaded
when a compiled solver is first asked for.
"""

from shaftpad.fv.compiled.cache import configure as _configure

_configure()
