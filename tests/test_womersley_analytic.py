"""Pulsatile flows from rest (sph.analytic.pulsatile_channel, pulsatile_pipe, oscillating_couette):
the PDE, the initial and wall conditions, the periodic closed forms against the mode sums, the
limits (start-up, quasi-steady, Stokes layer), flux and wall stress against the profile and the
momentum balance, and the helpers (Waveform, Womersley number, harmonic_fit, peak_rms)."""
from functools import lru_cache

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.special import j0, j1, jn_zeros, jv

from sph.analytic import (couette, oscillating_couette, pipe, poiseuille_velocity,
                          pulsatile_channel, pulsatile_pipe)
from sph.analytic.pulsatile import (Waveform, angular_frequency, harmonic_fit, peak_rms,
                                    womersley_number)

L, NU = 5e-4, 1e-6  # channel half-width, pipe radius, half gap (m); viscosity (m^2/s)
T = L**2 / NU  # viscous time, 0.25 s
F = 1e-4  # body force scale (m/s^2): steady channel centre-line velocity F L^2 / 2 nu = 1.25e-5 m/s
U = 2.5e-5  # wall speed scale (m/s)
OMEGA = angular_frequency(4.0, L, NU)  # alpha = 4 for the fundamental
# a physiological-looking waveform: mean, three harmonics with their own phases
FORCE = Waveform(F, OMEGA, [(F, 0.3), (0.5 * F, -1.1), (0.25 * F, 2.0)])
WALL = Waveform(U, OMEGA, [(U, 0.3), (0.5 * U, -1.1)])
F_MAX = F * 2.75  # |F(t)| <= F_s + sum |F_k|
V_CH = F * L**2 / (2 * NU)  # velocity scales: steady channel, pipe centre line
V_PIPE = F * L**2 / (4 * NU)

CHANNEL = (pulsatile_channel, FORCE, np.linspace(-L, L, 41))
PIPE = (pulsatile_pipe, FORCE, np.linspace(0.0, L, 41))
GAP = (oscillating_couette, WALL, np.linspace(-L, L, 41))
ALL = pytest.mark.parametrize("geometry", [CHANNEL, PIPE, GAP], ids=["channel", "pipe", "gap"])


@lru_cache
def _gauss(n):
    return np.polynomial.legendre.leggauss(n)


def _walls(module):
    """(wall positions, wall speeds(t)) of each geometry."""
    if module is oscillating_couette:
        return np.array([-L, L]), lambda t: np.array([0.0, WALL(t)])
    if module is pulsatile_pipe:
        return np.array([L]), lambda t: np.array([0.0])
    return np.array([-L, L]), lambda t: np.zeros(2)


# --- the waveform and the helpers ---------------------------------------------------------

def test_waveform_values_mean_and_validation():
    t = np.array([0.0, 0.013, 0.2])
    expected = F + F * np.cos(OMEGA * t + 0.3) + 0.5 * F * np.cos(2 * OMEGA * t - 1.1) \
        + 0.25 * F * np.cos(3 * OMEGA * t + 2.0)
    np.testing.assert_allclose(FORCE(t), expected, rtol=1e-14)
    assert np.ndim(FORCE(0.1)) == 0 and FORCE.period == pytest.approx(2 * np.pi / OMEGA)
    assert FORCE.mean == F
    static = Waveform(F, 0.0, [(F, 0.4)])  # omega = 0: the harmonic is the constant F cos 0.4
    assert static.mean == pytest.approx(F * (1 + np.cos(0.4))) and static.oscillating()[0].size == 0
    assert static(7.0) == pytest.approx(static.mean) and static.period == np.inf
    omegas, amplitudes = FORCE.oscillating()
    np.testing.assert_allclose(omegas, OMEGA * np.arange(1, 4))
    np.testing.assert_allclose(amplitudes, F * np.array([1, 0.5, 0.25])
                               * np.exp(1j * np.array([0.3, -1.1, 2.0])))
    with pytest.raises(ValueError):
        Waveform(F, -1.0)
    with pytest.raises(ValueError):
        Waveform(np.nan, 1.0)


def test_womersley_number_round_trip():
    assert womersley_number(L, OMEGA, NU) == pytest.approx(4.0)
    assert angular_frequency(womersley_number(0.01, 7.5, 3e-6), 0.01, 3e-6) == pytest.approx(7.5)
    np.testing.assert_allclose(womersley_number(L, angular_frequency([1.0, 20.0], L, NU), NU),
                               [1.0, 20.0])


