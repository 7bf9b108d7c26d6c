"""Kernels: exact normalisation, derivative consistency, compact support."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from sph import kernels

NAMES = sorted(kernels.KERNELS)
SHELL = {1: lambda q: 2.0, 2: lambda q: 2 * math.pi * q, 3: lambda q: 4 * math.pi * q * q}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_normalisation_integrates_to_one(name, dim):
    k = kernels.get(name)
    h = 0.37  # any h: W scales as h^-dim
    breaks = [b * h for b in (1.0, 2.0) if b < k.support]
    total, _ = quad(lambda r: float(k.value(r, h, dim)) * SHELL[dim](r), 0, k.support * h,
                    points=breaks or None, epsabs=1e-13, epsrel=1e-12, limit=200)
    assert total == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_derivative_matches_finite_differences(name):
    k = kernels.get(name)
    q = np.linspace(0.013, k.support - 0.013, 97)
    q = q[np.min(np.abs(q[:, None] - np.array([1.0, 2.0])[None, :]), axis=1) > 1e-3]
    step = 1e-6
    numeric = (k.w(q + step) - k.w(q - step)) / (2 * step)
    np.testing.assert_allclose(k.dw(q), numeric, atol=1e-7 * np.abs(k.w(0.0)).max())


@pytest.mark.parametrize("name", NAMES)
def test_compact_support(name):
    k = kernels.get(name)
    inside = np.linspace(0, k.support * (1 - 1e-4), 50)  # f ~ (support - q)^2 or faster
    outside = k.support * np.array([1.0, 1.0001, 1.5, 10.0])
    assert np.all(k.w(inside) > 0)
    assert np.all(k.w(outside) == 0) and np.all(k.dw(outside) == 0)
    assert np.all(k.dw(inside[1:]) < 0), "monotone decreasing inside the support"


def test_quadratic_derivative_is_not_the_thesis_one():
    # the thesis's MATLAB used (3/4) a (dx/(2h) - dx/(r h)); the true df/dq is 3q/8 - 3/4
    k = kernels.get("quadratic")
    assert k.dw(1.0) == pytest.approx(3 / 8 - 3 / 4)


def test_branch_free_quintic_is_the_quintic_to_the_bit():
    """The loops' branch-free variant for disordered particles changes speed, not results."""
    q = np.concatenate([np.linspace(0.0, 3.5, 7001), [1.0, 2.0, 3.0, np.nextafter(1.0, 2.0)]])
    code = kernels.QUINTIC_BRANCH_FREE
    for fn in (kernels.shape, kernels.shape_derivative):
        assert all(fn(code, x) == fn(3, x) for x in q)
    quintic = kernels.get("quintic")
    assert quintic.loop_code(disordered=True) == code and quintic.loop_code(False) == 3
    assert kernels.get("wendland").loop_code(disordered=True) == kernels.get("wendland").code


def test_sound_speed_limit_takes_twice_the_default_factor_in_2d():
    """Where the sound speed binds (the vortex at Re 100) the default step is ACOUSTIC_MARGIN
    x dt_factor x 0.25 h / (c0 + v); an explicit dt_factor applies to every limit."""
    from sph import solver

    case = dict(scene="taylor_green", particles_across=50, v0=0.1, t_end=0.02,
                output_interval=0.002)
    default, explicit = solver.plan(case), solver.plan(dict(case, dt_factor=1.5))
    acoustic = 0.25 * default["h"] / (default["c0"] + 0.1)
    assert default["acoustic_dt_factor"] == 2 * default["dt_factor"] == 3.0
    assert math.isclose(explicit["dt"], 1.5 * acoustic, rel_tol=0.01)
    assert math.isclose(default["dt"], 3.0 * acoustic, rel_tol=0.01)
    pipe = solver.plan(dict(scene="pipe", particles_across=10, t_end=0.01, output_interval=0.01))
    assert pipe["acoustic_dt_factor"] == pipe["dt_factor"]  # not measured in 3D
