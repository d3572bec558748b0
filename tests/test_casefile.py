"""The one case-file reader: `run` and `groups` refuse the same bad files with the same one-line
message (exit 2); FIFOs, devices and oversized files are refused before they are read;
pathological TOML in a file or in ``--set`` is a message, not a traceback; numpy scalars are
accepted as parameter values and stored as plain Python numbers."""

from __future__ import annotations

import ast
import os
import threading
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad.cli import main
from shaftpad.model.casefile import MAX_CASE_BYTES, load_case, load_case_and_physical
from shaftpad.model.parameters import ParameterError, Parameters, parse_value

SRC = Path(shaftpad.__file__).parent
COMMANDS = ("run", "groups")
LIMIT = 4300  # Python's default int-string conversion limit (sys.get_int_max_str_digits())


def run_cli(capsys, *argv) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().err


def assert_one_line(code: int, err: str, *fragments: str) -> str:
    """Exit 2, exactly one line on stderr, no traceback, every fragment in it."""
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def finishes_within(seconds: float, fn):
    """fn() run in a thread; fails (instead of hanging the suite) if it does not return."""
    out = {}
    thread = threading.Thread(target=lambda: out.setdefault("value", fn()), daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"still running after {seconds} s (blocked?)"
    return out["value"]


def argv_for(command: str, case: Path, tmp_path: Path) -> list:
    return [command, case] + (["-o", tmp_path / "out.nc"] if command == "run" else [])


# --- one reader, one message -------------------------------------------------------------


@pytest.mark.parametrize("command", COMMANDS)
def test_not_utf8_same_message_for_run_and_groups(command, tmp_path, capsys):
    case = tmp_path / "latin1.toml"
    case.write_bytes("m0 = 0.5  # \u00e9\n".encode("latin-1"))
    code, err = run_cli(capsys, *argv_for(command, case, tmp_path))
    assert_one_line(code, err, str(case), "not UTF-8 text (byte 12)")
    assert not (tmp_path / "out.nc").exists()


@pytest.mark.parametrize("command", COMMANDS)
def test_fifo_refused_without_blocking(command, tmp_path, capsys):
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs on this system")
    fifo = tmp_path / "case.toml"
    os.mkfifo(fifo)  # nobody writes to it: opening it for reading would block for ever
    code, err = finishes_within(10.0, lambda: run_cli(capsys, *argv_for(command, fifo, tmp_path)))
    assert_one_line(code, err, str(fifo), "is a FIFO", "must be a regular file")


@pytest.mark.parametrize("command", COMMANDS)
def test_device_refused(command, tmp_path, capsys):
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    code, err = finishes_within(10.0, lambda: run_cli(capsys, *argv_for(command, Path("/dev/zero"),
                                                                         tmp_path)))
    assert_one_line(code, err, "'/dev/zero'", "is a device", "must be a regular file")


def test_folder_refused(tmp_path, capsys):
    code, err = run_cli(capsys, "groups", tmp_path)
    assert_one_line(code, err, str(tmp_path), "is a folder", "must be a regular file")


def test_size_limit_is_exact(tmp_path, capsys):
    """A valid case of exactly MAX_CASE_BYTES loads; one byte more is refused by name."""
    head = b"m0 = 0.25\n#"
    fits = tmp_path / "fits.toml"
    fits.write_bytes(head + b"x" * (MAX_CASE_BYTES - len(head) - 1) + b"\n")
    assert fits.stat().st_size == MAX_CASE_BYTES
    assert load_case(fits).m0 == 0.25
    big = tmp_path / "big.toml"
    big.write_bytes(fits.read_bytes() + b"\n")
    for command in COMMANDS:
        code, err = run_cli(capsys, *argv_for(command, big, tmp_path))
        assert_one_line(code, err, str(big), f"has {MAX_CASE_BYTES + 1} bytes",
                        f"at most {MAX_CASE_BYTES} (1 MiB)")


TOO_DEEP = "nests arrays or tables too deeply"
TOO_LONG = f"integers must have at most {LIMIT} digits"
PATHOLOGICAL = {
    "nested arrays": ("m0 = " + "[" * 5000 + "]" * 5000 + "\n", TOO_DEEP),
    "nested tables": ("m0 = " + "{a = " * 5000 + "1" + "}" * 5000 + "\n", TOO_DEEP),
    "long integer": ("n_cells = " + "7" * 5000 + "\n", TOO_LONG),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("name", sorted(PATHOLOGICAL))
def test_pathological_toml_in_case_file(command, name, tmp_path, capsys):
    text, fragment = PATHOLOGICAL[name]
    case = tmp_path / "bad.toml"
    case.write_text(text, encoding="utf-8")
    code, err = run_cli(capsys, *argv_for(command, case, tmp_path))
    assert_one_line(code, err, str(case), fragment)


@pytest.mark.parametrize("command", ["run", "stability"])
@pytest.mark.parametrize(("value", "fragment"), [
    ("[" * 5000, TOO_DEEP), ("{a = " * 5000, TOO_DEEP), ("7" * 5000, TOO_LONG)])
def test_pathological_set_value(command, value, fragment, tmp_path, capsys):
    case = tmp_path / "good.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 0.5\nn_cells = 8\nk_z = 0.0\n",
                    encoding="utf-8")
    argv = argv_for(command, case, tmp_path) if command == "run" else [command, case]
    code, err = run_cli(capsys, *argv, "--set", f"n_cells={value}")
    shown = f"({len(value.strip())} characters)"  # --set strips the value first
    line = assert_one_line(code, err, "--set n_cells=", shown, fragment)
    assert len(line) < 300  # the value is abbreviated, not printed in full


def test_parse_value_raises_parameter_error():
    for text in ("[" * 5000, "9" * 5000):
        with pytest.raises(ParameterError, match="value '"):
            parse_value(text)
    assert parse_value("9" * LIMIT) == int("9" * LIMIT)  # at the limit: still a number
    assert parse_value("[" * 10 + "]" * 10) == [[[[[[[[[[]]]]]]]]]]  # moderate nesting parses


# --- the model layer imports ---------------------------------------------------------------


def _imports(module: Path) -> set[str]:
    tree = ast.parse(module.read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_no_import_cycle_parameters_units():
    """parameters ← units ← casefile: parameters imports no shaftpad module, units not the
    case reader, and no module but casefile reads TOML files."""
    assert not {m for m in _imports(SRC / "model" / "parameters.py") if m.startswith("shaftpad")}
    units = _imports(SRC / "model" / "units.py")
    assert "shaftpad.model.casefile" not in units and "tomllib" not in units
    assert {"shaftpad.model.parameters", "shaftpad.model.units"} <= _imports(
        SRC / "model" / "casefile.py")


def test_one_read_gives_both_parameter_sets(cases_dir):
    path = cases_dir / "steel_shaft_bronze_bush.toml"
    params, physical = load_case_and_physical(path)
    assert physical is not None
    assert params == physical.derive(n_cells=320, output_step=0.5).params
    assert load_case_and_physical(cases_dir / "braking.toml")[1] is None


# --- groups and run agree on an overdamped stick oscillator -----------------------------------


def test_groups_accepts_what_run_accepts_overdamped(cases_dir, tmp_path, capsys):
    """c = 4e4 N s/m² makes h² > 1 + ε/a_M: the stuck pair no longer oscillates, which the
    report says instead of failing; `run` validates the same file."""
    text = (cases_dir / "steel_shaft_bronze_bush.toml").read_text(encoding="utf-8")
    assert "\nc = 1740.0 " in text
    case = tmp_path / "overdamped.toml"
    case.write_text(text.replace("\nc = 1740.0 ", "\nc = 4.0e4 "), encoding="utf-8")
    params = load_case(case)  # what `run` does first
    k = 1 + params.epsilon / params.a_M
    assert params.h**2 > k
    assert main(["groups", str(case)]) == 0
    out = capsys.readouterr().out
    assert "overdamped" in out and f"{params.h**2:.4g}" in out and f"{k:.4g}" in out
    assert main(["groups", str(cases_dir / "steel_shaft_bronze_bush.toml")]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if "stick period" in x]
    assert "overdamped" not in line


# --- numpy scalars -------------------------------------------------------------------------


def test_numpy_scalars_are_stored_as_python_numbers():
    p = Parameters(n_cells=np.int64(40), k_z=np.float32(0.1), gamma=np.float64(3.0),
                   max_events=np.float64(12.0), friction=np.str_("regularized"))
    assert type(p.n_cells) is int and p.n_cells == 40
    assert type(p.max_events) is int and p.max_events == 12
    assert type(p.k_z) is float and p.k_z == float(np.float32(0.1))
    assert type(p.gamma) is float and type(p.friction) is str
    for bad in (np.bool_(True), np.float32(40.5), np.float64("nan")):
        with pytest.raises(ParameterError, match="'n_cells'"):
            Parameters(n_cells=bad)
    with pytest.raises(ParameterError, match="'k_z'.*must be a number"):
        Parameters(k_z=np.bool_(False))


def test_parameters_round_trip_through_netcdf_attrs(tmp_path):
    params = Parameters(m0=0.0, omega1_0=4.0, t_end=0.2, n_cells=6, output_step=0.05,
                        friction="regularized")
    path = shaftpad.write_netcdf(shaftpad.simulate(params), tmp_path / "r.nc")
    with xr.open_dataset(path) as ds:
        attrs = dict(ds.attrs)
    assert not isinstance(attrs["n_cells"], int)  # netCDF gives numpy scalars back
    back = Parameters(**{name: attrs[name] for name in Parameters.names()})
    assert back == params
    assert all(type(getattr(back, n)) is type(getattr(params, n)) for n in Parameters.names())
