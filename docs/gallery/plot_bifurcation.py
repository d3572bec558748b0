"""
Brute-force bifurcation diagrams
================================

Up and down sweeps of the acceleration case without wear (8 cells) over the heating γ, the
applied moment m0 and the Biot number Bi: the pad speed ω2 at each stick onset after the
transient, and the return times. Coarse grids, so that the gallery stays short; the
finer diagrams and the branches of the text are made by the commands given there::

    shaftpad bifurcation cases/acceleration.toml --set k_z=0 --set n_cells=8 \\
        --param gamma=8:30:8 -o gamma_diagram.nc
    shaftpad plot gamma_diagram.nc -o bifurcation_gamma.png
"""

from pathlib import Path

import numpy as np

import shaftpad
from shaftpad.analysis.orbits.bifurcation import sweep_diagram
from shaftpad.io.orbit_dataset import diagram_dataset
from shaftpad.plots import save_figure
from shaftpad.plots.branch import diagram_figure
from shaftpad.plots.style import styled

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

params = shaftpad.load_case(ROOT / "cases" / "acceleration.toml", k_z=0.0, n_cells=8)
for name, start, stop, count in (("gamma", 8.0, 30.0, 8), ("m0", 0.3, 1.0, 8),
                                 ("Bi", 0.5, 3.0, 8)):
    diagram = sweep_diagram(params, name, np.linspace(start, stop, count), workers=2)
    # drawn in the one style of shaftpad's figures, as `shaftpad plot` draws it
    figure = styled(diagram_figure)(diagram_dataset(diagram))
    save_figure(figure, FIGURES / f"bifurcation_{name}.png")
