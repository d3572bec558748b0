"""Analyses built on the solvers: method comparison, stationary states and stability, sweeps."""
