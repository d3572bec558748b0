"""Files: every Dataset shaftpad writes is built here, with one provenance.

- :mod:`~shaftpad.io.dataset`: the Dataset of a run (the variables of
  :mod:`shaftpad.schema`) and atomic netCDF output;
- :mod:`~shaftpad.io.provenance`: the global attributes every file starts with;
- :mod:`~shaftpad.io.dimensional`: the SI companions of a result of a ``[physical]`` case;
- :mod:`~shaftpad.io.compare_dataset`: the comparison of the two methods;
- :mod:`~shaftpad.io.stability_dataset`: the stability map and its check runs;
- :mod:`~shaftpad.io.sweep_dataset`: a parameter sweep's table of metrics;
- :mod:`~shaftpad.io.fit_dataset`: a parameter fit, its data and the fitted run;
- :mod:`~shaftpad.io.orbit_dataset`: periodic orbits, branches, bifurcation diagrams and
  two-parameter curves;
- :mod:`~shaftpad.io.join`: a run and its continuations joined into one result;
- :mod:`~shaftpad.io.reading`: results opened for analysis (by seconds, for SI cases);
- :mod:`~shaftpad.io.measurements`: measured records read for a fit;
- :mod:`~shaftpad.io.files`: output paths and atomic writes.
"""
