"""Analyses built on the solvers, one subpackage per concept (imports run stability →
studies and orbits, never back):

- :mod:`~shaftpad.analysis.stability`: stationary sliding states (24)–(25), the
  characteristic function (26) and its roots, the linearised FV DAE and the stability map;
- :mod:`~shaftpad.analysis.orbits`: periodic orbits: shooting on a Poincaré section,
  Floquet multipliers, continuation with located special points, the Hopf point of the
  sliding state and its curve in two parameters, brute-force bifurcation diagrams and
  Lyapunov exponents;
- :mod:`~shaftpad.analysis.studies`: studies made of many runs: the comparison of the two
  methods, parameter sweeps, the fit to measurements and convergence studies.
"""
