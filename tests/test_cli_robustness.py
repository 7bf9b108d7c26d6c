"""Real signals to a real `python -m sph run`, output-path checks, file modes and exit
codes: an interrupted run leaves the previous result and no temporary file behind."""
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr
from cli_helpers import SLOW_WRITE, cli, env

TINY = ["--set", "particles_across=8", "--set", "length_ratio=0", "--set", "t_end=0.02",
        "--set", "output_interval=0.01"]
# ~ 3e5 steps of an 8-across case: tens of seconds, so a signal always lands mid-run
LONG = ["--set", "particles_across=8", "--set", "length_ratio=0", "--set", "t_end=100",
        "--set", "output_interval=1", "--set", "viscous_integrator=explicit",
        "--progress-seconds", "0.2"]


def start(command):
    return subprocess.Popen(command, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            text=True, env=env())


def wait_for(process, needle):
    """Read stderr until a line contains ``needle``; returns all lines read."""
    lines = []
    for line in process.stderr:
        lines.append(line)
        if needle in line:
            return lines
    raise AssertionError("".join(lines))


@pytest.fixture(scope="module")
def previous(tmp_path_factory):
    """A finished result file whose bytes the interrupted runs must leave alone."""
    folder = tmp_path_factory.mktemp("previous")
    out = folder / "case.nc"
    result = cli("run", "--quiet", "--out", str(out), *TINY)
    assert result.returncode == 0, result.stderr
    return out


def _fresh_copy(previous, tmp_path):
    out = tmp_path / "case.nc"
    out.write_bytes(previous.read_bytes())
    return out


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_during_the_run_keeps_the_previous_file(previous, tmp_path, sig):
    out = _fresh_copy(previous, tmp_path)
    before = out.read_bytes()
    process = start([sys.executable, "-m", "sph", "run", "--out", str(out), *LONG])
    wait_for(process, "ETA")  # stepping
    process.send_signal(sig)
    rest = process.communicate(timeout=60)[1]
    assert process.returncode == 128 + sig, rest
    assert f"interrupted by {signal.Signals(sig).name}" in rest and "Traceback" not in rest
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.nc"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_during_the_netcdf_write_leaves_no_temporary_file(previous, tmp_path, sig):
    out = _fresh_copy(previous, tmp_path)
    before = out.read_bytes()
    process = start([sys.executable, "-c", SLOW_WRITE, "run", "--quiet", "--out", str(out),
                     *TINY])
    wait_for(process, "[test] writing a variable")
    wait_for(process, "[test] writing a variable")  # the temporary file is half written
    assert [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    process.send_signal(sig)
    rest = process.communicate(timeout=60)[1]
    assert process.returncode == 128 + sig, rest
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.nc"]


def test_signals_sent_again_and_again_leave_no_temporary_file(previous, tmp_path):
    """SIGTERM every 20 ms from the moment the write starts: whichever step it lands in
    (creating, writing, renaming or removing the temporary file), nothing is left over."""
    out = _fresh_copy(previous, tmp_path)
    process = start([sys.executable, "-c", SLOW_WRITE, "run", "--quiet", "--out", str(out),
                     *TINY])
    wait_for(process, "[test] writing a variable")
    while process.poll() is None:
        process.send_signal(signal.SIGTERM)
        time.sleep(0.02)
    process.communicate(timeout=60)
    assert process.returncode == 143
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.nc"]
    xr.open_dataset(out, engine="netcdf4").close()  # the old or the new file, whole


def test_result_file_gets_the_mode_the_umask_gives(tmp_path):
    out = tmp_path / "case.nc"
    result = subprocess.run(["/bin/sh", "-c", f'umask 022 && exec "{sys.executable}" -m sph '
                             f'run --quiet --out "{out}" ' + " ".join(TINY)],
                            capture_output=True, text=True, env=env(), timeout=300)
    assert result.returncode == 0, result.stderr
    assert out.stat().st_mode & 0o777 == 0o644


def _fifo(tmp):
    os.mkfifo(tmp / "fifo")
    return tmp / "fifo"


def _socket(tmp):
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(tmp / "sock"))  # the file stays after the socket is closed
    server.close()
    return tmp / "sock"


# unusable for root too (CI runs the tests as root): none of them may become a case file
@pytest.mark.parametrize("where,hint", [
    (lambda tmp: tmp, "this is a directory"),
    (lambda tmp: tmp / "file" / "case.nc", "is not a directory"),
    (lambda tmp: Path("/dev/null"), "this is a character device"),
    (lambda tmp: Path("/dev/full"), "this is a character device"),
    (_fifo, "this is a FIFO"),
    (_socket, "this is a socket"),
    (lambda tmp: Path("/proc/x.nc"), "outside /proc and /sys"),
    (lambda tmp: Path("/sys/x.nc"), "outside /proc and /sys"),
    (lambda tmp: Path("/sys/fs/cgroup/x.nc"), "outside /proc and /sys"),  # a tmpfs on some hosts
    (lambda tmp: Path("/proc/self/status"), "outside /proc and /sys"),  # a regular file
    (lambda tmp: tmp / ("x" * 300 + ".nc"), "File name too long"),
], ids=["directory", "under a file", "dev-null", "dev-full", "fifo", "socket", "proc", "sys",
        "cgroup", "proc-file", "long name"])