def test_harmonic_fit_recovers_mean_amplitude_and_phase():
    rng = np.random.default_rng(1)
    w = 3.0
    t = np.sort(rng.uniform(0.0, 3 * 2 * np.pi / w, 400))  # irregular sampling, 3 periods

    def signal(t_):
        return (0.7 + 2.0 * np.cos(w * t_ - 2.9) + 0.4 * np.cos(2 * w * t_ + 1.0)
                + 0.1 * np.cos(3 * w * t_))

    mean, amplitude, phase = harmonic_fit(t, signal(t), w, harmonics=3)
    assert mean == pytest.approx(0.7, abs=1e-12)
    np.testing.assert_allclose(amplitude, [2.0, 0.4, 0.1], atol=1e-12)
    np.testing.assert_allclose(phase[:2], [-2.9, 1.0], atol=1e-12)
    # one harmonic, a transient before the last period is ignored; phase near +-pi wraps
    t = np.linspace(0.0, 5.0, 2001)
    y = 1.5 * np.cos(w * t + 3.1) - 0.2 + np.where(t < 5.0 - 2 * np.pi / w - 1e-9, np.exp(-t), 0.0)
    mean, amplitude, phase = harmonic_fit(t, y, w)
    assert (mean, amplitude, phase) == pytest.approx((-0.2, 1.5, 3.1), abs=1e-12)
    with pytest.raises(ValueError):
        harmonic_fit(t[:100], y[:100], w)  # shorter than a period


def test_peak_rms_is_the_largest_norm_over_the_period():
    period = 2.0

    def field(t):
        return np.array([np.cos(np.pi * t + 0.3), 0.5 * np.sin(np.pi * t)])

    weights = np.array([0.5, 0.5])
    dense = np.linspace(1.0, 1.0 + period, 200001)
    exact = np.max(np.sqrt(weights @ field(dense) ** 2))
    assert peak_rms(field, weights, 1.0, period, samples=16) == pytest.approx(exact, rel=1e-9)
    assert peak_rms(field, weights, 1.0, np.inf) == pytest.approx(
        np.sqrt(np.sum(weights * field(1.0) ** 2)))  # omega = 0: the norm at t_start


# --- the PDE, the initial and the wall conditions ----------------------------------------

@ALL
@pytest.mark.parametrize("tau", [0.01, 0.1, 1.0])
def test_pde_residual_from_rest(geometry, tau):
    """u_t - nu lap u - F(t) by central differences (h = 1e-3 L, dt = 1e-4 of the shorter of t
    and the highest harmonic's period / 2 pi), lap = u_yy or u_rr + u_r / r (r >= 0.1 R).
    At tau = 0.01 the wall layer is ~0.1 L thick, so the Taylor error h^2 u'''' / 12 is ~1e-5 of
    u_yy; the residual against F_max (or U / t + U omega for the gap) was measured at 1.4e-6
    (channel), 1.7e-6 (pipe) and 4.4e-6 (gap) there and ~6e-7 later: 2e-5 has margin."""
    module, wave, _ = geometry
    t = tau * T
    x = np.linspace(0.1 * L if module is pulsatile_pipe else -0.9 * L, 0.9 * L, 17)
    h, dt = 1e-3 * L, 1e-4 * min(t, 1 / (3 * OMEGA))

    def u(x_, t_):
        return module.velocity(x_, t_, L, NU, wave)

    u_t = (u(x, t + dt) - u(x, t - dt)) / (2 * dt)
    lap = (u(x + h, t) - 2 * u(x, t) + u(x - h, t)) / h**2
    if module is pulsatile_pipe:
        lap = lap + (u(x + h, t) - u(x - h, t)) / (2 * h) / x
    if module is oscillating_couette:
        residual, scale = u_t - NU * lap, U / t + U * OMEGA
    else:
        residual, scale = u_t - NU * lap - wave(t), F_MAX
    assert np.max(np.abs(u_t)) > 1e-3 * scale  # the check has something to check
    assert np.max(np.abs(residual)) < 2e-5 * scale


