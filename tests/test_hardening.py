"""Nothing silently accepted (issue #18): temporaries a kill leaves, repeated YAML keys,
parameters a scene does not use, resolutions below what a scene represents, threads
beyond the cores, a high Mach number, which parameter a step-count refusal names, and
several pairs per --set. Every refusal: ParameterError, exit 2, nothing written."""
import os
import signal
import socket
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import sph
from cli_helpers import ROOT, SLOW_WRITE, cli, env
from sph import io, study
from sph.cli import DuplicateKeyError, safe_load_unique
from sph.params import ParameterError, ParameterWarning

TINY = ["particles_across=8", "length_ratio=0", "t_end=0.02", "output_interval=0.01"]

def refused(params):
    with pytest.raises(ParameterError) as caught:
        sph.plan(params)
    return caught.value


# --------------------------------------------------------------------------- temporaries
def test_a_killed_write_leaves_no_result_and_the_next_write_removes_it(tmp_path):
    out = tmp_path / "case.nc"
    process = subprocess.Popen([sys.executable, "-c", SLOW_WRITE, "run", "--quiet", "--out",
                                str(out), "--set", *TINY], stderr=subprocess.PIPE, text=True,
                               env=env())
    seen = 0
    for line in process.stderr:
        seen += "[test] writing a variable" in line
        if seen == 2:  # the temporary file is half written
            break
    process.send_signal(signal.SIGKILL)
    process.communicate(timeout=60)
    left = list(tmp_path.iterdir())
    assert len(left) == 1 and not left[0].match("*.nc") and left[0].name.endswith(".tmp")
    with xr.open_dataset(left[0], engine="netcdf4") as ds:  # readable HDF5, but no result
        assert ds.attrs["status"] == io.WRITING
    result = cli("run", "--quiet", "--out", str(out), "--set", *TINY)
    assert result.returncode == 0, result.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["case.nc"]
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.attrs["status"] == "completed"


def test_a_write_removes_stale_temporaries_of_its_target_only(tmp_path):
    host = socket.gethostname()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    names = {
        "stale": f".case.nc.{dead.pid}@{host}.abc123.tmp",  # its writer is gone
        "older format": ".case.nc.k2j4h5g6.tmp",  # written before the writer was named
        "live": f".case.nc.{os.getpid()}@{host}.def456.tmp",  # this process writes it
        "other target": f".other.nc.{dead.pid}@{host}.abc123.tmp",
    }
    for name in names.values():
        (tmp_path / name).write_text("half a file")
    io.write_dataset(xr.Dataset({"a": ("x", np.arange(3.0))}, attrs={"status": "completed"}),
                     tmp_path / "case.nc")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["case.nc", names["live"], names["other target"]])
    assert io.read_dataset(tmp_path / "case.nc").attrs["status"] == "completed"


def test_the_pipeline_failure_marker_is_still_written(tmp_path):
    from sph.study.tables import failed_case_dataset

    (tmp_path / ".case.nc.1@elsewhere.abc123.tmp").write_text("left by a lost node")
    io.write_dataset(failed_case_dataset({"kernel": "cubic"}, "error: killed", -9),
                     tmp_path / "case.nc")
    assert [p.name for p in tmp_path.iterdir()] == ["case.nc"]
    ds = io.read_dataset(tmp_path / "case.nc")
    assert ds.attrs["status"] == "failed" and ds.attrs["returncode"] == -9


# --------------------------------------------------------------------------- --set
def test_set_takes_several_pairs_and_still_refuses_a_bad_one(tmp_path):
    result = cli("run", "--out", str(tmp_path / "a.nc"), "--set", "particles_across=8",
                 "kernel=spline", "--set", "t_end=0.02")
    assert result.returncode == 2 and "parameter 'kernel': got 'spline'" in result.stderr
    result = cli("run", "--out", str(tmp_path / "a.nc"), "--set", "particles_across=8", "t_end")
    assert result.returncode == 2 and "parameter '--set': got 't_end'" in result.stderr
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- repeated keys
def test_a_params_file_that_repeats_a_key_is_refused_naming_it(tmp_path):
    params = tmp_path / "case.yaml"
    params.write_text("kernel: quintic\nparticles_across: 8\nkernel: cubic\n")
    result = cli("run", "--out", str(tmp_path / "case.nc"), "--params", str(params))
    assert result.returncode == 2, result.stderr
    assert "parameter '--params'" in result.stderr and "'kernel'" in result.stderr
    assert "lines 1 and 3" in result.stderr and "Traceback" not in result.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["case.yaml"]


