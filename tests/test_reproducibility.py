"""Same config, same numbers: a run whose process compiles numba's loops and a run that
loads them from the cache give the same bits (they did not while the pair loops were
compiled with fastmath "reassoc": 1e-22 in the accelerations, sph.equations.PAIR_MATH)."""
import subprocess
import sys
from pathlib import Path

import numpy as np

from sph import io

ROOT = Path(__file__).resolve().parents[1]
CASE = """
import sys
import numpy as np
import sph
ds = sph.run(dict(kernel="gaussian", particles=100, t_end=0.03, output_interval=0.01,
                  length_ratio=3, viscous_integrator=sys.argv[1]))
np.save(sys.argv[2], np.concatenate([ds.error_l2.values, ds.velocity_x.values.ravel(),
                                     ds.velocity_y.values.ravel(), ds.density.values.ravel()]))
"""


def test_a_compiling_run_and_a_cached_run_give_the_same_bits(tmp_path):
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "numba-cache"), "PYTHONPATH": str(ROOT),
           "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    for integrator in ("explicit", "rkl2"):
        files = []
        for run in ("compiles", "loads"):
            out = tmp_path / f"{integrator}-{run}.npy"
            subprocess.run([sys.executable, "-c", CASE, integrator, str(out)], check=True,
                           env=env, cwd=ROOT, timeout=600, capture_output=True)
            files.append(np.load(out))
        assert np.array_equal(files[0], files[1]), np.abs(files[0] - files[1]).max()


def test_the_compile_clock_counts_numba_compilation_and_nothing_else():
    """wall_seconds leaves out what CompileClock counts: the numba:compile events of the
    loops a case calls first. A fresh function's compilation counts; calling it again, or
    plain Python work, adds nothing."""
    import time

    from numba import njit
    from numba.core import event

    from sph.solver import CompileClock

    clock = CompileClock()

    @njit
    def fresh(x):
        return 2 * x + 1

    with event.install_listener("numba:compile", clock):
        assert fresh(3) == 7
    compiled = clock.seconds
    assert compiled > 0.0
    with event.install_listener("numba:compile", clock):
        assert fresh(4) == 9
        time.sleep(0.01)
    assert clock.seconds == compiled


PLUG_CHANNEL = dict(scene="open_channel", inlet="plug", v0=0.015, particles_across=8,
                    length_ratio=3.0, t_end=0.1, output_interval=0.05)
OPEN_CASES = f"""
import sys
import numpy as np
import sph
arrays = []
for case in ({PLUG_CHANNEL!r},
             dict(scene="open_pipe", particles_across=6, length_ratio=5.0, t_end=0.02,
                  output_interval=0.01)):
    ds = sph.run(case)
    arrays += [ds.position_x.values.ravel(), ds.velocity_x.values.ravel(), ds.density.values.ravel()]
np.save(sys.argv[1], np.concatenate(arrays))
"""


def _dispatched_simd():
    """numpy's SIMD targets above its build's baseline that this CPU runs (numpy picks the
    widest for exp, power, ...: their last bits differ between targets)."""
    targets = io.numpy_cpu_targets()
    return targets[1] if targets else []


def test_the_open_ends_give_the_same_bits_whichever_simd_numpy_dispatches(tmp_path):
    """The buffers' densities from pressures went through numpy's array power, whose
    AVX-512 path differs from the AVX2 one in the last bit: the open ducts' trajectories
    depended on the CPU (measured: positions 2e-12 m apart after 630 steps of the plug
    channel). Disabling numpy's dispatched targets emulates an older CPU on this one."""
    simd = _dispatched_simd()
    if not simd:
        import pytest
        pytest.skip("numpy dispatches no SIMD target above its baseline on this CPU")
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    results = []
    for disabled in ("", " ".join(simd)):
        out = tmp_path / f"open-{len(results)}.npy"
        subprocess.run([sys.executable, "-c", OPEN_CASES, str(out)], check=True,
                       env=dict(env, NPY_DISABLE_CPU_FEATURES=disabled), cwd=ROOT,
                       timeout=600, capture_output=True)
        results.append(np.load(out))
    assert np.array_equal(results[0], results[1], equal_nan=True), \
        np.nanmax(np.abs(results[0] - results[1]))


def test_a_case_file_says_what_its_bits_depend_on_besides_the_config():
    import llvmlite
    import numba

    import sph

    ds = sph.run(dict(particles=100, t_end=0.01, output_interval=0.01, length_ratio=3))
    assert f"numba {numba.__version__}" in ds.attrs["software_versions"]
    assert f"llvmlite {llvmlite.__version__}" in ds.attrs["software_versions"]
    assert f"numpy {np.__version__}" in ds.attrs["software_versions"]
    assert ds.attrs["compiled_for_cpu"] == (numba.config.CPU_NAME
                                            or llvmlite.binding.get_host_cpu_name())
    assert ds.attrs["machine"]
    # numpy 1.26 and 2.x both keep their CPU tables where sph.io.numpy_cpu_targets looks
    # (numpy.core, numpy._core), so every supported numpy names its baseline
    assert ds.attrs["numpy_simd"] != "unknown"
    assert ds.attrs["numpy_simd"].split()[:1] == io.numpy_cpu_targets()[0][:1]


def test_the_thread_count_changes_no_bit():
    """Every parallel loop writes per particle in a fixed neighbour order, and the means
    are numpy's, outside the loops: a disordered walled start (relaxation,
    shifting, continuity density and its mean) and an open duct give the same bits on one
    thread and on two."""
    import numba
    import pytest

    import sph

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one CPU: numba runs one thread")
    for case in (dict(particles_across=16, length_ratio=0, v0=0.1, t_end=0.02,
                      output_interval=0.01, layout="random"), PLUG_CHANNEL):
        runs = [sph.run(dict(case, threads=threads)) for threads in (1, 2)]
        assert runs[1].attrs["threads_used"] == 2
        for name in ("position_x", "velocity_x", "density", "error_l2"):
            np.testing.assert_array_equal(runs[0][name].values, runs[1][name].values, err_msg=name)
