"""Benchmark: shaftpad's FV–IDA against the method of lines a user would write for solve_ivp.

Run with ``make bench`` (or ``.venv/bin/python benchmarks/bench_solvers.py [--quick]
[--json]``). Everything is measured in one process, in one run, on the acceleration case
(m0 = 0.5, φ̇1(0) = 0, k_z = 0.01, τ_end = 60: six stick/slip switches).

Routes
------
* ``ida-hybrid``      shaftpad, finite-volume DAE with the hybrid (stick/slip) law, IDA on
  the compiled backend: ``simulate()`` timed whole (Dataset included; its stresses are
  computed when first read, and not read here: the outputs a solve_ivp user gets), the
  figure every ratio is taken against;
* ``ida-python``      the same on the Python route (scikit-sundae, numpy callbacks);
* ``ida-stresses-read`` ``ida-hybrid`` with the six stress variables read as well
  (``ds.load()``): what a user who looks at the stresses pays;
* ``ida-regularized`` shaftpad, the same DAE with the regularised law (23), compiled;
* ``kernel``          shaftpad's Green's-function solver, if present;
* the same finite-volume method of lines written here as an ODE for
  ``scipy.integrate.solve_ivp`` with the regularised law (θ_s eliminated in closed form,
  p = Σ V_i θ_i − u_z), written as a competent user would: a vectorised right-hand side,
  events at w = ±ε0 (|w| = ε0, where the regularised law leaves its stick band), and
  ``lsoda``, ``bdf``, ``radau``  finite-difference Jacobians (BDF and Radau: with the
  sparsity pattern, one vectorised call per Jacobian; LSODA takes no pattern);
  ``bdf-analytic``, ``radau-analytic`` the sparse analytic Jacobian;
  ``lsoda-analytic`` the analytic Jacobian, dense (what LSODA accepts).

Accuracy
--------
All routes discretise space identically (same graded mesh). Every route gets the same
tolerance-scan rule: its own converged solution is its run at rtol = 1e-11 (atol = 1e-2
rtol); the rtols 1e-10, 1e-9, … 1e-4 are then tried from tight to loose, and the route runs
at the loosest rtol from which every tighter rtol keeps the first four event times (for
the regularised law: the first four crossings of |w| = ε0 after τ = 0.1) within 1e-4
relative of that converged solution. The converged event times of all routes are printed
with their difference from IDA's of the same friction law (the hybrid and the regularised
models differ by up to 2e-4 in these times).

Each route at its chosen rtol is timed as the fastest of five runs (one with ``--quick``):
on a shared machine the slowest runs measure the other processes.

Per step
--------
After the route tables: every route's time per step from 20 to 1280 cells at rtol 1e-6;
then shaftpad's own FV–IDA table (linear solver chosen, unknowns IDA integrates, calls per
step of the residual, the root functions and the Jacobian) beside the scikit-sundae floor
of the same size and linear solver; the issue's targets on those figures; and cProfile's
top entries of ``simulate()`` at 40 and 160 cells; and where ``simulate()`` spends its time
outside IDA at 40, 160 and 1280 cells (the share outside the segment solver's ``solve``, with
the stresses read and not read), on each backend. Both backends appear in the per-step table
beside two floors of the same size and linear solver: scikit-sundae's (trivial Python
callbacks) and the compiled one (the probe DAE of ``shaftpad.fv.compiled.probe``: trivial
compiled callbacks, the same compiled loop).

Start-up
--------
The compiled backend's once-per-process cost, each in a fresh process: its machine code
from an empty cache directory (cold: numba compiles it) and from a warm one (the image
linked without numba), and its first solves; then ``shaftpad run cases/acceleration.toml``
end to end on each backend.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

import shaftpad
from shaftpad.fv.mesh import RadialMesh

CASE = dict(m0=0.5, omega1_0=0.0, k_z=0.01, t_end=60.0)
RTOLS = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11)
TARGET = 1e-4
N_EVENTS = 4


# --------------------------------------------------------------------------------------
# the method of lines for solve_ivp (what a user without shaftpad would write)
# --------------------------------------------------------------------------------------
class MethodOfLines:
    """y = [φ1, φ2, ω2, w, u_z, θ_1 … θ_N]; regularised friction; bodies in contact."""

    def __init__(self, params: shaftpad.Parameters) -> None:
        self.p = params
        mesh = RadialMesh.graded(params.n_cells)
        r, f, v = mesh.centres, mesh.faces, mesh.volumes
        self.n = n = r.size
        self.vol = v
        self.k = f[1:-1] / np.diff(r)
        self.rate = params.omega_tilde / v
        d1, d2 = 1.0 - r[-1], 1.0 - r[-2]
        self.cs, self.cN, self.cNm1 = 1 / d1 + 1 / d2, -d2 / (d1 * (d2 - d1)), d1 / (d2 * (d2 - d1))
        self.calls = 0
        self.size = 5 + n
        # sparsity: θ tridiagonal; rows ω2, w, u_z, θ_N depend on everything through p, λ
        pat = np.zeros((self.size, self.size), dtype=bool)
        pat[0, [2, 3]] = pat[1, 2] = True
        for row in (2, 3, 4, 5 + n - 1):
            pat[row, :] = True
        i = np.arange(n)
        pat[5 + i, 5 + i] = True
        pat[5 + i[1:], 5 + i[:-1]] = True
        pat[5 + i[:-1], 5 + i[1:]] = True
        self.sparsity = sp.csc_matrix(pat)

    def friction(self, w):
        """F and dF/dw of the regularised law (22)–(23), elementwise in ``w``."""
        p = self.p
        a = np.abs(w)
        outside = a > p.eps0
        sgn = np.where(outside, np.sign(w), (2.0 - a / p.eps0) * w / p.eps0)
        dsgn = np.where(outside, 0.0, 2.0 / p.eps0 - 2.0 * a / p.eps0**2)
        return (p.F0 * sgn - p.alpha * w + p.beta * w**3,
                p.F0 * dsgn - p.alpha + 3 * p.beta * w * w)

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """The right-hand side, vectorised: ``y`` of shape (size,) or (size, k).

        solve_ivp's BDF and Radau then build their finite-difference Jacobian in one call
        (``vectorized=True``) instead of one call per column group.
        """
        self.calls += 1
        p = self.p
        phi2, om2, w, uz, th = y[1], y[2], y[3], y[4], y[5:]
        hm = -np.expm1(-p.delta * t * t)
        ht = 2.0 * hm
        press = self.vol @ th - uz
        lam = self.friction(w)[0] * press
        q = p.gamma * lam * w
        ts = (p.Bi * ht + q - self.cN * th[-1] - self.cNm1 * th[-2]) / (self.cs + p.Bi)
        kcol = self.k if y.ndim == 1 else self.k[:, None]
        flux = np.zeros((self.n + 1,) + th.shape[1:])
        flux[1:-1] = kcol * np.diff(th, axis=0)
        flux[-1] = q - p.Bi * (ts - ht)
        out = np.empty_like(y)
        pad = p.epsilon * lam - 2 * p.h * om2 - phi2
        out[0] = w + om2
        out[1] = om2
        out[2] = pad
        out[3] = p.a_M * (p.m0 * hm - lam) - pad
        out[4] = p.k_z * np.abs(w) * press
        rate = self.rate if y.ndim == 1 else self.rate[:, None]
        out[5:] = rate * np.diff(flux, axis=0)
        return out

    def jac(self, t: float, y: np.ndarray) -> sp.csc_matrix:
        """The analytic Jacobian of :meth:`rhs` (chain rule through p, λ, θ_s)."""
        p, n = self.p, self.n
        w, uz, th = y[3], y[4], y[5:]
        press = th @ self.vol - uz
        F, dF = self.friction(w)
        lam = F * press
        J = np.zeros((self.size, self.size))
        # ∂λ/∂x for x = w, u_z, θ
        dlam = np.zeros(self.size)
        dlam[3], dlam[4], dlam[5:] = dF * press, -F, F * self.vol
        dq = p.gamma * w * dlam
        dq[3] += p.gamma * lam
        dts = dq / (self.cs + p.Bi)
        dts[5 + n - 1] -= self.cN / (self.cs + p.Bi)
        dts[5 + n - 2] -= self.cNm1 / (self.cs + p.Bi)
        dg1 = dq - p.Bi * dts
        J[0, 2] = J[0, 3] = 1.0
        J[1, 2] = 1.0
        dpad = p.epsilon * dlam
        dpad[2] -= 2 * p.h
        dpad[1] -= 1.0
        J[2] = dpad
        J[3] = -p.a_M * dlam - dpad
        dpress = np.zeros(self.size)
        dpress[4], dpress[5:] = -1.0, self.vol
        J[4] = p.k_z * abs(w) * dpress
        J[4, 3] += p.k_z * np.sign(w) * press
        i = np.arange(n)
        k = self.k
        J[5 + i[:-1], 5 + i[:-1]] -= self.rate[:-1] * k
        J[5 + i[1:], 5 + i[1:]] -= self.rate[1:] * k
        J[5 + i[:-1], 5 + i[1:]] += self.rate[:-1] * k
        J[5 + i[1:], 5 + i[:-1]] += self.rate[1:] * k
        J[5 + n - 1] += self.rate[-1] * dg1
        return sp.csc_matrix(J)

    def solve(self, method: str, rtol: float, analytic: bool = False):
        """One solve_ivp run with events at w = ±ε0 (|w| = ε0, the regularised stick).

        BDF and Radau get the sparsity pattern (finite differences) or the sparse analytic
        Jacobian; LSODA takes no pattern, so it gets the dense analytic Jacobian or builds
        its own by finite differences.
        """
        p = self.p
        y0 = np.zeros(self.size)
        y0[0], y0[3] = p.phi1_0, p.omega1_0
        events = [lambda t, y: y[3] - self.p.eps0, lambda t, y: y[3] + self.p.eps0]
        kw: dict = {}
        if method in ("BDF", "Radau"):
            kw["vectorized"] = True
            if analytic:
                kw["jac"] = self.jac
            else:
                kw["jac_sparsity"] = self.sparsity
        elif analytic:
            kw["jac"] = lambda t, y: self.jac(t, y).toarray()
        self.calls = 0
        sol = solve_ivp(self.rhs, (0.0, p.t_end), y0, method=method, rtol=rtol,
                        atol=rtol * 1e-2, events=events, **kw)
        if not sol.success:
            raise RuntimeError(f"solve_ivp {method} failed: {sol.message}")
        times = np.sort(np.concatenate(sol.t_events))
        return dict(events=times[times > 0.1][:N_EVENTS], steps=len(sol.t) - 1,
                    calls=self.calls, njev=int(sol.njev), restarts=0)


# --------------------------------------------------------------------------------------
# the shaftpad routes
# --------------------------------------------------------------------------------------
def shaftpad_route(friction: str, read_stresses: bool = False, backend: str = "compiled"
                   ) -> Callable[[shaftpad.Parameters, float], dict]:
    def run(params: shaftpad.Parameters, rtol: float) -> dict:
        ds = shaftpad.simulate(params.replace(friction=friction, rtol=rtol, atol=rtol * 1e-2,
                                              output_step=params.t_end / 600),
                               backend=backend)
        if read_stresses:
            ds.load()
        t = ds.event_time.values
        return dict(events=t[t > 0.1][:N_EVENTS], steps=int(ds.attrs.get("n_steps", -1)),
                    calls=int(ds.attrs["n_residual_evals"]),
                    njev=int(ds.attrs["n_jacobian_evals"]), restarts=int(ds.attrs["n_restarts"]))
    return run


def kernel_route(params: shaftpad.Parameters, rtol: float) -> dict:
    ds = shaftpad.simulate(params, method="kernel")
    t = ds.event_time.values
    return dict(events=t[t > 0.1][:N_EVENTS], steps=int(ds.attrs.get("n_steps", -1)),
                calls=-1, njev=-1, restarts=int(ds.attrs.get("n_restarts", 0)))


def ivp_route(method: str, analytic: bool = False):
    def run(params: shaftpad.Parameters, rtol: float) -> dict:
        return MethodOfLines(params.replace(friction="regularized")).solve(method, rtol, analytic)
    return run


ROUTES: dict[str, tuple[str, Callable]] = {
    "ida-hybrid": ("hybrid", shaftpad_route("hybrid")),
    # the same on the Python route (scikit-sundae with numpy callbacks)
    "ida-python": ("hybrid", shaftpad_route("hybrid", backend="python")),
    # the same with the thermal stress fields read (computed on first read)
    "ida-stresses-read": ("hybrid", shaftpad_route("hybrid", read_stresses=True)),
    "ida-regularized": ("regularized", shaftpad_route("regularized")),
    "lsoda": ("regularized", ivp_route("LSODA")),
    "bdf": ("regularized", ivp_route("BDF")),
    "radau": ("regularized", ivp_route("Radau")),
    "bdf-analytic": ("regularized", ivp_route("BDF", analytic=True)),
    "radau-analytic": ("regularized", ivp_route("Radau", analytic=True)),
    "lsoda-analytic": ("regularized", ivp_route("LSODA", analytic=True)),
}
#: the solve_ivp routes, the baseline shaftpad is compared with
IVP_ROUTES = ("lsoda", "bdf", "radau", "bdf-analytic", "radau-analytic", "lsoda-analytic")


@dataclass
class Row:
    route: str
    n_cells: int
    rtol: float
    wall_time: float
    ratio: float = float("nan")
    steps: int = -1
    calls: int = -1
    njev: int = -1
    restarts: int = 0
    event_error: float = float("nan")
    note: str = ""
    times: list[float] = field(default_factory=list)


def timed(fn, *args, repeats: int):
    walls, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(*args)
        walls.append(time.perf_counter() - t0)
    # the fastest of the repeats: what the route costs when nothing else runs (as timeit)
    return min(walls), out


def event_error(events: np.ndarray, ref: np.ndarray) -> float:
    if len(events) < N_EVENTS:
        return float("inf")
    return float(np.max(np.abs(events[:N_EVENTS] - ref) / ref))


def calibrated(name: str, params, repeats: int, budget: float) -> tuple[Row, np.ndarray]:
    """The tolerance-scan rule, the same for every route, then the timed run.

    The route's own converged solution is its run at the tightest rtol; the rtols are then
    tried from tight to loose, and the chosen one is the loosest from which every tighter
    rtol keeps the first four event times within ``TARGET`` (relative) of that solution.
    Returns the row (timed: fastest of ``repeats``) and the converged event times.
    """
    _, fn = ROUTES[name]
    start, note = time.perf_counter(), ""
    try:
        converged = fn(params, RTOLS[-1])["events"]
        chosen = RTOLS[-1]
        for rtol in reversed(RTOLS[:-1]):
            if event_error(fn(params, rtol)["events"], converged) > TARGET:
                break
            chosen = rtol
            if time.perf_counter() - start > budget:
                note = f"scan stopped after {budget:.0f} s"
                break
    except Exception as exc:  # noqa: BLE001 - report and go on
        return Row(name, params.n_cells, float("nan"), float("nan"),
                   note=f"failed: {exc}"), np.full(N_EVENTS, np.nan)
    wall, out = timed(fn, params, chosen, repeats=repeats)
    return Row(name, params.n_cells, chosen, wall, steps=out["steps"], calls=out["calls"],
               njev=out["njev"], restarts=out["restarts"],
               event_error=event_error(out["events"], converged), note=note), converged


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and grids")
    ap.add_argument("--json", action="store_true", help="print a JSON summary at the end")
    args = ap.parse_args(argv)
    repeats = 1 if args.quick else 5
    base = shaftpad.Parameters(**CASE)
    rows: list[Row] = []
    summary: dict = {"case": CASE, "target": TARGET, "tables": {}, "scaling": {}}
    # other processes on the cores slow both routes, but not equally: say how loaded it was
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    for n in (40, 160):
        params = base.replace(n_cells=n)
        print(f"\n== n_cells = {n}: each route at the loosest rtol from which every tighter "
              f"rtol keeps the first four event times within {TARGET:g} of its own run at "
              f"rtol {RTOLS[-1]:g}")
        table, converged = [], {}
        names = list(ROUTES) + (["kernel"] if _has_kernel() else [])
        for name in names:
            if name == "kernel":
                wall, out = timed(kernel_route, params, 0.0, repeats=repeats)
                row = Row(name, n, float("nan"), wall, steps=out["steps"],
                          event_error=event_error(out["events"], converged["ida-hybrid"]),
                          note="default kernel settings; error against ida-hybrid")
            else:
                row, converged[name] = calibrated(name, params, repeats,
                                                  budget=120.0 if n <= 40 else 300.0)
            table.append(row)
            print(f"   ... {name}: rtol {row.rtol:g}, {row.wall_time:.3f} s {row.note}",
                  file=sys.stderr, flush=True)
        base_wall = table[0].wall_time
        for row in table:
            row.ratio = row.wall_time / base_wall
        _print_table(table)
        print(f"   converged event times (rtol {RTOLS[-1]:g}):")
        for name, ev in converged.items():
            model = ROUTES[name][0]
            ref = converged["ida-hybrid" if model == "hybrid" else "ida-regularized"]
            print(f"   {name:>16} " + "  ".join(f"{x:.6f}" for x in ev)
                  + f"   (max rel. diff from IDA, same law: {event_error(ev, ref):.1e})")
        rows += table
        summary["tables"][n] = [asdict(r) for r in table]
        ivp = [r for r in table if r.route in IVP_ROUTES and np.isfinite(r.wall_time)]
        if ivp:
            fastest = min(ivp, key=lambda r: r.wall_time)
            speedup = fastest.wall_time / base_wall
            summary["tables"][f"speedup_{n}"] = speedup
            summary["tables"][f"fastest_{n}"] = fastest.route
            read = next(r for r in table if r.route == "ida-stresses-read")
            summary["tables"][f"speedup_read_{n}"] = fastest.wall_time / read.wall_time
            print(f"   fastest solve_ivp route ({fastest.route}, rtol {fastest.rtol:g}) / "
                  f"ida-hybrid (simulate() timed whole) = {speedup:.1f}x")
    grids = (20, 40, 80, 160) if args.quick else (20, 40, 80, 160, 320, 640, 1280)
    print("\n== time per step against n_cells (rtol 1e-6)")
    print(f"{'n_cells':>8} " + " ".join(f"{name:>16}" for name in ROUTES))
    per_step: dict[str, list[float]] = {name: [] for name in ROUTES}
    for _, fn in ROUTES.values():  # a first call pays imports and caches: not a step cost
        fn(base.replace(n_cells=grids[0]), 1e-6)
    for n in grids:
        params = base.replace(n_cells=n)
        cells = []
        for name, (_, fn) in ROUTES.items():
            if name.startswith("lsoda") and n > 320:
                per_step[name].append(float("nan"))
                cells.append(f"{'(dense FD: skip)':>16}")
                continue
            wall, out = timed(fn, params, 1e-6, repeats=1)
            value = wall / out["steps"] if out["steps"] > 0 else float("nan")
            per_step[name].append(value)
            cells.append(f"{value * 1e6:13.1f} us")
        print(f"{n:8d} " + " ".join(cells), flush=True)
    for name, values in per_step.items():
        v = np.array(values)
        ok = np.isfinite(v) & (np.array(grids) >= 80)
        if ok.sum() >= 2:
            slope = np.polyfit(np.log(np.array(grids)[ok]), np.log(v[ok]), 1)[0]
            summary["scaling"][name] = {"exponent": float(slope),
                                        "per_step": dict(zip(grids, values, strict=True))}
            print(f"   {name}: time per step ~ n_cells^{slope:.2f} (fit over n_cells >= 80)")
    if _has_kernel():
        print("\n== kernel solver: time per step against the horizon (O(M) per step)")
        summary["kernel_horizon"] = {}
        for t_end in (30.0, 60.0, 120.0, 240.0):
            params = base.replace(t_end=t_end, output_step=0.1)
            wall, ds = timed(lambda q: shaftpad.simulate(q, method="kernel"), params,
                             repeats=1)
            steps = int(ds.attrs.get("kernel_steps", 0)) or 1
            summary["kernel_horizon"][t_end] = wall / steps
            print(f"   t_end {t_end:6.0f}: {steps:6d} steps, {wall:6.3f} s, "
                  f"{wall / steps * 1e6:7.1f} us/step")
    summary["per_step"] = fv_per_step(base, grids)
    _print_targets(summary)
    for n in (40, 160):
        print(f"\n== profile of simulate() at {n} cells (ida-hybrid, rtol 1e-5), by own time")
        profile(base.replace(n_cells=n, rtol=1e-5, atol=1e-7))
    share_grids = (40, 160) if args.quick else (40, 160, 1280)
    summary["output_share"] = {b: output_share(base, share_grids, b)
                               for b in ("python", "compiled")}
    summary["startup"] = startup(1 if args.quick else 3)
    print(f"\nload average {os.getloadavg()[0]:.2f} at the end")
    if args.json:
        print(json.dumps(summary, default=float, indent=1))
    return 0


def ida_floor(size: int, band: tuple[int, int] | None, repeats: int = 5) -> float:
    """Time per step of IDA on y' + y = 0 with ``size`` unknowns and callbacks that do
    nothing, with shaftpad's linear solver (dense LU, or band LU of half-bandwidths
    ``band``), an analytic Jacobian and as many root functions as the driver uses: what any
    scikit-sundae model of this size pays (IDA's C work and the callbacks' wrapping)."""
    from sksundae.ida import IDA

    from shaftpad.model.hybrid import SLOTS

    diag = np.arange(size)

    def res(t, y, yp, r):
        np.add(yp, y, out=r)

    def jac(t, y, yp, r, cj, JJ):
        JJ[diag, diag] = 1.0 + cj

    def events(t, y, yp, ev):
        ev[:] = 1.0

    n_events = len(SLOTS) + 3  # the model's slots and the driver's
    events.terminal = [False] * n_events
    solver_kw = ({"linsolver": "dense"} if band is None else
                 {"linsolver": "band", "lband": band[0], "uband": band[1]})
    solver = IDA(res, rtol=1e-9, atol=1e-11, jacfn=jac, eventsfn=events,
                 num_events=n_events, max_num_steps=100_000, **solver_kw)
    y0 = np.ones(size)
    walls, out = [], None
    for _ in range(repeats):  # t_end 25: about 450 steps at rtol 1e-9, like shaftpad's runs
        start = time.perf_counter()
        out = solver.solve([0.0, 25.0], y0, -y0)
        walls.append(time.perf_counter() - start)
    return min(walls) / (out.t.size - 1)


def compiled_floor(size: int, band: tuple[int, int] | None, repeats: int = 5) -> float:
    """Time per step of the compiled route on the probe DAE of
    :mod:`shaftpad.fv.compiled.probe` (ẋ + x = 0, z = 2x; callbacks that cost next to
    nothing) with ``size`` unknowns, shaftpad's linear solver (dense LU, or band LU with
    the half-bandwidths ``band`` = (lower, upper) of shaftpad's band system) and the same
    compiled step loop: the floor of the compiled backend."""
    from shaftpad.fv.compiled import probe
    from shaftpad.fv.compiled.engine import CompiledSegmentSolver

    m = size // 2
    buffer = probe.data(np.ones(m), -1.0, -1.0)  # root levels never reached
    solver = CompiledSegmentSolver(
        probe.problem(buffer, band is not None), 2 * m, rtol=1e-9, atol=1e-11,
        algebraic=range(1, 2 * m, 2), directions=[-1, 0], terminal=[True, False],
        band=None if band is None else (band[1], band[0]))
    y0, yp0 = np.ones(2 * m), np.zeros(2 * m)
    y0[1::2], yp0[0::2] = 2.0, -1.0
    walls, seg = [], None
    for _ in range(repeats):  # t_end 25, as the scikit-sundae floor
        start = time.perf_counter()
        seg = solver.solve(0.0, 25.0, y0, yp0, 10**6, "the floor")
        walls.append(time.perf_counter() - start)
    return min(walls) / (seg.t.size - 1)


def fv_per_step(base: shaftpad.Parameters, grids, repeats: int = 5) -> dict:
    """shaftpad's FV–IDA time per step against the grid (acceleration case, rtol 1e-6) on
    both backends: the linear solver chosen, the calls per step of the residual and the
    Jacobian, and the two floors of the same size and linear solver (scikit-sundae's, the
    compiled one); each time the fastest of ``repeats`` rounds, every round running every
    grid in turn, so that a burst of load on a shared machine is spread over all grids."""
    from shaftpad.fv.banded import BandedSystem
    from shaftpad.fv.driver import FVIntegrator

    print("\n== shaftpad FV-IDA per step (integrate_fv, rtol 1e-6, atol 1e-8; fastest of "
          f"{repeats} rounds over all grids), both backends, and the floors of the same size "
          "and solver: scikit-sundae's (IDA on y' + y = 0, trivial Python callbacks) and the "
          "compiled one (the probe DAE, trivial compiled callbacks, the same loop)")
    setups = {}
    for n in grids:
        params = base.replace(n_cells=n, rtol=1e-6, atol=1e-8, output_step=0.1)
        integ = FVIntegrator(params)
        band, size = None, integ.dae.layout.size
        if integ.linear_solver == "band":
            system = BandedSystem(integ.dae)
            band, size = (system.lband, system.uband), system.size
        setups[n] = (params, integ.linear_solver, band, size)
    backends = ("python", "compiled")
    walls = {(n, b): [] for n in grids for b in backends}
    solves = {(n, b): [] for n in grids for b in backends}
    floors = {(n, b): [] for n in grids for b in backends}
    results = {}
    for b in backends:  # the first run of a backend pays its loading: not a step cost
        integ = FVIntegrator(setups[grids[0]][0], backend=b)
        integ.run(integ.model.rest_state(grids[0]))
    for _ in range(repeats):
        for n, (params, _, band, size) in setups.items():
            for b in backends:
                integ = FVIntegrator(params, backend=b)
                with solve_time() as spent:
                    start = time.perf_counter()
                    results[n, b] = integ.run(integ.model.rest_state(n))
                    walls[n, b].append(time.perf_counter() - start)
                solves[n, b].append(spent[0])
            floors[n, "python"].append(ida_floor(size, band, repeats=1))
            floors[n, "compiled"].append(compiled_floor(size, band, repeats=1))
    print("   IDA: the segment solver's solve calls per step; run: the whole integration "
          "(output rows included) per step")
    print("   solver: the Python route's (and the floors'); the compiled route's is the "
          "bordered LU at every size, cheaper than IDA's own, so it can run below its floor")
    print(f"{'n_cells':>8} {'solver':>6} {'unknowns':>8} {'steps':>6} {'py IDA us':>10} "
          f"{'sk floor':>9} {'c IDA us':>9} {'c floor':>8} {'/ c floor':>10} "
          f"{'py / c':>7} {'py run us':>10} {'c run us':>9} {'res/step':>9} {'jac/step':>9}")
    out: dict = {}
    for n, (_, kind, _, size) in setups.items():
        c = results[n, "compiled"].counters
        steps, py_steps = c["n_steps"], results[n, "python"].counters["n_steps"]
        out[n] = dict(solver=kind, unknowns=size, steps=steps, python_steps=py_steps,
                      per_step=min(solves[n, "compiled"]) / steps,
                      floor=min(floors[n, "compiled"]),
                      python_per_step=min(solves[n, "python"]) / py_steps,
                      python_floor=min(floors[n, "python"]),
                      run_per_step=min(walls[n, "compiled"]) / steps,
                      python_run_per_step=min(walls[n, "python"]) / py_steps,
                      residual_per_step=c["n_residual_evals"] / steps,
                      jacobian_per_step=c["n_jacobian_evals"] / steps)
    for n, row in out.items():
        print(f"{n:8d} {row['solver']:>6} {row['unknowns']:8d} {row['steps']:6d} "
              f"{row['python_per_step'] * 1e6:10.1f} {row['python_floor'] * 1e6:9.1f} "
              f"{row['per_step'] * 1e6:9.1f} {row['floor'] * 1e6:8.1f} "
              f"{row['per_step'] / row['floor']:10.2f} "
              f"{row['python_per_step'] / row['per_step']:7.2f} "
              f"{row['python_run_per_step'] * 1e6:10.1f} {row['run_per_step'] * 1e6:9.1f} "
              f"{row['residual_per_step']:9.2f} {row['jacobian_per_step']:9.3f}"
              + ("" if row["python_steps"] == row["steps"]
                 else f"  (python: {row['python_steps']} steps)"), flush=True)
    return out


@contextlib.contextmanager
def solve_time():
    """The seconds spent in the segment solvers' ``solve`` (either backend) inside."""
    from shaftpad.fv.compiled.engine import CompiledSegmentSolver
    from shaftpad.fv.sundae import SegmentSolver

    spent = [0.0]
    originals = {cls: cls.solve for cls in (SegmentSolver, CompiledSegmentSolver)}

    def timed_solve(original):
        def solve(self, *args, **kwargs):
            start = time.perf_counter()
            try:
                return original(self, *args, **kwargs)
            finally:
                spent[0] += time.perf_counter() - start
        return solve

    for cls, original in originals.items():
        cls.solve = timed_solve(original)
    try:
        yield spent
    finally:
        for cls, original in originals.items():
            cls.solve = original