@ALL
def test_at_rest_at_start_and_no_slip_later(geometry):
    module, wave, x = geometry
    u0 = module.velocity(x, 0.0, L, NU, wave)
    if module is oscillating_couette:
        assert np.all(u0[:-1] == 0.0) and u0[-1] == wave(0.0)
    else:
        assert np.all(u0 == 0.0)
    walls, speeds = _walls(module)
    scale = U if module is oscillating_couette else V_CH
    for tau in (1e-6, 1e-3, 0.05, 1.0, 30.0):
        t = tau * T
        np.testing.assert_allclose(module.velocity(walls, t, L, NU, wave), speeds(t), rtol=0,
                                   atol=1e-12 * scale)
    with pytest.raises(ValueError):
        module.velocity(x, -1.0, L, NU, wave)


@pytest.mark.parametrize("module", [pulsatile_channel, pulsatile_pipe])
def test_early_core_is_plug_flow(module):
    """Before the wall layers (~sqrt(nu t)) reach the core it accelerates as a plug:
    u = int_0^t F = F_s t + sum_k F_k (sin(k w t + phi_k) - sin phi_k) / (k w). tau = 1e-6 needs
    ~1000 terms of the transient; each dropped one is below 1e-12 of the velocity scale."""
    def plug(t):
        return F * t + sum(a * (np.sin(k * OMEGA * t + p) - np.sin(p)) / (k * OMEGA)
                           for k, (a, p) in enumerate(FORCE.harmonics, start=1))

    core = np.linspace(0 if module is pulsatile_pipe else -0.5 * L, 0.5 * L, 11)
    for tau, atol in ((1e-6, 1e-11 * V_CH), (1e-3, 1e-12 * V_CH)):
        t = tau * T
        np.testing.assert_allclose(module.velocity(core, t, L, NU, FORCE), plug(t), rtol=1e-10,
                                   atol=atol)
        assert module.centreline_velocity(t, L, NU, FORCE) == pytest.approx(plug(t), rel=1e-10,
                                                                            abs=atol)


def test_gap_early_time_is_stokes_first_problem_with_duhamel():
    """Near the moving wall before the layer reaches the far wall the gap is a half space:
    u = int_0^t U'(s) erfc((d - y) / 2 sqrt(nu (t - s))) ds + U(0) erfc((d - y) / 2 sqrt(nu t))
    (Stokes 1851 with Duhamel's principle); at tau = 1e-4 the reflection is erfc(>= 9) ~ 1e-37."""
    from scipy.special import erfc
    t = 1e-4 * T
    y = L - np.linspace(0.0, 0.2, 11) * L
    dU = lambda s: sum(-k * OMEGA * a * np.sin(k * OMEGA * s + p)  # noqa: E731
                       for k, (a, p) in enumerate(WALL.harmonics, start=1))
    kernel = lambda s: erfc((L - y) / (2 * np.sqrt(NU * (t - s))))  # noqa: E731
    exact = WALL(0.0) * kernel(0.0) + quad_vec(lambda s: dU(s) * kernel(s), 0.0, t,
                                               epsabs=1e-16)[0]
    np.testing.assert_allclose(oscillating_couette.velocity(y, t, L, NU, WALL), exact, rtol=0,
                               atol=1e-11 * U)


# --- the periodic state against the series -----------------------------------------------

@ALL
def test_periodic_state_after_transients(geometry):
    """At t = 40 L^2 / nu the slowest transient is below exp(-pi^2 10) ~ 5e-43 (channel; the gap
    and pipe are faster): from rest and periodic agree to rounding."""
    module, wave, x = geometry
    t = 40 * T + 0.37 * wave.period
    periodic = module.periodic_velocity(x, t, L, NU, wave)
    scale = np.max(np.abs(periodic))
    np.testing.assert_allclose(module.velocity(x, t, L, NU, wave), periodic, rtol=0,
                               atol=1e-10 * scale)
    times = t + np.linspace(0.0, wave.period, 7)
    names = ["flux", "wall_shear_stress"]
    if hasattr(module, "centreline_velocity"):
        names.append("centreline_velocity")
    for name in names:
        full = np.array(getattr(module, name)(times, L, NU, wave))
        periodic = np.array(getattr(module, name)(times, L, NU, wave, periodic=True))
        np.testing.assert_allclose(full, periodic, rtol=0, atol=1e-10 * np.max(np.abs(periodic)))


