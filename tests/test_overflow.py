"""Parameters that drive the state beyond double precision are bad input: one line naming
them, exit 2, no file; the API raises NumericalOverflowError (a ParameterError and a
SimulationError) for either method."""

import pytest

import shaftpad
from shaftpad.cli import main
from shaftpad.model.errors import NumericalOverflowError

BRAKING = dict(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=2.0)
HUGE = [("omega1_0", 1e103), ("m0", 1e150), ("epsilon", 1e150), ("a_M", 1e150)]


@pytest.mark.parametrize("method", ["fv", "kernel"])
@pytest.mark.parametrize("name, value", HUGE)
def test_overflow_names_the_parameter(name, value, method):
    params = shaftpad.Parameters(**{**BRAKING, name: value})
    with pytest.raises(NumericalOverflowError) as info:
        shaftpad.simulate(params, method=method)
    exc = info.value
    assert isinstance(exc, shaftpad.ParameterError) and isinstance(exc, shaftpad.SimulationError)
    assert f"{name} = {value:.3g}" in str(exc)
    assert exc.dataset is None  # no partial result of a run that left double precision


def test_cli_overflow_is_one_line_exit_2(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 2.0\n")
    out = tmp_path / "r.nc"
    code = main(["run", str(case), "--set", "omega1_0=1e103", "-o", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "omega1_0 = 1e+103" in err
    assert not out.exists() and not list(tmp_path.glob("*.nc"))


def test_moderate_values_still_run():
    """The control: an order-one run is not affected."""
    ds = shaftpad.simulate(shaftpad.Parameters(**BRAKING))
    assert ds.attrs["status"] == "completed"
