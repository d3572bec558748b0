"""Analyses built on the solvers, one subpackage per concept:

- :mod:`~shaftpad.analysis.stability`: stationary sliding states (24)–(25), the
  characteristic function (26) and its roots, the linearised FV DAE, the stability map and
  the Hopf point of the sliding state;
- :mod:`~shaftpad.analysis.studies`: studies made of many runs: the comparison of the two
  methods, parameter sweeps and the fit to measurements;
- periodic orbits and their continuation: :mod:`~shaftpad.analysis.orbits` (shooting on a
  Poincaré section, Floquet multipliers), :mod:`~shaftpad.analysis.continuation`,
  :mod:`~shaftpad.analysis.bifurcation` (the brute-force diagram) and
  :mod:`~shaftpad.analysis.lyapunov` (the largest Lyapunov exponent).
"""