def _direct_channel(y, t, periodic, n_terms=20_000):
    """sum_n b_n c_n(t) cos(mu_n y) with c_n solved directly (no closed form)."""
    n = np.arange(n_terms)
    mu = (2 * n + 1) * np.pi / (2 * L)
    return mu, _direct(np.cos(np.multiply.outer(y, mu)), 4 * (-1.0) ** n / ((2 * n + 1) * np.pi),
                       NU * mu**2, t, periodic)


def _direct(shapes, b, lam, t, periodic):
    omegas, amplitudes = FORCE.oscillating()
    c = FORCE.mean * (1 - (0 if periodic else np.exp(-lam * t))) / lam  # c_n / b_n
    for w, a in zip(omegas, amplitudes):
        start = 0 if periodic else np.exp(-lam * t)
        c = c + np.real(a * (np.exp(1j * w * t) - start) / (lam + 1j * w))
    return shapes @ (b * c)


@pytest.mark.parametrize("tau", [0.003, 0.05, 0.6])
def test_channel_closed_form_and_transient_equal_the_direct_mode_sum(tau):
    """20 000 modes of c_n' = -lambda_n c_n + b_n F(t) solved term by term, without the closed
    form or the adaptive sum; the dropped tail, terms 16 / (pi^3 (2n+1)^3) x F_max d^2 / nu of
    alternating sign at the centre, is ~1e-13 V_CH (measured differences <= 9e-13 V_CH)."""
    t = tau * T
    y = np.linspace(-L, L, 21)
    for periodic in (False, True):
        direct = _direct_channel(y, t, periodic)[1]
        f = pulsatile_channel.periodic_velocity if periodic else pulsatile_channel.velocity
        ours = f(y, t, L, NU, FORCE)
        np.testing.assert_allclose(ours, direct, rtol=0, atol=1e-11 * V_CH)


@pytest.mark.parametrize("tau", [0.003, 0.05, 0.6])
def test_pipe_closed_form_and_transient_equal_the_direct_mode_sum(tau):
    """20 000 Bessel modes term by term; the dropped terms 8 / (j_n^3 J1(j_n)) ~ 10 j_n^-2.5
    V_PIPE (~1e-11 at j_n ~ 6e4) alternate in sign: measured differences <= 1.1e-11 V_PIPE."""
    t = tau * T
    r = np.linspace(0.0, L, 21)
    zeros = jn_zeros(0, 20_000)
    for periodic in (False, True):
        direct = _direct(j0(np.multiply.outer(r / L, zeros)), 2 / (zeros * j1(zeros)),
                         NU * zeros**2 / L**2, t, periodic)
        f = pulsatile_pipe.periodic_velocity if periodic else pulsatile_pipe.velocity
        ours = f(r, t, L, NU, FORCE)
        np.testing.assert_allclose(ours, direct, rtol=0, atol=1e-10 * V_PIPE)


@pytest.mark.parametrize("alpha", [0.5, 3.0, 10.0])
def test_pipe_closed_form_is_womersleys_with_complex_bessel(alpha):
    """Womersley's 1 - J0(i^{3/2} alpha xi) / J0(i^{3/2} alpha) straight from scipy's jv (no
    overflow below alpha ~ 500) equals the scaled / series form used."""
    w = angular_frequency(alpha, L, NU)
    wave = Waveform(0.0, w, [(F, 0.7)])
    xi = np.linspace(0.0, 1.0, 11)
    z = 1j**1.5 * alpha
    shape = 1 - jv(0, z * xi) / jv(0, z)
    womersley = np.real(F * np.exp(0.7j) / (1j * w) * shape * np.exp(1j * w * 0.01))
    np.testing.assert_allclose(pulsatile_pipe.periodic_velocity(xi * L, 0.01, L, NU, wave),
                               womersley, rtol=0, atol=1e-12 * np.max(np.abs(womersley)))


