"""Short 3D pipe runs (scene=pipe): second-order convergence of the quintic default and the
volume flux. D = 1 mm, so t = 0.125 / 0.5 s are nu t / R^2 = 0.5 (start-up) / 2 (steady)."""
import numpy as np
import pytest

import sph

TIMES = [0.125, 0.5]


@pytest.fixture(scope="module")
def runs():
    out = {}
    for across in (8, 12):  # about 2 and 4 s once numba has compiled
        ds = sph.run(dict(scene="pipe", kernel="quintic", particles_across=across, length_ratio=0,
                          t_end=0.5, output_interval=0.125))
        assert ds.attrs["status"] == "completed"
        out[across] = ds
    return out


def test_quintic_error_falls_at_second_order(runs):
    e8, e12 = (runs[n].error_l2.sel(time=TIMES).values for n in (8, 12))
    # measured 0.80 -> 0.33 % (order 2.2) and 0.167 -> 0.049 % (order 3.0); order >= 1.8
    # leaves room for the coarse-resolution pre-asymptotics without admitting first order
    # (which would give a ratio of 1.5 against the 2.07 demanded)
    assert np.all(e12 <= e8 / 1.5**1.8), (e8, e12)
    assert np.all(e12 < 4e-3), e12


def test_flux_matches_the_exact_flux(runs):
    """flux_ratio is the mass-weighted mean of the particle velocities. On the rings each
    particle carries the annulus r +- dx/2 (area 2 pi r dx), so even the exact profile gives
    the midpoint rule of int 2 pi r u dr, which overestimates the parabola's flux by
    (dx/R)^2 / 2 (relative): the offset must be positive, below that bound and fall at
    second order. Measured at steady state: +0.0251 (bound 0.031) and +0.0114 (0.014)."""
    offset = {}
    for n, ds in runs.items():
        radius = ds.attrs["diameter"] / 2
        dx = ds.attrs["diameter"] / n
        last = ds.sel(time=0.5)
        offset[n] = float(last.flux_ratio - last.flux_ratio_exact)
        assert 0 < offset[n] <= 0.5 * (dx / radius) ** 2, (n, offset[n])
        # start-up: the same offset scaled by the flux reached, plus the velocity error
        first = ds.sel(time=0.125)
        assert abs(float(first.flux_ratio - first.flux_ratio_exact)) <= 0.5 * (dx / radius) ** 2
    assert offset[8] / offset[12] >= 1.5**1.8, offset
