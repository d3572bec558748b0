"""
Stability map over (m0, γ)
==========================

Which of the paper's four cases the stationary sliding states fall in over the applied
moment m0 and the heating γ (Bi = 1, k_z = 0), hatched where no state is stable, with a
few simulations from rest marked by whether they agree::

    shaftpad stability --map stability_map.nc --map-size 41,41 --map-checks
"""

from pathlib import Path

import numpy as np

from shaftpad.analysis.stability.stability_map import GAMMA_RANGE, M0_RANGE, add_checks, compute_map
from shaftpad.model.parameters import Parameters
from shaftpad.plots.stability_map import map_figure

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

params = Parameters()
ds = compute_map(params, np.linspace(*M0_RANGE, 41), np.linspace(*GAMMA_RANGE, 41))
ds = add_checks(ds, params)
map_figure(ds, FIGURES / "stability_map.png")
