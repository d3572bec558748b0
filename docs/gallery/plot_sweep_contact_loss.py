"""
Does wear cause contact loss?
=============================

The acceleration case over a grid of the wear constant k_z of (18) and the applied moment
m0 of (16), to τ = 1000: the final wear and the time at which contact is lost (p → 0)::

    shaftpad sweep cases/sweep_wear_contact_loss.toml --figure sweep_wear_contact_loss.png

The printed table is what the page's statements about contact loss rest on: each contact
loss time with its margin to the end of the run.
"""

from pathlib import Path

import numpy as np

from shaftpad.analysis.studies.sweep import read_sweep_case, run_sweep
from shaftpad.model.parameters import Parameters
from shaftpad.plots import save_figure
from shaftpad.plots.sweep import plot_sweep

# sphinx-gallery runs a script in its folder without __file__
HERE = Path(__file__).parent if "__file__" in globals() else Path.cwd()
ROOT = HERE.resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

values, axes = read_sweep_case(ROOT / "cases" / "sweep_wear_contact_loss.toml")
base = Parameters(**values)
ds = run_sweep(base, axes, progress=None)
t_end = base.t_end
for k_z in ds.k_z.values:
    row = ds.contact_loss_time.sel(k_z=k_z).values
    lost = ", ".join(f"m0 {m:g}: {t:.1f}" for m, t in zip(ds.m0.values, row, strict=True)
                     if np.isfinite(t))
    print(f"k_z = {k_z:<6g} contact lost at τ = {lost or 'never'}"
          + (f"  (k_z·τ_c {np.nanmin(row) * k_z:.2f}–{np.nanmax(row) * k_z:.2f}, "
             f"the latest {t_end - np.nanmax(row):.0f} τ before the end)"
             if np.isfinite(row).any() else ""))
save_figure(plot_sweep(ds, ["final_wear", "contact_loss_time"]),
            FIGURES / "sweep_wear_contact_loss.png")
