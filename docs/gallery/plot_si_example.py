"""
A steel shaft in a bronze bush, in SI units
===========================================

The shipped SI example (``cases/steel_shaft_bronze_bush.toml``): a 40 mm steel shaft
driven inside a bearing-bronze bush. It slips while the bush heats it, seizes at 0.13 s,
and sticks and slips as a slow thermal cycle of seconds. Drawn in SI units::

    shaftpad run cases/steel_shaft_bronze_bush.toml -o output/steel_shaft_bronze_bush.nc
    shaftpad plot output/steel_shaft_bronze_bush.nc -o si_overview.png
"""

from pathlib import Path

import shaftpad
from shaftpad.io.dimensional import add_dimensional
from shaftpad.model.casefile import load_case_and_physical
from shaftpad.plots import overview_figure, save_figure, si_view

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

params, physical = load_case_and_physical(ROOT / "cases" / "steel_shaft_bronze_bush.toml")
ds = add_dimensional(shaftpad.simulate(params), physical)
print("switch times [s]:", ", ".join(f"{t:.4f}" for t in ds.event_time.values
                                     * physical.scales().t_star))
save_figure(overview_figure(si_view(ds)), FIGURES / "si_overview.png")
