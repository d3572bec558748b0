"""The paper's four cases through the Python API: solve, print the switch tables, save.

Run: ``.venv/bin/python cases/paper_cases.py [OUTPUT_DIR]`` (default ``output/``).
This is the way to write a study of your own: load a case, change what you study, run.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import shaftpad

CASES = Path(__file__).resolve().parent
NAMES = ("acceleration", "acceleration_wear", "braking", "braking_wear")


def main(out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in NAMES:
        params = shaftpad.load_case(CASES / f"{name}.toml")
        ds = shaftpad.simulate(params)
        i = int(np.argmax(ds.pressure.values))
        print(f"{name}: k_z = {params.k_z}, m0 = {params.m0}, omega1(0) = {params.omega1_0}; "
              f"max p = {float(ds.pressure[i]):.3f} at τ = {float(ds.tau[i]):.2f}")
        for t, a, b in zip(ds.event_time.values, ds.event_mode_before.values,
                           ds.event_mode_after.values, strict=True):
            print(f"  τ = {t:8.3f}  {shaftpad.Mode(int(a)).label:>13} -> "
                  f"{shaftpad.Mode(int(b)).label}")
        shaftpad.write_netcdf(ds, out_dir / f"{name}.nc")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("output"))