def test_gap_equals_duhamel_over_the_start_up_couette_solution():
    """u = U(0) u_1(t) + int_0^t U'(s) u_1(t - s) ds with u_1 the impulsive start-up solution
    (sph.analytic.couette) for a unit wall speed: an independent route at an early and a late t."""
    y = np.linspace(-0.9 * L, 0.9 * L, 7)
    dU = lambda s: sum(-k * OMEGA * a * np.sin(k * OMEGA * s + p)  # noqa: E731
                       for k, (a, p) in enumerate(WALL.harmonics, start=1))
    for t in (0.02 * T, 0.7 * T):
        exact = WALL(0.0) * couette.velocity(y, t, L, NU, 1.0) + quad_vec(
            lambda s: dU(s) * couette.velocity(y, t - s, L, NU, 1.0), 0.0, t * (1 - 1e-9),
            epsabs=1e-15, limit=400)[0]
        np.testing.assert_allclose(oscillating_couette.velocity(y, t, L, NU, WALL), exact, rtol=0,
                                   atol=1e-10 * U)


# --- limits: start-up, quasi-steady, Stokes layer ----------------------------------------

@pytest.mark.parametrize("wave", [Waveform(F), Waveform(0.0, 0.0, [(F, 0.4)]),
                                  Waveform(F, OMEGA, [(0.0, 1.0)])],
                         ids=["steady", "zero frequency", "zero amplitude"])
def test_constant_driving_is_the_start_up_solution(wave):
    force = wave.mean
    y, r = np.linspace(-L, L, 21), np.linspace(0, L, 21)
    nodes, weights = _gauss(100)
    for tau in (1e-4, 0.02, 0.3, 3.0):
        t = tau * T
        np.testing.assert_allclose(pulsatile_channel.velocity(y, t, L, NU, wave),
                                   poiseuille_velocity(y, t, L, NU, force), rtol=0,
                                   atol=3e-11 * V_CH)
        assert pulsatile_channel.flux(t, L, NU, wave) == pytest.approx(
            L * np.sum(weights * poiseuille_velocity(L * nodes, t, L, NU, force)), rel=1e-10,
            abs=3e-11 * V_CH * 2 * L)
        np.testing.assert_allclose(pulsatile_pipe.velocity(r, t, L, NU, wave),
                                   pipe.velocity(r, t, L, NU, force), rtol=0,
                                   atol=3e-11 * V_PIPE)
        assert pulsatile_pipe.flux(t, L, NU, wave) == pytest.approx(
            pipe.flux_ratio(t, L, NU) * np.pi * L**4 * force / (8 * NU), rel=1e-10,
            abs=3e-11 * V_PIPE * np.pi * L**2)
        gap_wave = Waveform(wave.steady * U / F, wave.omega,
                            [(a * U / F, p) for a, p in wave.harmonics])
        np.testing.assert_allclose(oscillating_couette.velocity(y, t, L, NU, gap_wave),
                                   couette.velocity(y, t, L, NU, gap_wave.mean), rtol=0,
                                   atol=3e-11 * U)


@pytest.mark.parametrize("module, correction",
                         [(pulsatile_channel, 5 / 12), (pulsatile_pipe, 3 / 16)])
def test_small_alpha_is_quasi_steady(module, correction):
    """u_p -> F(t) x the Poiseuille profile as alpha -> 0; at the centre the complex amplitude is
    the steady one times 1 - i c alpha^2 + O(alpha^4) (c = 5/12 channel: 1 - 1/cosh z ~ z^2/2 -
    5 z^4 / 24; c = 3/16 pipe: 1 - 1/I0(z) ~ z^2/4 - 3 z^4 / 64). At alpha = 1e-4 the deviation is
    ~4e-9 of the profile, which a cancelling 1 - cosh / cosh would have lost to rounding."""
    x = np.linspace(-L, L, 21) if module is pulsatile_channel else np.linspace(0, L, 21)
    for alpha in (1e-4, 1e-2, 0.1):
        wave = Waveform(0.0, angular_frequency(alpha, L, NU), [(F, 0.0)])  # F cos(w t)
        scale = np.max(np.abs(module.quasi_steady_velocity(x, 0.0, L, NU, wave)))
        deviation = max(np.max(np.abs(module.periodic_velocity(x, t, L, NU, wave)
                                      - module.quasi_steady_velocity(x, t, L, NU, wave)))
                        for t in np.linspace(0.0, wave.period, 33))
        assert deviation / scale == pytest.approx(correction * alpha**2, rel=0.02)
        # a quarter period on, F = 0 and the fluid still moves forward: it lags
        lag = module.periodic_velocity(0.0, 0.25 * wave.period, L, NU, wave) / scale
        assert lag == pytest.approx(correction * alpha**2, rel=0.02)


