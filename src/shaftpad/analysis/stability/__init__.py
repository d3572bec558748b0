"""Stationary states and their stability (the paper's Section 3), one module each:

- :mod:`~shaftpad.analysis.stability.stationary`: the stationary sliding states (24)–(25)
  and the paper's four cases;
- :mod:`~shaftpad.analysis.stability.rootfinding`: zeros of an analytic function in a
  rectangle (argument principle, bisection, Newton);
- :mod:`~shaftpad.analysis.stability.characteristic`: the characteristic function (26), its
  series (27) and its roots;
- :mod:`~shaftpad.analysis.stability.linearised`: the linearised FV DAE at a stationary
  state and its generalised eigenvalues;
- :mod:`~shaftpad.analysis.stability.stability`: the analysis of one parameter set (states,
  case, roots, verdicts);
- :mod:`~shaftpad.analysis.stability.stability_map`: the map over (m0, γ) and its check
  against simulations.

The Hopf point of the sliding state, where the periodic orbits are born, is in
:mod:`shaftpad.analysis.orbits.hopf`.
"""
