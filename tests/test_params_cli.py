"""Invalid input is refused before any work, with a message naming parameter, value and rule."""
import json
import subprocess
import sys

import pytest
import xarray as xr

import sph
from sph.params import PARAMETERS, ParameterError, json_schema, validate

BAD = [
    ({"kernal": "quintic"}, "kernal", "known parameter"),
    ({"kernel": "spline"}, "kernel", "one of"),
    ({"particles": "many"}, "particles", "integer"),
    ({"particles": 2.5}, "particles", "integer"),
    ({"particles": 1}, "particles", ">= 4"),
    ({"diameter": 0}, "diameter", "> 0"),
    ({"diameter": -1e-3}, "diameter", "> 0"),
    ({"viscosity": float("nan")}, "viscosity", "number"),
    ({"t_end": 0.01, "output_interval": 0.1}, "output_interval", "t_end"),
    ({"dt_factor": 0}, "dt_factor", "> 0"),
    ({"layout": "hexagonal"}, "layout", "one of"),
    ({"walls": "yes"}, "walls", "true or false"),
    ({"eos": "ideal_gas"}, "eos", "one of"),
    ({"length_ratio": 0}, "length_ratio", "particles_across"),
    ({"particles_across": 20, "length_ratio": 0.05}, "length_ratio", "shortest"),
    ({"particles_across": 20, "particles": 400}, "particles", "absent"),
    ({"smoothing_length": 1e-4, "h_over_dx": 1.0}, "h_over_dx", "null"),
    ({"threads": 0}, "threads", ">= 1"),
]


@pytest.mark.parametrize("params,name,hint", BAD)
def test_bad_parameters_are_refused(params, name, hint):
    with pytest.raises(ParameterError) as caught:
        sph.plan(params)
    message = str(caught.value)
    assert caught.value.name == name and f"'{name}'" in message
    assert hint in message
    assert repr(params.get(name, caught.value.value)) in message or str(caught.value.value) in message


def test_validation_is_idempotent():
    for params in ({}, {"particles_across": 20, "length_ratio": 0}, {"smoothing_length": 1e-4}):
        once = validate(params)
        assert validate(once) == once


def test_defaults_are_valid_and_complete():
    p = validate({})
    assert set(p) == set(PARAMETERS)
    info = sph.plan({})
    assert info["params"]["kernel"] == "quintic" and info["fluid_particles"] > 2000
    assert info["reynolds"] == pytest.approx(0.0125)


def test_schema_is_generated_from_the_table():
    schema = json_schema()
    assert set(schema["properties"]) == set(PARAMETERS)
    assert schema["properties"]["kernel"]["enum"] == list(PARAMETERS["kernel"].choices)
    assert schema["additionalProperties"] is False


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "sph", *args], capture_output=True, text=True)


def test_cli_invalid_input_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "case.nc"
    result = run_cli("run", "--out", str(out), "--set", "kernel=spline")
    assert result.returncode == 2
    assert "kernel" in result.stderr and "spline" in result.stderr and "one of" in result.stderr
    assert not out.exists()


def test_cli_failed_run_keeps_previous_result(tmp_path):
    out = tmp_path / "case.nc"
    out.write_bytes(b"previous result")
    result = run_cli("run", "--out", str(out), "--set", "t_end=-1")
    assert result.returncode == 2
    assert out.read_bytes() == b"previous result"


def test_cli_run_writes_cf_dataset(tmp_path):
    out = tmp_path / "case.nc"
    result = run_cli("run", "--out", str(out), "--set", "particles_across=8",
                     "--set", "length_ratio=0", "--set", "t_end=0.02", "--set",
                     "output_interval=0.01", "--set", "eta2=1e-4")
    assert result.returncode == 0, result.stderr
    assert "[sph]" in result.stderr
    assert not list(tmp_path.glob(".*tmp"))  # atomic write leaves no temporary file
    ds = xr.open_dataset(out)
    for name, variable in {**ds.data_vars, **ds.coords}.items():
        assert variable.attrs.get("units") and variable.attrs.get("long_name"), name
    unused = set(filter(None, ds.attrs["unused_parameters"].split(", ")))
    assert unused == {"inlet", "pressure_drop", "buffer_depth"}  # only the open scenes' own
    for name in PARAMETERS:
        assert (name in ds.attrs) != (name in unused), name
    assert ds.attrs["status"] == "completed" and ds.attrs["particles_across"] == 8
    assert set(ds.error_l2.dims) == {"time"} and ds.sizes["time"] == 2
    assert ds.sizes["snapshot"] == 2
    ds.close()


def test_cli_params_lists_every_parameter():
    result = run_cli("params")
    assert result.returncode == 0
    for name in PARAMETERS:
        assert name in result.stdout


def test_cli_schema_is_json():
    result = run_cli("schema")
    assert json.loads(result.stdout) == json_schema()
