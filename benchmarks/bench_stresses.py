"""The stress post-processing of a run: its share of ``simulate()``, against the previous code.

Run with ``.venv/bin/python benchmarks/bench_stresses.py``. For the braking case at 40 and
160 cells it runs the model once (:func:`shaftpad.simulation.run_result`) and times, best
of :data:`REPEATS` alternating calls in this process:

- :func:`shaftpad.io.dataset.stress_fields` (the stresses of :mod:`shaftpad.model.stresses`);
- the baseline: the same fields by the code it replaced, kept below (a stress array per
  operation, von Mises always scaled, the peak over an array of n_cells + 1 columns);
- :func:`shaftpad.io.dataset.result_dataset` (the Dataset with the stresses), to give the
  stresses' share of ``simulate()`` = run + Dataset.

The two give the same fields to round-off (checked here).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dataset import result_dataset, stress_fields
from shaftpad.model.casefile import load_case
from shaftpad.simulation import run_result

REPEATS = 7
CELLS = (40, 160)


def _baseline_von_mises(s_r, s_phi, s_z):
    scale = np.maximum(np.maximum(np.abs(s_r), np.abs(s_phi)), np.abs(s_z))
    safe = np.where(scale > 0.0, scale, 1.0)
    a, b, c = s_r / safe, s_phi / safe, s_z / safe
    return scale * np.sqrt(0.5 * ((a - b) ** 2 + (b - c) ** 2 + (c - a) ** 2))


def _baseline_axial(C, a, theta, I1, nu, axial):
    return 2.0 * nu * C - a * theta if axial == "plane_strain" else a * (2.0 * I1 - theta)


def _baseline_stress_fields(fields, params, faces):
    """The stresses as the replaced code computed them."""
    theta, p, theta_s = fields["theta"], fields["pressure"], fields["theta_surface"]
    nu, axial = params.nu, params.axial
    a = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))
    theta2 = np.atleast_2d(np.asarray(theta, dtype=float))
    p2 = np.atleast_1d(np.asarray(p, dtype=float))[:, None]
    centres = 0.5 * (faces[1:] + faces[:-1])
    volumes = 0.5 * (faces[1:] ** 2 - faces[:-1] ** 2)
    I_faces = np.cumsum(theta2 * volumes, axis=1)
    I1 = I_faces[:, -1:]
    I_inner = np.concatenate([np.zeros_like(I1), I_faces[:, :-1]], axis=1)
    I_centre = I_inner + theta2 * 0.5 * (centres**2 - faces[:-1] ** 2)
    C = a * I1 - p2
    mean = I_centre / centres**2
    s_r, s_phi = C - a * mean, C + a * (mean - theta2)
    s_z = _baseline_axial(C, a, theta2, I1, nu, axial)
    vm = _baseline_von_mises(s_r, s_phi, s_z)
    I1s = theta2 @ volumes
    Cs = a * I1s - np.asarray(p, dtype=float)
    surf = _baseline_von_mises(Cs - a * I1s, Cs + a * (I1s - theta_s),
                               _baseline_axial(Cs, a, theta_s, I1s, nu, axial))
    both = np.concatenate([vm, surf[:, None]], axis=1)
    k = np.argmax(both, axis=1)
    return {"sigma_r": s_r, "sigma_phi": s_phi, "sigma_z": s_z, "von_mises": vm,
            "von_mises_max": both[np.arange(both.shape[0]), k],
            "von_mises_max_r": np.append(centres, 1.0)[k]}


def _best(calls: dict) -> dict:
    times = {name: [] for name in calls}
    for _ in range(REPEATS):
        for name, call in calls.items():  # alternating: the same load for each
            t0 = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - t0)
    return {name: min(t) for name, t in times.items()}


def main() -> int:
    base = load_case(Path(__file__).resolve().parent.parent / "cases" / "braking.toml")
    print(f"{'cells':>5} {'rows':>5} {'run':>8} {'stresses':>9} {'baseline':>9} {'ratio':>6} "
          f"{'Dataset':>8} {'share now':>9} {'share before':>12}")
    for n in CELLS:
        params = base.replace(n_cells=n)
        mesh = RadialMesh.graded(n)
        result = run_result(params)
        new = stress_fields(result.fields, params, mesh.faces)
        old = _baseline_stress_fields(result.fields, params, mesh.faces)
        for name, values in new.items():
            np.testing.assert_allclose(values, old[name], rtol=1e-12,
                                       atol=1e-12 * np.abs(old[name]).max(), err_msg=name)
        t = _best({
            "run": lambda p=params: run_result(p),
            "new": lambda r=result, p=params, m=mesh: stress_fields(r.fields, p, m.faces),
            "old": lambda r=result, p=params, m=mesh: _baseline_stress_fields(r.fields, p,
                                                                              m.faces),
            "dataset": lambda r=result, p=params, m=mesh: result_dataset(r, p, m.centres,
                                                                         m.faces),
        })
        total = t["run"] + t["dataset"]
        before = total - t["new"] + t["old"]
        print(f"{n:5d} {result.time.size:5d} {t['run'] * 1e3:6.1f}ms {t['new'] * 1e3:7.1f}ms "
              f"{t['old'] * 1e3:7.1f}ms {t['old'] / t['new']:5.2f}x {t['dataset'] * 1e3:6.1f}ms "
              f"{t['new'] / total:9.1%} {t['old'] / before:12.1%}")
    print("share: the stresses' part of simulate() = run + Dataset (with the stresses); "
          "before: with the baseline's stresses in their place")
    return 0


if __name__ == "__main__":
    sys.exit(main())