@pytest.mark.parametrize("module", [pulsatile_channel, pulsatile_pipe])
@pytest.mark.parametrize("alpha", [20.0, 40.0])
def test_large_alpha_is_plug_flow_with_a_stokes_layer(module, alpha):
    """At large alpha the core oscillates as a plug u = F_k / (k w) lagging the force by 90 deg
    (to ~exp(-alpha / sqrt 2)), and tau_w -> F_k sqrt(nu / k w) leading the core by 45 deg: exactly
    F^ tanh(z) / kappa in the channel, and F^ I1(z) / (kappa I0(z)) ~ F^ (1 - 1 / 2z) / kappa in
    the pipe, whose curvature shrinks the amplitude by 1 / (2 sqrt 2 alpha) and advances the
    phase as much (the next terms: ~0.07 / alpha^2 and 1 / (4 alpha^2), within 1 / alpha^2).
    Read off the periodic signals by harmonic_fit; from rest everything stays finite."""
    w = angular_frequency(alpha, L, NU)
    wave = Waveform(0.3 * F, w, [(F, 0.9)])
    t = np.linspace(0.0, wave.period, 257)
    centre = module.centreline_velocity(t, L, NU, wave, periodic=True)
    mean, amplitude, phase = harmonic_fit(t, centre, w)
    assert amplitude == pytest.approx(F / w, rel=1e-5, abs=0)
    assert phase == pytest.approx(0.9 - np.pi / 2, abs=1e-5)
    steady = 0.3 * F * L**2 / (2 * NU if module is pulsatile_channel else 4 * NU)
    assert mean == pytest.approx(steady, rel=1e-12, abs=0)
    stress = module.wall_shear_stress(t, L, NU, wave, periodic=True)
    _, amplitude, phase = harmonic_fit(t, stress, w)
    curvature = 1 / (2 * np.sqrt(2) * alpha) if module is pulsatile_pipe else 0.0
    tolerance = 1 / alpha**2 if module is pulsatile_pipe else 1e-10
    assert amplitude == pytest.approx(F * np.sqrt(NU / w) * (1 - curvature), rel=tolerance, abs=0)
    assert phase == pytest.approx(0.9 - np.pi / 4 + curvature, abs=tolerance)
    for tau in (1e-5, 0.01, 1.0):
        u = module.velocity(np.linspace(0, L, 40), tau * T, L, NU, wave)
        assert np.all(np.isfinite(u)) and np.max(np.abs(u)) < 2 * F * L**2 / NU
    assert np.all(np.isfinite(module.flux(t + 1e-5 * T, L, NU, wave)))


def test_gap_large_alpha_is_stokes_second_problem():
    """At alpha = 40 the layer at the moving wall is Stokes' (1851) semi-infinite one,
    u = U_k e^{-(d - y) / delta} cos(k w t + phi_k - (d - y) / delta), delta = sqrt(2 nu / k w),
    and the resting wall feels none of it (e^{-2 alpha / sqrt 2} ~ 1e-25)."""
    w = angular_frequency(40.0, L, NU)
    wave = Waveform(0.0, w, [(U, 0.4)])
    delta = np.sqrt(2 * NU / w)
    y = L - np.linspace(0.0, 2 * L, 41)
    for t in (0.0, 0.3 / w, 2.0 / w):
        stokes = U * np.exp(-(L - y) / delta) * np.cos(w * t + 0.4 - (L - y) / delta)
        np.testing.assert_allclose(oscillating_couette.periodic_velocity(y, t, L, NU, wave), stokes,
                                   rtol=0, atol=1e-14 * U)
    phases = np.array([0.0, 1.0])
    lower, upper = oscillating_couette.wall_shear_stress(phases / w, L, NU, wave, periodic=True)
    assert np.max(np.abs(lower)) < 1e-20  # vs ~1e-7 on the moving wall
    stokes = -NU * U * np.sqrt(2) / delta * np.cos(phases + 0.4 + np.pi / 4)
    np.testing.assert_allclose(upper, stokes, rtol=1e-12)


def test_gap_small_alpha_is_quasi_steady():
    y = np.linspace(-L, L, 21)
    for alpha in (1e-3, 0.05):
        wave = Waveform(U, angular_frequency(alpha, L, NU), [(U, 0.2)])
        for t in (0.0, 0.3 * wave.period):
            deviation = oscillating_couette.periodic_velocity(y, t, L, NU, wave) \
                - oscillating_couette.quasi_steady_velocity(y, t, L, NU, wave)
            assert np.max(np.abs(deviation)) < alpha**2 * U


