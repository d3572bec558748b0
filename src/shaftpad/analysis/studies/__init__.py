"""Studies made of many runs, one module (or package) each:

- :mod:`~shaftpad.analysis.studies.compare`: the FV DAE against the Green's-function
  solution, one case, both methods;
- :mod:`~shaftpad.analysis.studies.sweep`: parameter sweeps on a process pool or dask;
- :mod:`~shaftpad.analysis.studies.fitting`: the weighted least-squares fit of parameters to
  measured time series;
- :mod:`~shaftpad.analysis.studies.convergence`: grid and tolerance convergence of a case's
  event times and extremes, with the observed order.
"""
