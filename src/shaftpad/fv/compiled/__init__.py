"""The compiled FV backend: the DAE as numba kernels, called by IDA without Python.

SUNDIALS IDA is driven through ctypes on scikit-sundae's bundled libraries, with compiled
residual, root and Jacobian callbacks and step loop. numba compiles them once per machine;
their machine code is kept in a user cache directory as an image
(:mod:`shaftpad.fv.compiled.image`) that later processes link without importing numba.
Importing this package points numba's own cache there too
(:mod:`shaftpad.fv.compiled.cache`), before anything imports numba, and imports nothing
heavy itself: the libraries and the machine code are loaded when a compiled solver is first
asked for.
"""

from shaftpad.fv.compiled.cache import configure as _configure

_configure()