def test_repeated_keys_are_found_at_any_depth_and_merges_may_be_overridden():
    with pytest.raises(DuplicateKeyError) as caught:
        safe_load_unique("studies:\n  a:\n    fixed: {t_end: 0.6, t_end: 0.3}\n")
    assert caught.value.key == "t_end" and caught.value.lines == (3, 3)
    merged = safe_load_unique("base: &b {t_end: 0.6, kernel: cubic}\ncase:\n  <<: *b\n"
                              "  t_end: 0.3\n")
    assert merged["case"] == {"t_end": 0.3, "kernel": "cubic"}


def test_a_pipeline_config_file_that_repeats_a_key_is_refused(tmp_path):
    text = ("studies:\n  tiny:\n    grid:\n      kernel: [quintic]\n    fixed:\n"
            "      t_end: 0.03\n      output_interval: 0.01\n      t_end: 0.02\n")
    configfile = tmp_path / "config.yaml"
    configfile.write_text(text)
    import yaml

    config = yaml.safe_load(text)  # what Snakemake hands the Snakefile: the last value
    study.check_config(config)  # the dict alone looks fine
    with pytest.raises(study.ConfigError) as caught:
        study.check_config(config, files=[configfile])
    message = str(caught.value)
    assert str(configfile) in message and "'t_end'" in message and "lines 6 and 8" in message


@pytest.mark.slow
def test_snakemake_refuses_a_configfile_that_repeats_a_key(tmp_path):
    configfile = tmp_path / "dup.yaml"
    configfile.write_text("studies:\n  tiny:\n    grid:\n      kernel: [quintic]\n"
                          "      kernel: [cubic]\n    fixed: {particles_across: 8, "
                          "length_ratio: 0, t_end: 0.03, output_interval: 0.01}\n")
    result = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                             "--directory", str(tmp_path), "-n", "--configfile",
                             str(configfile)], capture_output=True, text=True, env=env(),
                            timeout=300, cwd=tmp_path)
    text = result.stdout + result.stderr
    assert result.returncode != 0 and "invalid pipeline config" in text, text[-3000:]
    assert "'kernel'" in text and "lines 4 and 5" in text


# --------------------------------------------------------------------------- unused parameters
@pytest.mark.parametrize("params,name", [
    (dict(scene="taylor_green", walls=False), "walls"),
    (dict(scene="taylor_green", wall_velocity="morris"), "wall_velocity"),
    (dict(scene="taylor_green", wall_layers=4), "wall_layers"),
    (dict(scene="taylor_green", length_ratio=0, particles_across=16), "length_ratio"),
    (dict(scene="taylor_green", profile_bins=8), "profile_bins"),
    (dict(scene="taylor_green", forcing="thesis"), "forcing"),
    (dict(scene="couette", forcing="thesis"), "forcing"),
    (dict(scene="pipe", walls=False), "walls"),
    (dict(walls=False, wall_layers=4, particles_across=20, length_ratio=0), "wall_layers"),
    (dict(walls=False, wall_velocity="adami", particles_across=20, length_ratio=0),
     "wall_velocity"),
])
def test_a_parameter_the_scene_does_not_use_is_refused(params, name):
    error = refused(params)
    assert error.name == name and error.value == params[name]
    assert f"does not use {name}" in str(error) and "(its default)" in str(error)


@pytest.mark.parametrize("scene", ["pipe", "taylor_green"])
def test_a_layout_the_scene_does_not_build_is_refused(scene):
    # both built a lattice for the thesis's box layouts without a word
    error = refused(dict(scene=scene, layout="box_symmetric"))
    assert error.name == "layout" and "one of lattice, random" in str(error)
    sph.plan(dict(scene=scene, layout="random"))


def test_unused_parameters_at_their_defaults_are_not_recorded_as_applied(tmp_path):
    out = tmp_path / "tg.nc"
    result = cli("run", "--quiet", "--out", str(out), "--set", "scene=taylor_green",
                 "particles_across=16", "v0=1e-3", "diameter=0.1", "t_end=0.5",
                 "output_interval=0.5")
    assert result.returncode == 0, result.stderr
    attrs = io.read_dataset(out).attrs
    unused = ("walls", "wall_velocity", "wall_layers", "length_ratio", "forcing",
              "profile_bins", "womersley", "pulse_amplitude", "pulse_mean", "pulse_harmonics",
              "inlet", "pressure_drop", "buffer_depth")  # the last three: the open scenes'
    assert attrs["unused_parameters"].split(", ") == list(unused)
    assert not set(unused) & set(attrs)
    assert attrs["kernel"] == "quintic" and attrs["particles_across"] == 16  # the used ones


def test_the_cli_refuses_an_unused_parameter_with_exit_2(tmp_path):
    result = cli("run", "--out", str(tmp_path / "a.nc"), "--set", "scene=taylor_green",
                 "length_ratio=0", "particles_across=16")
    assert result.returncode == 2
    assert "parameter 'length_ratio': got 0.0" in result.stderr
    assert "diameter x diameter" in result.stderr and list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- resolution
