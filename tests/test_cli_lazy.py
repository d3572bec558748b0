"""``shaftpad --help`` and argument errors load none of the heavy libraries."""

from __future__ import annotations

import subprocess
import sys

import pytest

import shaftpad

HEAVY = ("xarray", "matplotlib", "scipy", "sksundae")

#: prints the heavy modules loaded after the command line ran (it exits through SystemExit)
PROBE = """
import sys
from shaftpad.cli import main
try:
    code = main(sys.argv[1:])
finally:
    print(sorted({m.split('.')[0] for m in sys.modules} & set(HEAVY)))
"""


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["plot", "--help"],
                                  ["run"], ["run", "case.toml", "--bogus"],
                                  ["sweep", "--help"], ["stability", "--box"]])
def test_help_and_argument_errors_import_no_heavy_module(argv):
    done = subprocess.run([sys.executable, "-c", PROBE.replace("HEAVY", repr(HEAVY)), *argv],
                          capture_output=True, text=True, timeout=60)
    assert done.stdout.strip().splitlines()[-1] == "[]", done.stdout + done.stderr


def test_python_api_keeps_every_public_name():
    for name in shaftpad.__all__:
        assert getattr(shaftpad, name) is not None
    assert set(shaftpad.__all__) == {"__version__", *shaftpad._EXPORTS}
    assert set(shaftpad.__all__) <= set(dir(shaftpad))
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        _ = shaftpad.nonsense


def test_mirrored_constants_match_their_sources():
    """The CLI repeats a few constants so that ``--help`` needs no heavy import."""
    from shaftpad.analysis.stability import stability
    from shaftpad.analysis.studies import compare
    from shaftpad.cli import compare as compare_cmd
    from shaftpad.cli import plot as plot_cmd
    from shaftpad.cli import run as run_cmd
    from shaftpad.cli import stability as stability_cmd
    from shaftpad.plots import runs
    from shaftpad.simulation import METHODS

    assert run_cmd.METHODS == METHODS
    assert plot_cmd.KINDS == runs.KINDS and plot_cmd.DPI_RANGE == runs.DPI_RANGE
    assert compare_cmd.DEFAULT_TOLERANCE == compare.DEFAULT_TOLERANCE
    assert compare_cmd.STRICT_FACTOR == compare.STRICT_FACTOR
    assert stability_cmd.DEFAULT_BOX == stability.DEFAULT_BOX
    from shaftpad.analysis.orbits import continuation
    from shaftpad.cli import orbit_options as cycles_cmd

    assert cycles_cmd.CONTINUATION_PARAMETERS == continuation.CONTINUATION_PARAMETERS