def _print_targets(summary: dict) -> None:
    """The issue's targets on the figures printed above, each beside its bound if every
    shaftpad callback were free: the compiled floor, IDA's own work with callbacks that
    cost next to nothing, called from the compiled loop."""
    per, tables = summary["per_step"], summary["tables"]
    print("\n== targets (and the bound with free callbacks and IDA's own LU: the compiled "
          "floor's time per step)")
    if 40 in per:
        print(f"   compiled time per step at 40 cells / compiled floor = "
              f"{per[40]['per_step'] / per[40]['floor']:.2f} (target <= 1.3)")
        for n, target in ((320, 1.3), (1280, 3.0)):
            if n in per:
                print(f"   time per step at {n} cells / at 40 cells = "
                      f"{per[n]['per_step'] / per[40]['per_step']:.2f} (target <= {target:g}; "
                      f"with free callbacks at both sizes: floor {n} / floor 40 = "
                      f"{per[n]['floor'] / per[40]['floor']:.2f})")
    for n, target in ((40, 10.0), (160, 15.0)):
        if f"speedup_{n}" not in tables:
            continue
        line = (f"   fastest solve_ivp route / ida-hybrid at {n} cells = "
                f"{tables[f'speedup_{n}']:.1f}x ({tables[f'fastest_{n}']}; target >= "
                f"{target:g}x; {tables[f'speedup_read_{n}']:.1f}x with the stresses read "
                f"as well)")
        hybrid = next(r for r in tables[n] if r["route"] == "ida-hybrid")
        fastest = next(r for r in tables[n] if r["route"] == tables[f"fastest_{n}"])
        if n in per and hybrid["steps"] > 0:
            # ida-hybrid's own steps at its rtol, each at the floor, nothing else
            free = per[n]["floor"] * hybrid["steps"]
            line += (f"; with free callbacks and output: {hybrid['steps']} steps x "
                     f"{per[n]['floor'] * 1e6:.1f} us = {free * 1e3:.1f} ms, at most "
                     f"{fastest['wall_time'] / free:.1f}x")
        print(line)


