"""Hostile input to ``shaftpad fit``: every case is refused before any model run with one
line naming the file, option or value, exit 2; what is valid (a byte-order mark, a long
uniform grid) is accepted. The fit's own numerics are in ``test_fitting.py``."""

from __future__ import annotations

import os
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from shaftpad.analysis.studies.fitting import MULTISTART_RANGE, Measurements, sampling
from shaftpad.cli import main
from shaftpad.io.measurements import MAX_FIELD, read_measurements
from shaftpad.model.parameters import Parameters
from shaftpad.model.work import DEFAULT_MAX_OUTPUT, format_size

CASE = "m0 = 0.0\nomega1_0 = 4.0\nk_z = 0.01\nt_end = 10.0\nn_cells = 10\n"
GOOD = "time,omega1\n0.1,3.9\n0.2,3.8\n"
#: the work function of the fit (patched to prove that no model run started)
RUN_RESULT = "shaftpad.analysis.studies.fitting.run_result"


def no_work(*args, **kwargs):
    raise AssertionError("a model run started although the input was refused")


def fit_cli(capsys, tmp_path, data, *options, sigma=("--sigma", "omega1=0.02")):
    case = tmp_path / "c.toml"
    case.write_text(CASE, encoding="utf-8")
    code = main(["fit", str(case), "--data", str(data), "--free", "F0", *options, *sigma])
    captured = capsys.readouterr()
    return code, captured.err


def refused(code: int, err: str, *fragments: str) -> None:
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def write(path: Path, content: str | bytes) -> Path:
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


FILES = {
    "latin-1": ("d.csv", "time,omega1\n0.1,3.9\n# r\xe9sum\xe9\n0.2,3.8\n".encode("latin-1"),
                ["not UTF-8 text", "0xe9"]),
    "binary": ("d.csv", b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", ["d.csv"]),
    "huge cell": ("d.csv", "time,omega1\n0.1," + "9" * 200_000 + "\n",
                  ["line 2 is not CSV", f"at most {MAX_FIELD} characters"]),
    "duplicate column": ("d.csv", "time,omega1,omega1\n0.1,1,2\n0.2,1,2\n",
                         ["column 'omega1' is given twice"]),
    "short row": ("d.csv", "time,omega1\n0.1,3.9\n0.2\n", ["line 3 has 1 values"]),
}


@pytest.mark.parametrize("label", FILES)
def test_a_bad_data_file_is_refused_before_any_run(label, capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(RUN_RESULT, no_work)
    name, content, fragments = FILES[label]
    data = write(tmp_path / name, content)
    code, err = fit_cli(capsys, tmp_path, data)
    refused(code, err, f"data file '{data}'", *fragments)


def test_a_sweep_file_as_data_is_named_as_such(capsys, tmp_path, monkeypatch):
    case = tmp_path / "c.toml"
    case.write_text(CASE, encoding="utf-8")
    sweep = tmp_path / "s.nc"
    assert main(["sweep", str(case), "--grid", "k_z=0,0.1", "--workers", "1", "-q",
                 "-o", str(sweep)]) == 0
    capsys.readouterr()
    monkeypatch.setattr(RUN_RESULT, no_work)
    code, err = fit_cli(capsys, tmp_path, sweep)
    refused(code, err, f"data file '{sweep}'", "is a shaftpad sweep file",
            "not measured records")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
def test_a_fifo_as_data_is_named_a_fifo(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(RUN_RESULT, no_work)
    fifo = tmp_path / "d.csv"
    os.mkfifo(fifo)  # opening it would block until a writer came
    code, err = fit_cli(capsys, tmp_path, fifo)
    refused(code, err, f"data file '{fifo}'", "is a FIFO (named pipe)")


OPTIONS = {
    "bound beyond 1e12": (["--bounds", "F0=0:1e308"], ["--bounds F0", "out of range",
                                                       "1e+12"]),
    "subnormal sigma": (["--sigma", "omega1=1e-320"], ["--sigma omega1", "1e-320",
                                                       "out of range", "1e-100"]),
    "zero sigma": (["--sigma", "omega1=0"], ["--sigma omega1", "out of range"]),
    "multistart 1e9": (["--multistart", "1000000000"],
                       ["--multistart = 1000000000", f"[1, {MULTISTART_RANGE[1]}]"]),
}


@pytest.mark.parametrize("label", OPTIONS)
def test_options_out_of_range_are_refused_before_any_run(label, capsys, tmp_path,
                                                          monkeypatch):
    monkeypatch.setattr(RUN_RESULT, no_work)
    options, fragments = OPTIONS[label]
    sigma = () if "--sigma" in options else ("--sigma", "omega1=0.02")
    code, err = fit_cli(capsys, tmp_path, write(tmp_path / "d.csv", GOOD), *options,
                        sigma=sigma)
    refused(code, err, *fragments)


def test_a_time_grid_of_1e10_rows_is_refused_with_its_estimate(capsys, tmp_path,
                                                                monkeypatch):
    # times 5e-10, 1e-9 and 10 are multiples of 5e-10: a run of 2e10 rows to sample them
    monkeypatch.setattr(RUN_RESULT, no_work)
    data = write(tmp_path / "d.csv", "time,omega1\n5e-10,4\n1e-9,4\n10,3\n")
    code, err = fit_cli(capsys, tmp_path, data)
    refused(code, err, f"data file '{data}'", "output_step = 5e-10", "2e+10 rows",
            "estimated", "TB", f"--max-output {format_size(DEFAULT_MAX_OUTPUT)}")


def test_a_long_uniform_grid_is_sampled_on_it():
    # 1e6 times k·1e-5 as a CSV gives them (decimal text): the grid is found, exactly
    t = np.array([float(f"{k * 1e-5:.5f}") for k in range(1, 1_000_001)])
    data = Measurements(t, {"omega1": np.ones_like(t)})
    run = sampling(Parameters(t_end=20.0), data)
    assert run.output_step == pytest.approx(1e-5, rel=1e-12) and run.t_end == t[-1]


def test_a_byte_order_mark_is_accepted(tmp_path):
    data = write(tmp_path / "d.csv", "\ufeff" + GOOD)
    read = read_measurements(data)
    assert read.names == ("omega1",)
    np.testing.assert_array_equal(read.time, [0.1, 0.2])


def test_a_large_csv_is_read_in_bounded_memory(tmp_path):
    n = 100_000
    t = np.arange(1, n + 1) * 1e-3
    lines = "\n".join(f"{a!r},{b!r}" for a, b in zip(t.tolist(), np.cos(t).tolist(),
                                                    strict=True))
    data = write(tmp_path / "d.csv", "time,omega1\n" + lines + "\n")
    tracemalloc.start()
    try:
        read = read_measurements(data)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert read.time.size == n
    # the values as doubles (2 columns), with the arrays' growth by up to a half and one
    # copy each for the checked Measurements; a list of the rows' strings took 10x more
    floats = 2 * n * 8
    assert peak < 4 * floats + 2**20, (peak, floats, data.stat().st_size)