@pytest.mark.parametrize("params,name,minimum", [
    (dict(scene="pipe", particles_across=2, length_ratio=0), "particles_across", 3),
    (dict(scene="pipe", particles_across=3, length_ratio=0, kernel="cubic"),
     "particles_across", 4),  # h = 2 dx in 3D: support 4 dx
    (dict(particles_across=2, length_ratio=0), "particles_across", 3),
    (dict(scene="couette", particles_across=2, length_ratio=0), "particles_across", 3),
    (dict(particles_across=10, length_ratio=0, h_over_dx=4.0), "particles_across", 12),
])
def test_a_resolution_below_the_kernel_support_is_refused_naming_the_minimum(
        params, name, minimum):
    error = refused(params)
    assert error.name == name and f"at least {minimum} particles across" in str(error)
    sph.plan(dict(params, particles_across=minimum))  # the minimum itself runs


def test_a_fixed_smoothing_length_wider_than_the_fluid_is_refused():
    error = refused(dict(smoothing_length=4e-4, kernel="gaussian"))
    assert error.name == "smoothing_length" and "<= 0.0003333 m" in str(error)
    sph.plan(dict(smoothing_length=1.73e-4, kernel="gaussian", particles=900))  # the thesis's


def test_every_committed_config_passes_the_new_checks():
    import yaml

    for path in sorted((ROOT / "config").glob("*.yaml")) + [
            ROOT / "tests" / "slurm" / "tiny_config.yaml"]:
        config = yaml.safe_load(path.read_text())
        if "studies" in config:
            study.check_config(config, files=[path])


# --------------------------------------------------------------------------- threads, Mach
def test_threads_beyond_the_cores_and_a_high_mach_number_are_warned_and_recorded(tmp_path):
    cores = len(os.sched_getaffinity(0))
    assert sph.plan({})["warnings"] == []
    out = tmp_path / "case.nc"
    # several pairs after one --set, and a second --set
    result = cli("run", "--quiet", "--out", str(out), "--set", *TINY,
                 f"threads={cores + 1}", "--set", "sound_speed_factor=2")
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("warning:")]
    assert len(lines) == 2, result.stderr
    assert f"threads = {cores + 1}" in lines[0] and f"{cores} cores" in lines[0]
    assert "Mach number 0.5" in lines[1] and "sound_speed_factor >= 3.33" in lines[1]
    ds = io.read_dataset(out)
    assert ds.attrs["particles_across"] == 8 and ds.attrs["sound_speed_factor"] == 2
    assert ds.attrs["mach_number"] == 0.5 and ds.attrs["cpu_cores_available"] == cores
    assert "threads =" in ds.attrs["warnings"] and "Mach number" in ds.attrs["warnings"]
    mach = ds["max_mach_number"]
    assert mach.dims == ("time",) and mach.attrs["units"] == "1" and mach.attrs["long_name"]
    assert np.all(mach.values > 0) and np.all(mach.values < 1)


def test_sph_run_warns_of_a_high_mach_number():
    case = dict(particles_across=8, length_ratio=0, t_end=0.01, output_interval=0.01,
                sound_speed_factor=2)
    with pytest.warns(ParameterWarning, match="Mach number 0.5"):
        ds = sph.run(case)
    speed = np.sqrt(ds["velocity_x"][-1] ** 2 + ds["velocity_y"][-1] ** 2).max()
    assert float(ds["max_mach_number"][-1]) == pytest.approx(float(speed) / ds.attrs["c0"])


# --------------------------------------------------------------------------- step refusals
@pytest.mark.parametrize("given,name", [
    (dict(body_force=1e6), "body_force"),
    (dict(diameter=1e-7), "diameter"),
    (dict(v0=1000.0), "v0"),
    (dict(viscosity=1.0), "viscosity"),
    (dict(smoothing_length=1e-9), "smoothing_length"),
    (dict(dt_factor=1e-6, viscous_integrator="explicit"), "dt_factor"),
    (dict(t_end=1e4, output_interval=1.0, max_steps=1e6), "t_end"),
])
def test_a_step_count_refusal_names_the_parameter_that_drives_it(given, name):
    # as in a pipeline config, output_interval is always given
    error = refused({"output_interval": 0.01, **given})
    assert error.name == name and "max_steps" in str(error), str(error)


def test_the_pipeline_names_the_driving_grid_key(tmp_path):
    config = {"studies": {"fast": {"grid": {"body_force": [1e6]},
                                   "fixed": {"t_end": 0.6, "output_interval": 0.01}}},
              "max_memory_mb": 1e6}
    with pytest.raises(study.ConfigError, match=r"key 'grid\.body_force' has value 1000000"):
        study.check_config(config)
