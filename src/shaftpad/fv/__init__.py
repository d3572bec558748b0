"""The finite-volume method: radial mesh, heat operator (9), (11), the DAE solved by IDA."""
