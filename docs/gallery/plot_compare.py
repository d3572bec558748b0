"""
Finite volumes against the Green's-function solution
=====================================================

The braking case solved by the finite-volume DAE (80 cells) and by the paper's kernel
formulation (17)–(21), overlaid, with their differences::

    shaftpad compare cases/braking.toml --set n_cells=80
"""

from pathlib import Path

import shaftpad
from shaftpad.analysis.studies.compare import compare
from shaftpad.plots import compare_figure, save_figure

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

result = compare(shaftpad.load_case(ROOT / "cases" / "braking.toml", n_cells=80))
print(result.table(None))
save_figure(compare_figure(result.fv, result.kernel), FIGURES / "compare_braking.png")