def profile(params: shaftpad.Parameters, top: int = 12) -> None:
    """Print the functions where ``simulate()`` spends its own time (cProfile, one run).

    IDA's compiled work appears as the own time of scikit-sundae's ``solve``; the Python
    callbacks (residual, root functions, Jacobian) are listed with their call counts.
    """
    import cProfile
    import io
    import pstats

    shaftpad.simulate(params)  # imports and caches out of the profile
    prof = cProfile.Profile()
    prof.enable()
    shaftpad.simulate(params)
    prof.disable()
    text = io.StringIO()
    pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(top)
    lines = text.getvalue().splitlines()
    start = next(k for k, line in enumerate(lines) if line.lstrip().startswith("ncalls"))
    total = next(line for line in lines if "function calls" in line)
    print("   " + total.strip())
    for line in lines[start:start + top + 1]:
        print("   " + line.replace(str(Path(shaftpad.__file__).parent.parent), ""))


def output_share(base: shaftpad.Parameters, grids, backend: str, repeats: int = 5) -> dict:
    """Where ``simulate()`` with every variable read (``ds.load()``: the stresses too) spends
    its time outside IDA on ``backend``, on the benchmark case (default rtol): the time
    inside the segment solver's ``solve`` calls (IDA with all our callbacks), the Hermite
    output rows, the rest of the integrator's bookkeeping (restarts, row assembly), the
    stresses and the Dataset; each the fastest of ``repeats`` runs; and ``simulate()``
    alone, its stresses not read (so not computed)."""
    from shaftpad.fv import driver
    from shaftpad.fv.compiled import engine
    from shaftpad.fv.compiled.engine import CompiledSegmentSolver
    from shaftpad.io import dataset

    spent: dict[str, float] = {}

    def timing(owner, name: str, key: str):
        original = getattr(owner, name)

        def timed_call(*args, **kwargs):
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                spent[key] = spent.get(key, 0.0) + time.perf_counter() - start

        setattr(owner, name, timed_call)
        return original

    solver = CompiledSegmentSolver if backend == "compiled" else driver.SegmentSolver
    interpolant = engine if backend == "compiled" else driver
    keys = {"solve": (solver, "solve"), "hermite": (interpolant, "hermite_rows"),
            "integrate": (driver.FVIntegrator, "run"), "stresses": (dataset, "stress_fields")}
    originals = {key: timing(owner, name, key) for key, (owner, name) in keys.items()}
    print(f"\n== simulate() outside the integrator, {backend} backend (benchmark case, "
          f"default rtol; fastest of {repeats}): IDA = the segment solver's solve with our "
          "callbacks")
    print(f"{'n_cells':>8} {'steps':>6} {'total ms':>9} {'IDA ms':>7} {'hermite':>8} "
          f"{'driver':>7} {'stresses':>9} {'dataset':>8} {'outside':>8} {'us/step':>8} "
          f"{'IDA us/step':>12} {'unread ms':>10}")
    out: dict = {}
    try:
        for n in grids:
            params = base.replace(n_cells=n)
            shaftpad.simulate(params, backend=backend)  # imports and caches out of the timing
            best: dict[str, float] = {}
            bare = float("inf")
            for _ in range(repeats):
                spent.clear()
                start = time.perf_counter()
                ds = shaftpad.simulate(params, backend=backend).load()
                spent["total"] = time.perf_counter() - start
                if spent["total"] < best.get("total", float("inf")):
                    best = dict(spent)
                start = time.perf_counter()
                shaftpad.simulate(params, backend=backend)
                bare = min(bare, time.perf_counter() - start)
            steps = int(ds.attrs["n_steps"])
            row = {"steps": steps, "total": best["total"], "ida": best["solve"],
                   "hermite": best["hermite"],
                   "driver": best["integrate"] - best["solve"] - best["hermite"],
                   "stresses": best["stresses"],
                   "dataset": best["total"] - best["integrate"] - best["stresses"],
                   "unread": bare}
            row["outside_share"] = 1.0 - row["ida"] / row["total"]
            out[n] = row
            print(f"{n:8d} {steps:6d} {row['total'] * 1e3:9.1f} {row['ida'] * 1e3:7.1f} "
                  f"{row['hermite'] * 1e3:8.1f} {row['driver'] * 1e3:7.1f} "
                  f"{row['stresses'] * 1e3:9.1f} {row['dataset'] * 1e3:8.1f} "
                  f"{row['outside_share']:8.0%} {row['total'] / steps * 1e6:8.1f} "
                  f"{row['ida'] / steps * 1e6:12.1f} {bare * 1e3:10.1f}", flush=True)
    finally:
        for key, (owner, name) in keys.items():
            setattr(owner, name, originals[key])
    return out