def test_unusable_output_path_is_refused_before_the_run(tmp_path, where, hint):
    (tmp_path / "file").write_text("a file, not a folder")
    out = where(tmp_path)
    kind = os.stat(out).st_mode & 0o170000 if os.path.exists(out) else None
    before = sorted(tmp_path.iterdir())
    result = cli("run", "--out", str(out), "--set", "t_end=100")  # a long case
    assert result.returncode == 2, result.stderr
    assert "parameter '--out'" in result.stderr and hint in result.stderr, result.stderr
    assert "[sph] poiseuille" not in result.stderr  # refused before planning
    assert sorted(tmp_path.iterdir()) == before  # nothing created, nothing replaced
    if kind is not None:
        assert out.stat().st_mode & 0o170000 == kind


def test_an_output_folder_that_takes_no_data_is_refused_before_the_run(tmp_path):
    """The probe writes a byte: with a file-size limit of 0 (it binds root too) a file can
    be created but not written, which only the probe finds before the run."""
    out = tmp_path / "case.nc"
    limit = "import resource; resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))"
    result = subprocess.run([sys.executable, "-c", f"{limit}\nfrom sph.cli import main; "
                             "raise SystemExit(main())", "run", "--out", str(out),
                             "--set", "t_end=100"], capture_output=True, text=True, env=env(),
                            timeout=120)
    assert result.returncode == 2, result.stderr
    assert "parameter '--out'" in result.stderr and "File too large" in result.stderr
    assert "[sph] poiseuille" not in result.stderr
    assert list(tmp_path.iterdir()) == []  # the probe is gone


def test_the_probe_refuses_a_folder_that_refuses_new_files(tmp_path, monkeypatch):
    import errno
    import tempfile

    from sph import io
    from sph.params import ParameterError

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(tempfile, "mkstemp", read_only)
    with pytest.raises(ParameterError) as caught:
        io.check_output_path(tmp_path / "sub" / "case.nc")
    assert caught.value.name == "--out" and "Read-only file system" in str(caught.value)
    assert str(tmp_path) in str(caught.value)  # the nearest folder that exists


def test_missing_and_broken_params_files_are_exit_2(tmp_path):
    missing = cli("run", "--out", str(tmp_path / "a.nc"), "--params", str(tmp_path / "no.yaml"))
    assert missing.returncode == 2 and "parameter '--params'" in missing.stderr
    assert "No such file" in missing.stderr and "Traceback" not in missing.stderr
    broken = tmp_path / "broken.yaml"
    broken.write_text("kernel: quintic\nparticles: [1, 2\n")
    result = cli("run", "--out", str(tmp_path / "a.nc"), "--params", str(broken))
    assert result.returncode == 2 and "valid YAML" in result.stderr and "line" in result.stderr
    assert "Traceback" not in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.yaml"]


def test_params_into_a_closed_pipe_is_not_a_traceback():
    result = subprocess.run(f'"{sys.executable}" -m sph params | head -1', shell=True,
                            capture_output=True, text=True, env=env(), timeout=60)
    assert result.stdout.startswith("name") and result.stdout.count("\n") == 1
    assert "Traceback" not in result.stderr and "BrokenPipe" not in result.stderr


def test_resources_command_line_parses_like_run_set():
    result = subprocess.run([sys.executable, "-m", "sph.study.resources", "diameter=1e-3",
                             "particles=900"], capture_output=True, text=True, env=env(),
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert "mem_mb:" in result.stdout and "runtime:" in result.stdout
    bad = subprocess.run([sys.executable, "-m", "sph.study.resources", "diameter=wide"],
                         capture_output=True, text=True, env=env(), timeout=60)
    assert bad.returncode == 2 and "parameter 'diameter'" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_t_end_not_a_multiple_of_output_interval_is_refused(tmp_path):
    result = cli("run", "--out", str(tmp_path / "a.nc"), "--set", "t_end=0.605")
    assert result.returncode == 2
    assert "parameter 't_end'" in result.stderr and "output_interval" in result.stderr
    assert "0.6 or 0.61" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_bench_offers_only_scenes_with_a_reference_case():
    """An open duct has no bench reference (its steps exchange particles): asked for one,
    the command refuses it by name with exit 2 instead of an internal failure."""
    from sph import bench

    result = cli("bench", "--scene", "open_channel")
    assert result.returncode == 2
    assert "--scene" in result.stderr and "open_channel" in result.stderr
    assert "internal failure" not in result.stderr
    for scene in bench.REFERENCES:
        assert scene in result.stderr  # the allowed ones are listed


def test_bench_times_the_vortex_with_its_shift_off_so_the_shift_cost_is_a_difference():
    """``--shift-integrator none`` benches the same reference with shifting off (the
    README's shift-cost row is the difference of the two benches)."""
    from sph import bench

    off = bench.benchmark(scene="taylor_green", shift_integrator="none", steps=2, repeats=1)
    on = bench.benchmark(scene="taylor_green", shift_integrator="euler", steps=2, repeats=1)
    assert off["shift_integrator"] == "none (no shift)" and on["shift_integrator"] == "euler"
    assert off["fluid_particles"] == on["fluid_particles"]
