"""
Thermal stresses in the shaft
=============================

The radial, hoop and axial stresses and the von Mises stress over (r, τ) of the braking
case, in units of the pressure scale P*, with the profile at the von Mises peak::

    shaftpad run cases/braking.toml -o output/braking.nc
    shaftpad plot output/braking.nc --kind stresses -o stress_field.png
"""

from pathlib import Path

import shaftpad
from shaftpad.plots import save_figure
from shaftpad.plots.stresses import peak_row, stress_figure

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

ds = shaftpad.simulate(shaftpad.load_case(ROOT / "cases" / "braking.toml"))
row = peak_row(ds)
print(f"von Mises peak {float(ds.von_mises_max[row]):.2f} P* at τ = {float(ds.tau[row]):.3f}, "
      f"r = {float(ds.von_mises_max_r[row]):.3f}")
save_figure(stress_figure(ds), FIGURES / "stress_field.png")
