"""
Fitting parameters to measurements
==================================

Synthetic records of the braking case to τ = 10 (10 cells; F0 = 0.3, Bi = 1, α = 0.3),
sampled every 0.1 τ with Gaussian noise σ = 0.02 (ω1), 0.02 (θ_s) and 0.01 (p), written as
a CSV file and fitted from F0 = 0.33, Bi = 1.2, α = 0.27::

    shaftpad fit cases/braking.toml --set t_end=10 --set n_cells=10 \\
        --set F0=0.33 --set Bi=1.2 --set alpha=0.27 --data output/gallery/braking_records.csv \\
        --free F0,Bi,alpha --sigma omega1=0.02 --sigma theta_surface=0.02 \\
        --sigma pressure=0.01 --figure fit_braking.png
"""

from pathlib import Path

import numpy as np

import shaftpad
from shaftpad.analysis.studies.fitting import fit
from shaftpad.io.fit_dataset import fit_dataset
from shaftpad.plots import save_figure
from shaftpad.plots.fit import fit_figure

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"
OUT = ROOT / "output" / "gallery"
OUT.mkdir(parents=True, exist_ok=True)
SIGMA = {"omega1": 0.02, "theta_surface": 0.02, "pressure": 0.01}

truth = shaftpad.load_case(ROOT / "cases" / "braking.toml", t_end=10.0, n_cells=10,
                           output_step=0.1, F0=0.3, Bi=1.0, alpha=0.3)
ds = shaftpad.simulate(truth)
t = np.round(np.arange(1, 101) * 0.1, 12)
rows = ds.sel(tau=t, method="nearest")
rng = np.random.default_rng(7)
columns = {"tau": t} | {n: rows[n].values + rng.normal(0.0, s, t.size)
                        for n, s in SIGMA.items()}
records = OUT / "braking_records.csv"
np.savetxt(records, np.column_stack(list(columns.values())), delimiter=",",
           header=",".join(columns), comments="")

result = fit(truth.replace(F0=0.33, Bi=1.2, alpha=0.27), records, free="F0,Bi,alpha",
             sigma=SIGMA)
print(result.report())
save_figure(fit_figure(fit_dataset(result)), FIGURES / "fit_braking.png")