# --- flux and wall shear stress ----------------------------------------------------------

def _profile_integral(module, t, wave, periodic):
    nodes, weights = _gauss(200)
    f = module.periodic_velocity if periodic else module.velocity
    if module is pulsatile_pipe:
        r = L * (nodes + 1) / 2
        return np.pi * L * np.sum(weights * f(r, t, L, NU, wave) * r)
    return L * np.sum(weights * f(L * nodes, t, L, NU, wave))


def _wall_slopes(module, t, wave, periodic, h=1e-4 * L):
    """du/dy (du/dr) at each wall by a fourth-order central difference across it (the series and
    closed forms continue smoothly past the wall)."""
    f = module.periodic_velocity if periodic else module.velocity
    walls, _ = _walls(module)
    stencil = np.array([-2, -1, 1, 2]) * h
    values = f(np.add.outer(walls, stencil), t, L, NU, wave)
    return values @ np.array([1, -8, 8, -1]) / (12 * h)


@ALL
@pytest.mark.parametrize("tau", [1e-4, 0.01, 0.2, 20.0])
def test_flux_and_wall_shear_stress_are_those_of_the_profile(geometry, tau):
    """Q = integral of u (200-point Gauss-Legendre, node spacing ~2.5e-4 L at the walls) and
    tau_w / rho = -nu du/dn (h = 1e-4 L, fourth order; the wall layer at tau = 1e-4 is ~0.01 L
    thick): from rest, where tau = 1e-4 needs hundreds of transient terms, and periodic."""
    module, wave, _ = geometry
    t = tau * T
    q_scale = {pulsatile_channel: V_CH * 2 * L, pulsatile_pipe: V_PIPE * np.pi * L**2,
               oscillating_couette: U * 2 * L}[module]
    for periodic in (False, True):
        q = module.flux(t, L, NU, wave, periodic=periodic)
        # at tau = 1e-4 the flux (~1e-4 q_scale) is known to the series' absolute accuracy:
        # dropped terms are each < 1e-12 q_scale, their tail measured 4e-12 q_scale
        assert q == pytest.approx(_profile_integral(module, t, wave, periodic), rel=1e-10,
                                  abs=3e-11 * q_scale)
        slopes = _wall_slopes(module, t, wave, periodic)
        stress = np.atleast_1d(module.wall_shear_stress(t, L, NU, wave, periodic=periodic))
        expected = -NU * slopes if module is pulsatile_pipe else NU * slopes * [1, -1]
        # the channel's two walls carry the same stress; FD error ~(h / layer)^4 ~ 1e-8
        np.testing.assert_allclose(np.broadcast_to(stress, expected.shape), expected, rtol=1e-7,
                                   atol=1e-7 * np.max(np.abs(stress)))
        if hasattr(module, "centreline_velocity"):
            f = module.periodic_velocity if periodic else module.velocity
            centre = f(0.0, t, L, NU, wave)
            assert module.centreline_velocity(t, L, NU, wave, periodic=periodic) == pytest.approx(
                centre, rel=1e-12, abs=0)


@ALL
@pytest.mark.parametrize("alpha", [1e-3, 0.3, 0.999, 1.001, 2.0, 40.0])
def test_periodic_flux_and_stress_across_alpha(geometry, alpha):
    """The closed-form flux and wall stress of the periodic state against the profile's integral
    and wall slope, on both sides of |kappa L| = 1 where the channel's and the pipe's flux switch
    from a power series to the scaled Bessel / tanh forms (at alpha = 40 the layer is 0.035 L:
    400 Gauss nodes, h = 1e-5 L)."""
    module, wave, _ = geometry
    wave = Waveform(0.0, angular_frequency(alpha, L, NU), [(a, p) for a, p in wave.harmonics[:1]])
    nodes, weights = _gauss(400)
    x = L * (nodes + 1) / 2 if module is pulsatile_pipe else L * nodes
    weights = weights * np.pi * L * x if module is pulsatile_pipe else weights * L
    for t in np.array([0.1, 0.35]) * wave.period:
        profile = module.periodic_velocity(x, t, L, NU, wave)
        q = module.flux(t, L, NU, wave, periodic=True)
        assert q == pytest.approx(np.sum(weights * profile), rel=1e-10, abs=0)
        slopes = _wall_slopes(module, t, wave, True, h=1e-5 * L)
        stress = np.atleast_1d(module.wall_shear_stress(t, L, NU, wave, periodic=True))
        expected = -NU * slopes if module is pulsatile_pipe else NU * slopes * [1, -1]
        np.testing.assert_allclose(np.broadcast_to(stress, expected.shape), expected, rtol=1e-7,
                                   atol=1e-7 * np.max(np.abs(stress)))


