"""Same config, same numbers: a run whose process compiles numba's loops and a run that
loads them from the cache give the same bits (they did not while the pair loops were
compiled with fastmath "reassoc": 1e-22 in the accelerations, sph.equations.PAIR_MATH)."""
import subprocess
import sys
from pathlib import Path

import numpy as np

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