#: one fresh process's start-up: the package, the compiled backend's machine code (linked
#: from the image, or compiled), its first solves (the SUNDIALS libraries loaded); and
#: whether numba was imported
STARTUP = """
import sys, time
t0 = time.perf_counter()
import shaftpad.simulation
t1 = time.perf_counter()
from shaftpad.fv.compiled.image import entries
entries()
t2 = time.perf_counter()
from shaftpad.fv.compiled.backend import preload
preload()
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, int("numba" in sys.modules))
"""


def startup(repeats: int) -> dict:
    """The compiled backend's once-per-process cost, in fresh processes: its machine code,
    from an empty cache directory (cold: numba compiles it) and from the warm one (the
    image linked without numba; fastest of ``repeats``), and its first solves; then
    ``shaftpad run`` of the acceleration case end to end on each backend, with the user's
    (warm) cache."""
    import subprocess
    import tempfile

    def probe(env: dict) -> list[float]:
        done = subprocess.run([sys.executable, "-c", STARTUP], env=env, check=True,
                              capture_output=True, text=True)
        return [float(x) for x in done.stdout.split()]

    print("\n== start-up of the compiled backend, each in a fresh process (seconds)")
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env["SHAFTPAD_CACHE_DIR"] = tmp
        cold = probe(env)
        warm = min((probe(env) for _ in range(repeats)), key=lambda r: r[1] + r[2])
    print(f"{'cache':>8} {'import shaftpad':>15} {'machine code':>13} {'first solves':>13} "
          f"{'numba imported':>15}")
    for name, row in (("cold", cold), ("warm", warm)):
        print(f"{name:>8} {row[0]:15.2f} {row[1]:13.2f} {row[2]:13.2f} "
              f"{'yes' if row[3] else 'no':>15}")
        out[name] = row
    script = Path(sys.executable).with_name("shaftpad")
    case = Path(__file__).resolve().parents[1] / "cases" / "acceleration.toml"
    print("   shaftpad run cases/acceleration.toml end to end (warm cache; fastest of "
          f"{repeats}):")
    with tempfile.TemporaryDirectory() as tmp:
        for backend in ("python", "compiled", "auto"):
            command = [str(script), "run", str(case), "-o", f"{tmp}/{backend}.nc", "--force",
                       "-q", "--backend", backend]
            subprocess.run(command, check=True, capture_output=True)  # fills the cache
            walls = []
            for _ in range(repeats):
                start = time.perf_counter()
                subprocess.run(command, check=True, capture_output=True)
                walls.append(time.perf_counter() - start)
            out[f"run_{backend}"] = min(walls)
            print(f"   --backend {backend:<9} {min(walls):6.2f} s")
    return out


def _has_kernel() -> bool:
    try:
        import shaftpad.kernel.stepper  # noqa: F401
    except ImportError:
        return False
    return True


def _print_table(table: list[Row]) -> None:
    print(f"{'route':>16} {'rtol':>7} {'wall s':>8} {'ratio':>7} {'steps':>7} {'calls':>8} "
          f"{'jac':>6} {'restarts':>8} {'event err':>10}  note")
    for r in table:
        print(f"{r.route:>16} {r.rtol:7.0e} {r.wall_time:8.3f} {r.ratio:7.2f} {r.steps:7d} "
              f"{r.calls:8d} {r.njev:6d} {r.restarts:8d} {r.event_error:10.1e}  {r.note}")


if __name__ == "__main__":
    sys.exit(main())