@ALL
def test_momentum_balance(geometry):
    """dQ/dt = (driving) - (wall stress) x (wetted perimeter): channel 2 d F - 2 tau_w, pipe
    pi R^2 F - 2 pi R tau_w, gap -(tau_lower + tau_upper), from rest at early and late times
    (dQ/dt by central differences, dt = 1e-4 of the shorter of t and 1 / (3 w); measured
    <= 6e-10 of the driving scale, 2e-8 for the gap late, where NU U / sqrt(nu t) is small)."""
    module, wave, _ = geometry
    t = np.array([0.003, 0.05, 0.5, 20.0]) * T
    dt = 1e-4 * np.minimum(t, 1 / (3 * OMEGA))
    for periodic in (False, True):
        rate = (module.flux(t + dt, L, NU, wave, periodic=periodic)
                - module.flux(t - dt, L, NU, wave, periodic=periodic)) / (2 * dt)
        stress = module.wall_shear_stress(t, L, NU, wave, periodic=periodic)
        if module is pulsatile_channel:
            balance, scale = 2 * L * wave(t) - 2 * stress, 2 * L * F_MAX
        elif module is pulsatile_pipe:
            balance, scale = np.pi * L**2 * wave(t) - 2 * np.pi * L * stress, np.pi * L**2 * F_MAX
        else:
            balance, scale = -(stress[0] + stress[1]), NU * U / np.sqrt(NU * t)
        assert np.all(np.abs(rate - balance) < 1e-7 * scale)


def test_wall_shear_stress_at_rest_and_gap_impulse():
    assert pulsatile_channel.wall_shear_stress(0.0, L, NU, FORCE) == 0.0
    assert pulsatile_pipe.wall_shear_stress(np.zeros(2), L, NU, FORCE).tolist() == [0.0, 0.0]
    lower, upper = oscillating_couette.wall_shear_stress(0.0, L, NU, WALL)
    assert lower == 0.0 and upper == -np.inf  # the wall starts impulsively at U(0) > 0
    starts_at_rest = Waveform(-U, OMEGA, [(U, 0.0)])
    lower, upper = oscillating_couette.wall_shear_stress(0.0, L, NU, starts_at_rest)
    assert lower == 0.0 and upper == 0.0  # U(0) = 0: no impulse


# --- pure oscillation: reversing flow and the error norm ---------------------------------

@ALL
def test_pure_oscillation_reverses_and_peak_rms_normalises(geometry):
    """F_s = 0 (U_s = 0): the flux reverses every period; the largest RMS over the period
    (peak_rms) bounds the instantaneous RMS of the exact field and is attained, while the
    instantaneous RMS dips far below it near reversal (alpha = 0.5: nearly quasi-steady),
    so an error normalised by it would blow up there."""
    module, wave, _ = geometry
    w = angular_frequency(0.5, L, NU)
    wave = Waveform(0.0, w, [(a, p) for a, p in wave.harmonics[:1]])
    start = 20 * T
    times = start + np.linspace(0.0, wave.period, 401)
    q = module.flux(times, L, NU, wave)
    assert np.all(np.isfinite(q)) and q.min() < -0.5 * q.max() < 0
    nodes, weights = _gauss(200)
    x = L * (nodes + 1) / 2 if module is pulsatile_pipe else L * nodes
    weights = weights * x / L if module is pulsatile_pipe else weights / 2
    rms = np.array([np.sqrt(np.sum(weights * module.velocity(x, ti, L, NU, wave) ** 2))
                    for ti in times])
    peak = module.peak_rms(start, L, NU, wave)
    assert np.all(rms <= peak * (1 + 1e-12)) and peak == pytest.approx(rms.max(), rel=1e-4)
    assert rms.min() < 0.05 * peak
