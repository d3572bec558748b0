"""The compiled FV backend: the DAE as numba kernels, called by IDA without Python."""
