"""
The Hopf curve in the (m0, γ) plane
===================================

The heating γ at which the sliding state loses its stability (the Hopf point of the
linearised DAE, where the small stick–slip orbits are born), followed in the applied
moment m0, over the stability map's region without a stable stationary state::

    shaftpad continue CASE.toml --codim2 hopf --param m0=0.4:0.9 --free gamma=9:15 \\
        --max-points 11 -o hopf_curve.nc
    shaftpad stability CASE.toml --map map.nc
    shaftpad plot hopf_curve.nc map.nc -o hopf_curve_m0_gamma.png

(CASE: m0 = 0.5, ω1(0) = 0, k_z = 0.) This gallery run uses 8 cells and a 21 × 21 map so
that the documentation builds in seconds; the text of the orbits page gives the 40-cell
values.
"""

from pathlib import Path

import numpy as np

from shaftpad.analysis.orbits.codim2 import hopf_curve
from shaftpad.analysis.stability.stability_map import GAMMA_RANGE, M0_RANGE, compute_map
from shaftpad.io.orbit_dataset import codim2_dataset
from shaftpad.model.parameters import Parameters
from shaftpad.plots.branch import plane_figure
from shaftpad.plots.output import save_figure
from shaftpad.plots.style import styled

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
FIGURES = HERE.resolve().parents[1] / "docs" / "figures"

params = Parameters(m0=0.5, omega1_0=0.0, k_z=0.0, n_cells=8)
curve = codim2_dataset(hopf_curve(params, "m0", np.linspace(0.4, 0.9, 11), "gamma",
                                  (9.0, 15.0)), "hopf")
plane = compute_map(params, np.linspace(*M0_RANGE, 21), np.linspace(*GAMMA_RANGE, 21))
save_figure(styled(plane_figure)([curve], plane), FIGURES / "hopf_curve_m0_gamma.png", dpi=100)
