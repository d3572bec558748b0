"""FV against kernel and the ``shaftpad compare`` command."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from figure_checks import assert_samples, data_lines
from shaftpad.analysis.studies.compare import COMPARED, compare
from shaftpad.cli import main
from shaftpad.model.casefile import load_case
from shaftpad.plots.runs import SI_LABELS
from si_cases import short_si_case

CASES = Path(__file__).resolve().parents[1] / "cases"


def _check_agreement(case: str) -> None:
    """FV with n_cells = 80 against the kernel, for one paper case.

    Pressure within 1e-3 of max p on [0, 20] and within 1 % of its range over the whole
    horizon; the first four event times within 1e-3 relative, with the same transitions.
    """
    result = compare(load_case(CASES / f"{case}.toml", n_cells=80))
    assert result.early_pressure <= 1e-3
    assert result.relative["pressure"] <= 1e-2
    fv, kernel = result.fv, result.kernel
    assert fv.sizes["event"] == kernel.sizes["event"] >= 3
    n = min(4, fv.sizes["event"])
    np.testing.assert_allclose(kernel.event_time.values[:n], fv.event_time.values[:n], rtol=1e-3)
    np.testing.assert_array_equal(kernel.event_mode_after.values, fv.event_mode_after.values)
    assert result.passed, result.table()


@pytest.mark.parametrize("case", ["acceleration", "acceleration_wear", "braking",
                                  "braking_wear"])
def test_paper_cases_agree(case):
    _check_agreement(case)


def test_comparison_dataset_and_table(tmp_path):
    from shaftpad.io.dataset import write_netcdf

    result = compare(load_case(CASES / "braking.toml", t_end=1.5, n_cells=20))
    text = result.table()
    for name in COMPARED:
        assert name in text
    path = write_netcdf(result.to_dataset(), tmp_path / "c.nc")
    with xr.open_dataset(path) as ds:
        np.testing.assert_allclose(ds.pressure_diff, ds.pressure_kernel - ds.pressure_fv)
        assert ds.theta_diff.dims == ("tau", "r")
        assert ds.sizes["event_fv"] == result.fv.sizes["event"]
        assert ds.attrs["passed"] == int(result.passed)
        assert ds.attrs["max_rel_diff_pressure"] == pytest.approx(result.relative["pressure"])
    # a tolerance nothing can meet makes the comparison fail, and says why
    strict = compare(load_case(CASES / "braking.toml", t_end=1.5, n_cells=20), tolerance=1e-12)
    assert not strict.passed and "pressure" in " ".join(strict.failures())


def test_cli_compare_writes_files_and_sets_exit_code(tmp_path, capsys):
    case = str(CASES / "braking.toml")
    out = tmp_path / "b.nc"
    assert main(["compare", case, "--set", "t_end=1", "--set", "n_cells=40", "-o",
                 str(out)]) == 0
    assert out.exists() and out.with_suffix(".png").exists()
    assert "AGREE" in capsys.readouterr().out
    assert main(["compare", case, "--set", "t_end=1", "--set", "n_cells=40", "-o",
                 str(tmp_path / "s.nc"), "--tolerance", "1e-12", "--no-figure"]) == 1
    assert main(["compare", case, "--tolerance", "-1", "-o", str(tmp_path / "x.nc")]) == 2


def test_cli_run_kernel_method(tmp_path):
    out = tmp_path / "k.nc"
    assert main(["run", str(CASES / "acceleration.toml"), "--method", "kernel", "--set",
                 "t_end=1", "-q", "-o", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["method"] == "kernel"
        assert ds.attrs["kernel_modes"] > 0


def test_cli_compare_of_an_si_case_reports_seconds(tmp_path, cases_dir, capsys,
                                                   saved_figures):
    """A [physical] case: the event times are printed in τ and in s (t = t* τ), the file
    carries ``time_s`` on ``tau`` and the SI scales, and the figure draws both runs in SI
    units: each curve passes through the file's values (the same runs, interpolated onto
    the common grid), rescaled by Section 2's scales, and the right column is their
    difference, its largest value in the title."""
    case = short_si_case(tmp_path, cases_dir, 0.2, n_cells=20)  # seizes once, at 0.130 s
    out = tmp_path / "cmp.nc"
    # 20 cells: ω2 differs by 1.9 % of its range, twice the default 1 % (θ_s by 1.25 %), so
    # the verdict is DISAGREE, exit 1, and both files are written all the same
    assert main(["compare", str(case), "-o", str(out)]) == 1
    lines = capsys.readouterr().out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.lstrip().startswith("event"))
    assert "fv [s]" in lines[header] and "kernel [s]" in lines[header]
    with xr.open_dataset(out) as ds:
        t_star = ds.attrs["si_t_star"]
        np.testing.assert_allclose(ds.time_s, ds.tau * t_star, rtol=1e-15)
        row = lines[header + 1].split()
        assert float(row[3]) == pytest.approx(float(row[1]) * t_star, rel=1e-4)  # 5 digits
        assert float(row[3]) == pytest.approx(ds.event_time_fv.values[0] * t_star, rel=1e-4)
        _check_si_compare_figure(saved_figures["cmp.png"], ds)
    assert out.with_suffix(".png").stat().st_size > 0


#: compared variable → (its scale to the SI unit drawn, from the file's attributes; offset)
SI_DRAWN = {
    "pressure": (lambda a: a["si_P_star"] * 1e-6, lambda a: 0.0),  # MPa
    "omega1": (lambda a: a["si_omega_scale"], lambda a: 0.0),  # rad/s
    "omega2": (lambda a: a["si_omega_scale"], lambda a: 0.0),
    "wear": (lambda a: a["si_U_star"] * 1e6, lambda a: 0.0),  # µm
    "theta_surface": (lambda a: a["si_T0"], lambda a: a["si_T_initial"]),  # K
}


def _check_si_compare_figure(fig, ds: xr.Dataset) -> None:
    assert len(fig.axes) == 2 * len(COMPARED)
    t = ds.time_s.values
    for row, name in enumerate(COMPARED):
        left, right = fig.axes[2 * row], fig.axes[2 * row + 1]
        scale, offset = SI_DRAWN[name]
        label = SI_LABELS[name]
        assert left.get_ylabel() == label and right.get_ylabel() == "Δ" + label
        fv_line, kernel_line = data_lines(left)
        assert (fv_line.get_label(), kernel_line.get_label()) == ("fv", "kernel")
        for line, tag in ((fv_line, "fv"), (kernel_line, "kernel")):
            assert_samples(line, t, offset(ds.attrs) + scale(ds.attrs) * ds[f"{name}_{tag}"].values)
        (diff,) = [ln for ln in data_lines(right) if ln.get_label() == "kernel − fv"]
        x = np.asarray(diff.get_xdata())
        expected = (np.interp(x, *kernel_line.get_data())
                    - np.interp(x, *fv_line.get_data()))
        np.testing.assert_allclose(diff.get_ydata(), expected, rtol=0,
                                   atol=1e-12 * np.max(np.abs(kernel_line.get_ydata())))
        assert right.get_title() == f"max |difference| = {np.max(np.abs(expected)):.3g}"
    assert fig.axes[-2].get_xlabel() == fig.axes[-1].get_xlabel() == SI_LABELS["tau"]
    assert SI_LABELS["tau"].endswith("[s]") and SI_LABELS["pressure"].endswith("[MPa]")


@pytest.mark.slow
def test_shipped_si_case_is_resolved():
    """Slow (measured over the earlier 10 s horizon: the kernel took ~13 s, 3.5e5 steps; the
    case now stops at 3 s, after three switches): the SI example at its
    own grid matches the Green's-function solution, i.e. its 320 cells resolve the surface
    layer a 39 ms slip heats. Every switch time within 3e-5 relative (measured ≤ 1e-5; the
    FV's own grid error there is ~1e-5, 320 against 1280 cells; 40 cells miss by 7e-4),
    the pressure, wear and surface temperature within 1 % of their ranges (measured 8.7e-4,
    4.8e-4, 4.3e-3)."""
    result = compare(load_case(CASES / "steel_shaft_bronze_bush.toml"))
    fv, kernel = result.fv, result.kernel
    assert fv.sizes["event"] == kernel.sizes["event"] == 3
    np.testing.assert_array_equal(kernel.event_mode_after.values, fv.event_mode_after.values)
    np.testing.assert_allclose(fv.event_time.values, kernel.event_time.values, rtol=3e-5)
    for name in ("pressure", "wear", "theta_surface"):
        assert result.relative[name] <= 1e-2, name
