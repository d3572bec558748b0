"""
The paper's Figs. 2–4
=====================

The four cases of the paper's Section 3 — acceleration and braking, each with small
(k_z = 0.01, curve 1) and large (k_z = 0.1, curve 2) wear — drawn as its Figs. 2
(angular speeds), 3 (contact pressure) and 4 (wear). The same as ``make run``::

    shaftpad run cases/acceleration.toml -o output/acceleration.nc   # and the other three
    shaftpad plot output --kind paper -o output
"""

from pathlib import Path

import shaftpad
from shaftpad.plots.paper import write_paper_figures

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"
OUT = ROOT / "output" / "gallery"
OUT.mkdir(parents=True, exist_ok=True)

for name in ("acceleration", "acceleration_wear", "braking", "braking_wear"):
    ds = shaftpad.simulate(shaftpad.load_case(ROOT / "cases" / f"{name}.toml"))
    print(f"{name}: {ds.attrs['n_events']} switches, p_max = {float(ds.pressure.max()):.3f}")
    shaftpad.write_netcdf(ds, OUT / f"{name}.nc")

written = write_paper_figures(OUT, FIGURES, fmt="png", dpi=150)
assert sorted(path.name for path in written) == ["fig2.png", "fig3.png", "fig4.png"]
for path in written:
    print("written", path.relative_to(ROOT))
